"""One control step of every method on the same dual-arm sequence (``taskstack bench step``).

A closed-loop run of ``dual_arm_assembly`` records ``--steps`` states; every configuration
then replays them, one ``Session`` each put at the recorded state before each step, so every
method solves the same problems with its own kept solver. The configurations take turns in
blocks of ``--block`` steps (a control loop's caches, machine noise shared alike), each with
the live loop's budget (``SOLVE_BUDGET × Ts``). Timed: *control* (read q → command written),
*solve* (``Solver.solve``), *solver* (inside HiGHS/QP or the kept-basis check), *step*
(control + telemetry + physics) and each step's CPU time (a step over Ts whose CPU time stayed
under it was stopped, not computing). Also: "(HiGHS every solve)" rows (``kept_basis=False``),
the phases of a wlp-ℓ1 step, the headless real-time factor and, with mink installed,
``mink.solve_ik`` in turns with the replay. The targets (:mod:`.step_targets`) are judged on
the run's own figures, never asserted. Writes ``step.csv``, ``step_phases.csv``,
``step_targets.csv`` (+ ``step_targets_mink.csv``) and ``step.png`` to ``--out``.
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
from taskstack.benchmarks.step_targets import (
    RUN_PHASE,
    print_targets,
    relative_rows,
    target_rows,
)
from taskstack.hlp import kernels
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.wlp_fused import KeptWLPStep
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.hlp.solver import Solver
from taskstack.presets import load_preset
from taskstack.server.sim import records
from taskstack.server.sim.headless import run_preset
from taskstack.server.sim.heap import settle_heap
from taskstack.server.sim.session import SOLVE_BUDGET, Session
from taskstack.server.sim.telemetry import StepRecord

if TYPE_CHECKING:
    from taskstack.benchmarks.mink_baseline import MinkLoop

PRESET = "dual_arm_assembly"
DEFAULT_STEPS = 5000
DEFAULT_BLOCK = 50  # steps a configuration runs in a row before the next one takes its turn


@dataclass(frozen=True)
class Config:
    """One benchmarked solver configuration."""

    method: Method
    regularization: Regularization
    qp_backend: QPBackend | None = None  # None: the default (its name left out of the label)
    kept_basis: bool = True  # False: HiGHS runs for every LP solve (Solver(kept_basis=False))

    @property
    def settings(self) -> SolverSettings:
        return SolverSettings(self.method, self.regularization, self.qp_backend or QPBackend.DAQP)

    @property
    def label(self) -> str:
        qp = f" ({self.qp_backend})" if self.qp_backend else ""
        every = "" if self.kept_basis else " (HiGHS every solve)"
        return f"{self.method}-{self.regularization}{qp}{every}"


CONFIGS = (
    Config(Method.WLP, Regularization.L1),
    Config(Method.WLP, Regularization.L1, kept_basis=False),
    Config(Method.WLP_ADAPTIVE, Regularization.L1),
    Config(Method.SLP, Regularization.L1),
    Config(Method.SLP, Regularization.L1, kept_basis=False),
    Config(Method.DT, Regularization.L1),
    Config(Method.WLP, Regularization.L2, QPBackend.DAQP),
    Config(Method.WLP, Regularization.L2, QPBackend.PROXSUITE),
    Config(Method.WLP_ADAPTIVE, Regularization.L2, QPBackend.DAQP),
    Config(Method.SLP, Regularization.L2, QPBackend.DAQP),
    Config(Method.DT, Regularization.L2, QPBackend.DAQP),
    Config(Method.HQP, Regularization.L2, QPBackend.DAQP),
    Config(Method.HQP, Regularization.L2, QPBackend.PROXSUITE),
)
WLP_L1 = CONFIGS[0]  # the configuration the targets and the phase breakdown are about
KEPT_PHASE = "HighsLP.solve, the kept basis answered"  # the phase timer's labels
FUSED_PHASE = "fused step: refresh, check (pivots), report (KeptWLPStep.solve)"
_STEP_RECORD = records.step_record


@dataclass
class Series:
    """What one configuration measured over the sequence."""

    config: Config
    control: list[float] = field(default_factory=list)  # [s]
    solve: list[float] = field(default_factory=list)
    solver: list[float] = field(default_factory=list)
    step: list[float] = field(default_factory=list)
    # the process's CPU time over the same step (time.process_time): far below the wall time,
    # the process was not running (stopped from outside), not computing
    cpu: list[float] = field(default_factory=list)
    solves: list[int] = field(default_factory=list)
    statuses: dict[str, int] = field(default_factory=dict)
    block: int = 1  # steps per turn: the first of each ran after the other configurations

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

        in_turn = [c for i, c in enumerate(self.control) if i % self.block]
        return {
            "config": self.config.label,
            **stats("control", self.control),
            # the p99 without each turn's first step (colder than any step of a control loop:
            # the other configurations and mink ran in between)
            "control_p99_in_turn_us": common.percentile(in_turn, 99) * us,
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
        out.append((q, session.qdot_prev, dict(session.progress), session.t))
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
        s = Session(preset, solver=c.settings, capacity=1, measure_every_step=False,
                    solve_budget=SOLVE_BUDGET)  # fmt: skip
        if not c.kept_basis:  # the same solver, HiGHS for every LP
            budget = s.solver.time_limit_s
            s.solver = Solver.from_settings(c.settings, kept_basis=False, time_limit_s=budget)
            s.solver.solve(
                s.compiled.fill(s.stack_state()), time_limit_s=budget
            )  # primed, as s was
        sessions.append(s)
    series = [Series(c, block=max(1, block)) for c in configs]
    kernels.warm_up()  # loaded before the first step, as the live loop does (server/live/warm)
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
    """Accumulating timers wrapped around public methods of live objects (the phases)."""

    def __init__(self) -> None:
        self.samples: dict[str, list[float]] = {}
        self.calls: dict[str, float] = {}  # the step under way: phase → time [s]

    def add(self, phase: str, seconds: float) -> None:
        self.calls[phase] = self.calls.get(phase, 0.0) + seconds

    def wrap(self, obj: Any, attr: str, phase: str) -> None:
        inner: Callable[..., Any] = getattr(obj, attr)

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return inner(*args, **kwargs)
            finally:
                self.add(phase, time.perf_counter() - t0)

        setattr(obj, attr, timed)

    def end_step(self, split: str | None = None, label: str = "") -> None:
        """Close the step; the phase ``split`` is booked as ``label`` instead."""
        if split is not None and split in self.calls:
            self.calls[label] = self.calls.pop(split)
        for phase, v in self.calls.items():
            self.samples.setdefault(phase, []).append(v)
        self.calls.clear()


def phases(states: list, steps: int) -> dict[str, tuple[float, int]]:
    """Median time of each phase of a wlp-ℓ1 step [µs] over the first ``steps`` states, and
    in how many steps it ran (HiGHS only when the kept-basis check fails)."""
    import mujoco

    preset = load_preset(PRESET)
    session = Session(preset, solver=WLP_L1.settings, capacity=1, measure_every_step=False,
                      solve_budget=SOLVE_BUDGET)  # fmt: skip
    timers = _Timers()
    stack = session.compiled
    solver = session.solver
    lp = solver.highs_lp
    assert lp is not None  # an LP method
    timers.wrap(stack.robot, "update", "kinematics")
    timers.wrap(stack, "fill_at", "kinematics + task rows")
    refresh = ElasticLP.refresh  # on the class: a plan the solver compiles anew is timed too
    timers.wrap(ElasticLP, "refresh", "LP refresh (compiled plan)")
    timers.wrap(lp, "load", "HighsLP.load (copies, range checks)")
    timers.wrap(lp, "solve", KEPT_PHASE)
    fused_solve = KeptWLPStep.solve  # on the class: the solver makes its own on the first call
    timers.wrap(KeptWLPStep, "solve", FUSED_PHASE)
    timers.wrap(solver, "solve", "Solver.solve (whole)")
    last: list[SolveResult] = []  # the step's result: did the kept basis answer?
    timed_solve = solver.solve

    def solve_kept(*args: Any, **kwargs: Any) -> SolveResult:
        last[:] = [timed_solve(*args, **kwargs)]
        return last[0]

    solver.solve = solve_kept  # type: ignore[method-assign]
    timers.wrap(records, "step_record", "telemetry record")
    step_fn = mujoco.mj_step

    def mj_step(m: Any, d: Any) -> None:
        t0 = time.perf_counter()
        step_fn(m, d)
        timers.add("mj_step × substeps", time.perf_counter() - t0)

    mujoco.mj_step = mj_step
    control = []
    try:
        for q, qdot, s, t in states[:steps]:
            session.set_state(q, qdot, s, t)
            rec = session.step()
            control.append(rec.control_time_s)
            ran_highs = bool(last) and last[0].kept_basis_solves < last[0].solves
            last.clear()
            timers.end_step(KEPT_PHASE if ran_highs else None, RUN_PHASE)
    finally:
        mujoco.mj_step = step_fn
        records.step_record = _STEP_RECORD
        ElasticLP.refresh = refresh  # type: ignore[method-assign]
        KeptWLPStep.solve = fused_solve  # type: ignore[method-assign]
    n = len(control)
    med = {k: (common.median(v) * 1e6, len(v)) for k, v in timers.samples.items()}
    med["task rows"] = (med["kinematics + task rows"][0] - med["kinematics"][0], n)
    solve = med["Solver.solve (whole)"][0]
    fused = med.get(FUSED_PHASE)
    if fused is not None:
        med["solve: around the fused step"] = (solve - fused[0], n)
    else:
        parts = ("LP refresh (compiled plan)", "HighsLP.load (copies, range checks)", KEPT_PHASE)
        rest = solve - sum(med[k][0] for k in parts if k in med)
        med["solve: weights, extraction, result (check answered)"] = (rest, n)
    med["control step (read q → command)"] = (common.median(control) * 1e6, n)
    return med


def headless_rtf(repeat: int = 3) -> tuple[float, float]:
    """Best real-time factor of the 5 s preset run (wlp-ℓ1), and its wall time [s]."""
    best = None
    for _ in range(repeat):
        run = run_preset(load_preset(PRESET), duration=5.0, solver=WLP_L1.settings)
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
    p.add_argument("--ts", type=float, default=None,
                   help="instead: the closed-loop run at this period [s], steps' CPU time vs Ts "
                        "(0.001: the dual_arm_assembly_1khz preset)")  # fmt: skip
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    if args.ts is not None:
        from taskstack.benchmarks import step_rate

        return step_rate.run(args)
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
    if mink_res is not None:
        relative = relative_rows(by, mink_res["median_us"])
        common.write_csv(out / "step_targets_mink.csv", relative)
        print(f"\nTargets: multiples of mink.solve_ik's median call in this run "
              f"({mink_res['median_us']:.0f} µs, the same machine and phases)")  # fmt: skip
        print_targets(relative)
    else:
        print("\nTargets as multiples of mink.solve_ik: not judged without mink")
    targets = target_rows(by, ph, rtf)
    common.write_csv(out / "step_targets.csv", targets)
    print("\nBeside them: the absolute µs targets and the rest (this run, this machine):")
    print_targets(targets)
    _plot(series, out / "step.png", ts)
    targets_mink = f"{out / 'step_targets_mink.csv'}, " if mink_res is not None else ""
    print(f"\nwrote {out / 'step.csv'}, {out / 'step_phases.csv'}, {out / 'step_targets.csv'}, "
          f"{targets_mink}{out / 'step.png'} ({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    return 0


def _over_ts(by: dict[str, dict[str, Any]], ts: float) -> None:
    """Each step over Ts with its wall and CPU time: a step whose CPU time stays under Ts took
    longer only because the process was stopped from outside."""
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
