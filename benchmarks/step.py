"""One control step of every method on the same dual-arm sequence (``taskstack bench step``).

**The sequence.** A closed-loop run of the ``dual_arm_assembly`` preset (its own method,
``wlp-adaptive`` + ℓ1) records ``steps`` states (default 5000 = 25 s: the assembly cycles
forward and back with a 10 s period). Every configuration then *replays* those states: one
``Session`` per configuration, put at the recorded state before each step
(``Session.set_state``), so every method solves the same problems with its own kept solver (hot
starts from its own previous step). The configurations take turns in blocks of ``--block``
consecutive steps (default 50 = 0.25 s of control): within a block a configuration runs as a
control loop does, its own data warm in the caches, and the turns are short enough that machine
noise (this VM's speed drifts by up to 2× within minutes) hits all alike. ``--block 1``
interleaves step by step: then every step starts with the caches holding the other
configurations' data, which costs each ~10 % (measured in consecutive runs: wlp-ℓ1 control 891
against 809 µs median). Each session has the live loop's budget: the whole solve of a step
within ``SOLVE_BUDGET × Ts`` (an overrun is the status ``time_limit`` and counts as a failure).

**What the timings include.** *control step*: read q from MuJoCo → kinematics → task rows →
``Solver.solve`` → command written (``StepRecord.control_time_s``). *solve*: the whole
``Solver.solve`` call (LP refresh, every LP/QP solve of the step, extraction, the result).
*solver*: time inside the HiGHS ``run`` / QP ``solve`` calls, or in the kept-basis check
that answered an LP solve instead. *step*: the control step plus telemetry and the physics
(``mj_step`` × Ts/timestep); the live loop computes derived telemetry only for what it
publishes, so it is not in *step*. Each step's *CPU time* (``time.process_time`` around it)
is kept too: a step over Ts is listed with its wall and CPU time, and a step whose CPU time
stayed under Ts was long only because the process was stopped (this VM stalls by itself: an
idle loop reading both clocks saw 4 ms gaps with 0.04 ms of CPU time). The rows *(HiGHS every
solve)* are the same solvers with ``Solver(kept_basis=False)``: what the kept-basis check buys,
in the same run.

**Also in the same run:** the phase breakdown of a wlp-ℓ1 step (timers around each phase:
~0.3 µs of overhead each), WLP against SLP per call and inside HiGHS (same build, same
states), the headless real-time factor of the 5 s preset run (physics, exact metrics and
telemetry included), and — when mink is installed (``pip install taskstack[mink]``) — what a
user would pick instead: ``mink.solve_ik`` (daqp) on the same model with the two tool frame
tasks, a posture task and configuration/velocity limits
(see ``taskstack.benchmarks.mink_baseline``),
its calls spread over the replay as one more turn after the configurations'.
The run ends with the control step's targets (``TARGET_*``) judged on its own figures, met or
not — printed and in ``step_targets.csv``, never asserted (timings depend on the machine) —
and, with mink, the same µs targets as multiples of ``mink.solve_ik`` in the same run (each
target over ``MINK_REFERENCE_US``, what mink took where the targets were set): the machine's
Python speed taken out (``step_targets_mink.csv``). Writes ``step.csv``, ``step_phases.csv``,
the targets and ``step.png`` to ``--out``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from taskstack.benchmarks import common
from taskstack.hlp.solver import Solver
from taskstack.presets import load_preset
from taskstack.server.sim.headless import run_preset
from taskstack.server.sim.heap import settle_heap
from taskstack.server.sim.session import SOLVE_BUDGET, Session, SolverConfig
from taskstack.server.sim.telemetry import StepRecord

if TYPE_CHECKING:
    from taskstack.benchmarks.mink_baseline import MinkLoop

PRESET = "dual_arm_assembly"
DEFAULT_STEPS = 5000
DEFAULT_BLOCK = 50  # steps a configuration runs in a row before the next one takes its turn
# The control step's targets (from the issue that asked for this benchmark), checked and
# printed on every run (never asserted: timings depend on the machine).
TARGET_CONTROL_MEDIAN_US = 300.0  # wlp-ℓ1 control step, at most
TARGET_CONTROL_P99_US = 1000.0
TARGET_SOLVE_MEDIAN_US = 150.0  # wlp-ℓ1 Solver.solve, at most
TARGET_RUN_MEDIAN_US = 60.0  # HiGHS run() of a step, at most (wlp-ℓ1, HiGHS every solve)
TARGET_HEADLESS_RTF = 10.0  # headless 5 s run, real-time factor, at least
TARGET_ADAPTIVE_RATIO = 1.3  # wlp-adaptive / wlp per call, at most
TARGET_HQP_MEDIAN_US = 100.0  # hqp (daqp) Solver.solve, at most (and 0 failures)
RUN_PHASE = "HiGHS run() + solution (check failed)"  # the phase timer's label
# mink.solve_ik per call on the machine the targets were set on (the issue quotes 99–125 µs):
# the slowest, so that the targets read as multiples of it are the strictest.
MINK_REFERENCE_US = 125.0


@dataclass(frozen=True)
class Config:
    """One benchmarked solver configuration."""

    method: str
    regularization: str
    qp_backend: str | None = None
    kept_basis: bool = True  # False: HiGHS runs for every LP solve (Solver(kept_basis=False))

    @property
    def label(self) -> str:
        qp = f" ({self.qp_backend})" if self.qp_backend else ""
        every = "" if self.kept_basis else " (HiGHS every solve)"
        return f"{self.method}-{self.regularization}{qp}{every}"


CONFIGS = (
    Config("wlp", "l1"),
    Config("wlp", "l1", kept_basis=False),
    Config("wlp-adaptive", "l1"),
    Config("slp", "l1"),
    Config("slp", "l1", kept_basis=False),
    Config("dt", "l1"),
    Config("wlp", "l2", "daqp"),
    Config("wlp", "l2", "proxsuite"),
    Config("wlp-adaptive", "l2", "daqp"),
    Config("slp", "l2", "daqp"),
    Config("dt", "l2", "daqp"),
    Config("hqp", "l2", "daqp"),
    Config("hqp", "l2", "proxsuite"),
)


@dataclass
class Series:
    """What one configuration measured over the sequence."""

    config: Config
    control: list[float] = field(default_factory=list)  # [s]
    solve: list[float] = field(default_factory=list)
    solver: list[float] = field(default_factory=list)
    step: list[float] = field(default_factory=list)
    # the process's CPU time over the same step (time.process_time): far below the wall time,
    # the process was not running (the VM or the OS stopped it), not computing
    cpu: list[float] = field(default_factory=list)
    solves: list[int] = field(default_factory=list)
    statuses: dict[str, int] = field(default_factory=dict)

    def add(self, rec: StepRecord, cpu_s: float = float("nan")) -> None:
        self.control.append(rec.control_time_s)
        self.solve.append(rec.solve_wall_time_s)
        self.solver.append(rec.solver_time_s)
        self.step.append(rec.step_time_s)
        self.cpu.append(cpu_s)
        self.solves.append(rec.solves)
        if not rec.ok:
            self.statuses[rec.status] = self.statuses.get(rec.status, 0) + 1

    def row(self, ts: float) -> dict[str, Any]:
        us = 1e6

        def stats(name: str, xs: list[float]) -> dict[str, float]:
            return {f"{name}_median_us": common.median(xs) * us,
                    f"{name}_p99_us": common.percentile(xs, 99) * us,
                    f"{name}_max_us": max(xs, default=float("nan")) * us}  # fmt: skip

        return {
            "config": self.config.label,
            **stats("control", self.control),
            **stats("solve", self.solve),
            **stats("solver", self.solver),
            **stats("step", self.step),
            "solves_per_step": common.mean(self.solves),
            "failures": sum(self.statuses.values()),
            "failure_statuses": " ".join(f"{k}:{v}" for k, v in self.statuses.items()),
            "steps_over_Ts": int(np.count_nonzero(np.asarray(self.step) > ts)),
            "steps_over_Ts_cpu": int(np.count_nonzero(np.asarray(self.cpu) > ts)),
            # each step over Ts: its wall and CPU time [ms]
            "over_Ts": " ".join(f"{w * 1e3:.1f}/{c * 1e3:.1f}ms"
                                for w, c in zip(self.step, self.cpu, strict=True) if w > ts),
        }  # fmt: skip


def record_sequence(steps: int) -> list[tuple[np.ndarray, np.ndarray, dict[str, float], float]]:
    """States ``(q, q̇_prev, s, t)`` of a closed-loop run of the preset (its own solver)."""
    session = Session(load_preset(PRESET), capacity=1)
    out = []
    for _ in range(steps):
        q, _ = session.read_state()
        out.append((q, session._qdot_prev.copy(), dict(session.progress), session.t))
        session.step()
    return out


def replay(
    states: list,
    configs: tuple[Config, ...],
    *,
    block: int = DEFAULT_BLOCK,
    progress: bool,
    turn: Callable[[], None] | None = None,
) -> list[Series]:
    """Every configuration on every recorded state: ``block`` consecutive steps per
    configuration, the configurations in turn (``block = 1``: interleaved step by step);
    ``turn``, if given, takes one more turn after theirs (the mink baseline's steps)."""
    preset = load_preset(PRESET)
    sessions = []
    for c in configs:
        s = Session(preset, solver=SolverConfig(c.method, c.regularization, None, c.qp_backend),
                    capacity=1, measure_every_step=False, solve_budget=SOLVE_BUDGET)  # fmt: skip
        if not c.kept_basis:  # the same solver, HiGHS for every LP
            budget = s.solver.time_limit_s
            s.solver = Solver(c.method, regularization=c.regularization, kept_basis=False)
            s.solver.time_limit_s = budget
            s.solver.solve(s.compiled.fill(s._state()), time_limit_s=budget)  # primed, as s was
        sessions.append(s)
    series = [Series(c) for c in configs]
    settle_heap()  # as the live loop and the headless run do once they are built
    block = max(1, block)
    chunks = [states[k : k + block] for k in range(0, len(states), block)]
    for chunk in common.progress(chunks, total=len(chunks), desc="replay", enabled=progress):
        for session, ser in zip(sessions, series, strict=True):
            for q, qdot, s, t in chunk:
                session.set_state(q, qdot, s, t)
                c0 = time.process_time()
                rec = session.step()
                ser.add(rec, time.process_time() - c0)
        if turn is not None:
            turn()
    return series


class _Timers:
    """Accumulating timers wrapped around methods of live objects (the phase breakdown)."""

    def __init__(self) -> None:
        self.samples: dict[str, list[float]] = {}
        self._calls: dict[str, float] = {}

    def wrap(self, obj: Any, attr: str, phase: str) -> None:
        inner: Callable[..., Any] = getattr(obj, attr)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self._calls[phase] = self._calls.get(phase, 0.0) + time.perf_counter() - t0

        setattr(obj, attr, timed)

    def end_step(self) -> None:
        for phase, v in self._calls.items():
            self.samples.setdefault(phase, []).append(v)
        self._calls.clear()


def phases(states: list, steps: int) -> dict[str, tuple[float, int]]:
    """Median time of each phase of a wlp-ℓ1 step [µs] over the first ``steps`` states, and
    in how many steps it ran (HiGHS only when the kept-basis check fails)."""
    import mujoco

    preset = load_preset(PRESET)
    session = Session(preset, solver=SolverConfig("wlp", "l1"), capacity=1,
                      measure_every_step=False, solve_budget=SOLVE_BUDGET)  # fmt: skip
    timers = _Timers()
    stack = session.compiled
    solver = session.solver
    lp = solver._impl._lp
    timers.wrap(stack.robot, "update", "kinematics")
    timers.wrap(stack, "fill", "kinematics + task rows")
    timers.wrap(solver, "_refresh", "LP refresh (compiled plan)")
    timers.wrap(lp, "load", "HighsLP.load (copies, range checks)")
    timers.wrap(lp, "_check", "kept-basis check")
    timers.wrap(lp, "_sync", "HiGHS passModel + setBasis (check failed)")
    timers.wrap(lp, "_run", RUN_PHASE)
    timers.wrap(solver, "solve", "Solver.solve (whole)")
    timers.wrap(session, "_record", "telemetry record")
    step_fn = mujoco.mj_step

    def mj_step(m: Any, d: Any) -> None:
        t0 = time.perf_counter()
        step_fn(m, d)
        timers._calls["mj_step × substeps"] = timers._calls.get("mj_step × substeps", 0.0) + (
            time.perf_counter() - t0
        )

    mujoco.mj_step = mj_step
    control = []
    try:
        for q, qdot, s, t in states[:steps]:
            session.set_state(q, qdot, s, t)
            control.append(session.step().control_time_s)
            timers.end_step()
    finally:
        mujoco.mj_step = step_fn
    n = len(control)
    med = {k: (common.median(v) * 1e6, len(v)) for k, v in timers.samples.items()}
    med["task rows"] = (med["kinematics + task rows"][0] - med["kinematics"][0], n)
    solve = med["Solver.solve (whole)"][0]
    parts = ("LP refresh (compiled plan)", "HighsLP.load (copies, range checks)",
             "kept-basis check")  # fmt: skip
    rest = solve - sum(med[k][0] for k in parts if k in med)
    med["solve: weights, extraction, result (check answered)"] = (rest, n)
    med["control step (read q → command)"] = (common.median(control) * 1e6, n)
    return med


def headless_rtf(repeat: int = 3) -> tuple[float, float]:
    """Best real-time factor of the 5 s preset run (wlp-ℓ1), and its wall time [s]."""
    best = None
    for _ in range(repeat):
        run = run_preset(load_preset(PRESET), duration=5.0, method="wlp", regularization="l1")
        m = run.metrics
        if best is None or m.real_time_factor > best[0]:
            best = (m.real_time_factor, m.wall_time_s)
    assert best is not None
    return best


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="length of the sequence")
    p.add_argument("--phase-steps", type=int, default=1000, help="steps of the phase breakdown")
    p.add_argument("--mink-steps", type=int, default=2000,
                   help="calls of the mink baseline (in turns with the replay's)")  # fmt: skip
    p.add_argument(
        "--block",
        type=int,
        default=DEFAULT_BLOCK,
        help="steps a configuration runs in a row (1: interleaved step by step)",
    )
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    out = common.out_dir(args.out)
    ts = load_preset(PRESET).stack.solver.ts
    print(common.header("Control step, dual arm (taskstack bench step)", [
        f"{args.steps} recorded states of {PRESET}, every configuration replays them with the",
        f"live budget (solve ≤ {SOLVE_BUDGET:g}·Ts = {SOLVE_BUDGET * ts * 1e3:.1f} ms), "
        f"{args.block} steps in a row per configuration, in turn; µs.",
        "control = read q → command written; solve = Solver.solve; solver = inside HiGHS/QP;",
        "step = control + telemetry + physics.",
    ]))  # fmt: skip
    t0 = time.perf_counter()
    states = record_sequence(args.steps)
    mink = _mink_loop()
    turn = None
    if mink is not None:  # its steps spread over the replay's turns: the same machine phases
        turns = -(-len(states) // max(1, args.block))
        per_turn = -(-(mink.warmup + args.mink_steps) // turns)
        turn = lambda: mink.run(per_turn)  # noqa: E731
    series = replay(states, CONFIGS, block=args.block, progress=not args.no_progress, turn=turn)
    rows = [s.row(ts) for s in series]
    common.write_csv(out / "step.csv", rows)
    cols = ("control", "solve", "solver")
    headers = ["config", *(f"{c} {q}" for c in cols for q in ("med", "p99", "max")),
               "solves", "failures", "> Ts"]  # fmt: skip
    table = [[r["config"], *(r[f"{c}_{q}_us"] for c in cols for q in ("median", "p99", "max")),
              r["solves_per_step"], r["failures"], r["steps_over_Ts"]] for r in rows]  # fmt: skip
    print(common.format_table(headers, table))
    by = {r["config"]: r for r in rows}
    _over_ts(by, ts)
    _ratios(by)
    ph = phases(states, min(args.phase_steps, len(states)))
    phase_rows = [{"phase": k, "median_us": v, "steps": c} for k, (v, c) in ph.items()]
    common.write_csv(out / "step_phases.csv", phase_rows)
    print("\nPhases of a wlp-ℓ1 step (medians over the steps a phase ran, µs; not additive "
          "exactly):")  # fmt: skip
    print(common.format_table(["phase", "median µs", "steps"],
                              [[k, v, c] for k, (v, c) in ph.items()]))  # fmt: skip
    rtf, wall = headless_rtf()
    print(f"\nHeadless 5 s dual-arm wlp-ℓ1 run (physics, exact metrics, telemetry): {wall:.3f} s "
          f"wall, real-time factor {rtf:.1f}× (best of 3)")  # fmt: skip
    mink_res = _mink(mink, by)
    targets = target_rows(by, ph, rtf)
    common.write_csv(out / "step_targets.csv", targets)
    print("\nTargets (this run, this machine):")
    _print_targets(targets)
    if mink_res is not None:
        relative = relative_rows(by, mink_res["median_us"])
        common.write_csv(out / "step_targets_mink.csv", relative)
        print(f"\nThe same µs targets as multiples of mink.solve_ik in this run "
              f"({mink_res['median_us']:.0f} µs; they were set where it took "
              f"{MINK_REFERENCE_US:g}): "
              "what the code costs against a Python IK step on the same machine")  # fmt: skip
        _print_targets(relative)
    _plot(series, out / "step.png", ts)
    targets_mink = f"{out / 'step_targets_mink.csv'}, " if mink_res is not None else ""
    print(f"\nwrote {out / 'step.csv'}, {out / 'step_phases.csv'}, {out / 'step_targets.csv'}, "
          f"{targets_mink}{out / 'step.png'} ({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    return 0


def _verdict(met: bool | None) -> str:
    return "—" if met is None else "yes" if met else "NO"


def _print_targets(rows: list[dict[str, Any]]) -> None:
    print(common.format_table(["target", "measured", "met"],
                              [[t["target"], t["measured"], _verdict(t["met"])]
                               for t in rows]))  # fmt: skip


def relative_rows(by: dict[str, dict[str, Any]], mink_us: float) -> list[dict[str, Any]]:
    """The µs targets of the control step as multiples of ``mink.solve_ik``'s median call
    (``target / MINK_REFERENCE_US``), against this run's figures divided by this run's mink
    median ``mink_us``: the targets with the machine's Python speed taken out. (HiGHS's
    ``run()`` and the headless run, mostly C++ and MuJoCo, are left out.)"""
    wlp, hqp = "wlp-l1", "hqp-l2 (daqp)"
    figures = [(wlp, "control_median_us", "wlp-ℓ1 control step median", TARGET_CONTROL_MEDIAN_US),
               (wlp, "control_p99_us", "wlp-ℓ1 control step p99", TARGET_CONTROL_P99_US),
               (wlp, "solve_median_us", "wlp-ℓ1 Solver.solve median", TARGET_SOLVE_MEDIAN_US),
               (hqp, "solve_median_us", "hqp (daqp) Solver.solve median",
                TARGET_HQP_MEDIAN_US)]  # fmt: skip
    rows: list[dict[str, Any]] = []
    for config, key, name, target_us in figures:
        r = by.get(config)
        if r is None:
            continue
        bound, ratio = target_us / MINK_REFERENCE_US, r[key] / mink_us
        target = f"{name} ≤ {bound:.2f}× mink ({target_us:g} µs at {MINK_REFERENCE_US:g})"
        measured = f"{ratio:.2f}× ({r[key]:.0f} µs)"
        rows.append({"target": target, "measured": measured, "met": ratio <= bound})
    return rows


def target_rows(
    by: dict[str, dict[str, Any]], ph: dict[str, tuple[float, int]], rtf: float
) -> list[dict[str, Any]]:
    """Each target of the control step against this run's figures (a row per target, ``met``
    None for a figure shown beside one; a configuration missing from ``by`` is left out)."""
    rows: list[dict[str, Any]] = []

    def add(target: str, measured: float, met: bool | None, unit: str = " µs") -> None:
        digits = 2 if unit == "×" else 0
        rows.append({"target": target, "measured": f"{measured:.{digits}f}{unit}", "met": met})

    wlp, ad, hqp = by.get("wlp-l1"), by.get("wlp-adaptive-l1"), by.get("hqp-l2 (daqp)")
    if wlp:
        c_med, c_p99 = wlp["control_median_us"], wlp["control_p99_us"]
        s_med = wlp["solve_median_us"]
        add(f"wlp-ℓ1 control step median ≤ {TARGET_CONTROL_MEDIAN_US:g} µs", c_med,
            c_med <= TARGET_CONTROL_MEDIAN_US)  # fmt: skip
        add(f"wlp-ℓ1 control step p99 ≤ {TARGET_CONTROL_P99_US:g} µs", c_p99,
            c_p99 <= TARGET_CONTROL_P99_US)  # fmt: skip
        add(f"wlp-ℓ1 Solver.solve median ≤ {TARGET_SOLVE_MEDIAN_US:g} µs", s_med,
            s_med <= TARGET_SOLVE_MEDIAN_US)  # fmt: skip
    # run() as the target was set, with HiGHS run every step: its time inside run() per step
    # (the kept-basis check, when on, answers most steps without a run; where it cannot, the
    # LP moved and HiGHS pivots: that median is shown beside it, not judged).
    every = by.get("wlp-l1 (HiGHS every solve)")
    if every:
        run_us = every["solver_median_us"]
        add(f"HiGHS run() median ≤ {TARGET_RUN_MEDIAN_US:g} µs (wlp-ℓ1, HiGHS every solve)",
            run_us, run_us <= TARGET_RUN_MEDIAN_US)  # fmt: skip
    if RUN_PHASE in ph:
        run_us, n = ph[RUN_PHASE]
        add(f"(HiGHS run() + solution on the {n} of the phase run's steps the kept-basis check "
            "did not answer)", run_us, None)  # fmt: skip
    add(f"headless 5 s run ≥ {TARGET_HEADLESS_RTF:g}× real time", rtf, rtf >= TARGET_HEADLESS_RTF,
        "×")  # fmt: skip
    if wlp and ad:
        ratio = ad["solve_median_us"] / wlp["solve_median_us"]
        add(f"wlp-adaptive / wlp per call ≤ {TARGET_ADAPTIVE_RATIO:g}×", ratio,
            ratio <= TARGET_ADAPTIVE_RATIO, "×")  # fmt: skip
    if hqp:
        h_med = hqp["solve_median_us"]
        add(f"hqp (daqp) Solver.solve median ≤ {TARGET_HQP_MEDIAN_US:g} µs, 0 failures "
            f"({hqp['failures']})", h_med,
            h_med <= TARGET_HQP_MEDIAN_US and hqp["failures"] == 0)  # fmt: skip
    over = sum(int(r["steps_over_Ts"]) for r in by.values())
    add(f"no step over Ts, every configuration ({len(by)})", over, over == 0, _steps(over))
    if over:  # shown beside it: how many of them the process itself spent over Ts computing
        cpu = sum(int(r.get("steps_over_Ts_cpu", 0)) for r in by.values())
        add("(of them, steps whose own CPU time exceeded Ts)", cpu, None, _steps(cpu))
    return rows


def _steps(n: int) -> str:
    return " step" if n == 1 else " steps"


def _over_ts(by: dict[str, dict[str, Any]], ts: float) -> None:
    """Each step over Ts with its wall and CPU time: a step whose CPU time stays under Ts took
    longer only because the process was stopped (this VM stalls by itself)."""
    over = {k: r["over_Ts"] for k, r in by.items() if r["over_Ts"]}
    if not over:
        return
    print(f"\nSteps over Ts = {ts * 1e3:g} ms (wall / CPU time of the process, ms): "
          + "; ".join(f"{k}: {v}" for k, v in over.items()))  # fmt: skip


def _ratios(by: dict[str, dict[str, Any]]) -> None:
    wlp, slp, ad = by.get("wlp-l1"), by.get("slp-l1"), by.get("wlp-adaptive-l1")
    if wlp and slp:
        print(f"\nSLP / WLP (ℓ1, same build, same states): per call "
              f"{slp['solve_median_us'] / wlp['solve_median_us']:.2f}×, inside HiGHS "
              f"{slp['solver_median_us'] / wlp['solver_median_us']:.2f}× (medians)")  # fmt: skip
    wlp_h, slp_h = by.get("wlp-l1 (HiGHS every solve)"), by.get("slp-l1 (HiGHS every solve)")
    if wlp_h and slp_h:
        print(f"SLP / WLP, both with HiGHS for every solve: per call "
              f"{slp_h['solve_median_us'] / wlp_h['solve_median_us']:.2f}×, inside HiGHS "
              f"{slp_h['solver_median_us'] / wlp_h['solver_median_us']:.2f}×")  # fmt: skip
    for kept, every in ((wlp, wlp_h), (slp, slp_h)):
        if kept and every:
            print(f"{kept['config']}: the kept-basis check takes Solver.solve from "
                  f"{every['solve_median_us']:.0f} to {kept['solve_median_us']:.0f} µs median "
                  f"({every['solve_median_us'] / kept['solve_median_us']:.2f}×), failures "
                  f"{every['failures']} → {kept['failures']}")  # fmt: skip
    if wlp and ad:
        print(f"wlp-adaptive / wlp per call: {ad['solve_median_us'] / wlp['solve_median_us']:.2f}×")
    dq, pq = by.get("hqp-l2 (daqp)"), by.get("hqp-l2 (proxsuite)")
    if dq and pq:
        print(
            f"hqp proxsuite / daqp per call: {pq['solve_median_us'] / dq['solve_median_us']:.1f}×"
            f" (daqp {dq['solve_median_us']:.0f} µs median, {dq['failures']} failures)"
        )


def _mink_loop() -> MinkLoop | None:
    """The mink baseline's closed loop (None without mink, a benchmark extra)."""
    try:
        from taskstack.benchmarks.mink_baseline import MinkLoop
    except ImportError as err:
        print(f"\nmink baseline skipped: {err} (pip install taskstack[mink])")
        return None
    return MinkLoop()


def _mink(loop: MinkLoop | None, by: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
    """``mink.solve_ik`` on the same model, timed in turns with the replay (None without
    mink)."""
    if loop is None or not loop.call:
        return None
    res = loop.summary()
    print(f"\n{res['tool']} solve_ik ({res['solver']}), dual iiwa, {', '.join(res['tasks'])}; "
          f"{', '.join(res['limits'])}: {res['median_us']:.0f} µs median per call (p99 "
          f"{res['p99_us']:.0f}; QP build {res['median_build_us']:.0f}, inside the solver "
          f"{res['median_solver_us']:.0f}), {res['failures']} failures")  # fmt: skip
    wlp = by.get("wlp-l1")
    if wlp:
        print(f"strict wlp-ℓ1 control step / mink call: "
              f"{wlp['control_median_us'] / res['median_us']:.2f}×; Solver.solve / mink call: "
              f"{wlp['solve_median_us'] / res['median_us']:.2f}×")  # fmt: skip
    return res


def _plot(series: list[Series], path: Path, ts: float) -> None:
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.5))
    data = [np.asarray(s.control) * 1e6 for s in series]
    ax.boxplot(data, whis=(1, 99), showfliers=False)
    ax.set_xticks(range(1, len(series) + 1), [s.config.label for s in series], rotation=30,
                  ha="right", fontsize=8)  # fmt: skip
    ax.axhline(SOLVE_BUDGET * ts * 1e6, color="tab:red", lw=0.8, label="solve budget")
    ax.set_yscale("log")
    ax.set_ylabel("control step [µs] (box: quartiles, whiskers: p1–p99)")
    ax.set_title("Dual-arm control step per configuration (same states)")
    common.save_figure(fig, [ax], path)
