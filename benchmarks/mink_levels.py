"""Strict vs weighted priorities on the dual iiwa14: ``mink.solve_ik`` (DAQP) and the adapter.

The scene is :mod:`taskstack.benchmarks.mink_baseline`'s (the ``dual_arm_assembly`` preset with
mink objects). Four methods answer each step: the strict stack of :func:`strict_stack`
(``strict``: adaptive WLP, ℓ1; ``strict hqp``: lexicographic least squares, ℓ2) and
``mink.solve_ik`` on the same task objects with their costs (``weighted split``: the five
tasks; ``weighted 2 frames``: two pose frame tasks and the posture task, what a mink user
writes — the same QP objective). Reported per method and scene: time per call, the level
violations of each answer measured on the strict stack's rows, and how many steps are
lexicographically worse or better than ``strict``'s. Scenes: ``free``, ``clearance`` (+ the
tool clearance) and ``tracking`` (targets circling faster than the tools can follow, the
position levels violated: :mod:`.mink_tracking`). The closed loop, the block timing and what
each timing includes: :func:`run_levels`. The strict / weighted-split ratio of median calls is
printed against ``TARGETS``; timings are never asserted in tests.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from taskstack.benchmarks import common
from taskstack.hlp.settings import Method, Regularization

LEVEL_NAMES = ("vertical tools", "left tool", "right tool", "posture")
LEVEL_UNITS = ("rad", "m", "m", "rad")
METHODS = ("weighted 2 frames", "weighted split", "strict", "strict hqp")
STRICT = ("strict", "strict hqp")
SCENES = ("free", "clearance", "tracking")
DEFAULT_STEPS = 1000
WARMUP = 20
BLOCK = 50  # consecutive steps one method is timed on before the next one's turn
# median call at most this multiple of mink.solve_ik's on the same five tasks (weighted split)
TARGETS = {"strict": 1.0, "strict hqp": 0.8}
VIOLATED = 1e-6  # [m] a position level's ℓ1 violation above this counts the call as violated


def strict_stack(
    scene: Any,
    *,
    method: Method = Method.WLP_ADAPTIVE,
    regularization: Regularization = Regularization.L1,
) -> Any:
    """The strict stack of the scene's split tasks, highest level first: ``vertical tools``
    (two orientation-only ``FrameTask`` s, rad), ``left tool`` (the left tool tip's
    position-only ``FrameTask``, m), ``right tool`` (the right one's, m: the preset's right arm
    yields to the left one), ``posture`` (``PostureTask``, rad); the scene's limits as hard
    rows. With ``Method.HQP`` and ℓ2 it is the same stack as a lexicographic least-squares
    hierarchy (DAQP's): strict priorities with the weighted QP's measure of each level (what
    an "IK-HQP" user asks for), where the default minimises each level's ℓ1 violation."""
    from taskstack.integrations.mink import StrictIK

    o, p = scene.orientations, scene.positions
    return StrictIK(
        [[o["left"], o["right"]], [p["left"]], [p["right"]], [scene.posture]],
        limits=scene.limits,
        method=method,
        regularization=regularization,
        names=LEVEL_NAMES,
    )


def split_tasks(scene: Any) -> list[Any]:
    """The strict stack's five tasks, flat, for ``mink.solve_ik``."""
    o, p = scene.orientations, scene.positions
    return [o["left"], o["right"], p["left"], p["right"], scene.posture]


@dataclass
class Trace:
    """Per-step results of one method on one scene."""

    scene: str
    method: str
    call_us: list[float] = field(default_factory=list)
    solver_us: list[float] = field(default_factory=list)
    solve_us: list[float] = field(default_factory=list)
    violations: list[np.ndarray] = field(default_factory=list)
    hard: list[float] = field(default_factory=list)
    solves: list[int] = field(default_factory=list)  # LP/QP solves per call (strict only)
    failures: int = 0


def run_levels(
    *, steps: int = DEFAULT_STEPS, scene: str = "free", show_progress: bool = True
) -> list[Trace]:
    """The closed loop on ``scene`` (``free`` or ``clearance``) recorded, then every method
    timed on it in blocks.

    The loop (``dt = TS``) is driven by a strict stack, whose answer integrates the
    configuration. Every method is then timed on that recorded sequence of configurations and
    targets in blocks: ``BLOCK`` consecutive steps of one method, then the same steps of the
    next. Each method so runs as in a user's loop (its call after its own previous call, hot
    started from the previous step) and all see the same states and phases of the machine;
    interleaving the calls step by step instead would let one mink call warm the cache for the
    other (the same code on the same configuration). The timed strict stacks are fresh and
    warmed up on the first ``WARMUP`` steps. Each answer's level violations are evaluated on
    the strict stack's rows (:meth:`StrictIK.violations`, ℓ1 in each level's units).

    Timings (``time.perf_counter``, µs per call; warm-up steps excluded): **call** = the whole
    ``mink.solve_ik`` call (limit check, every task residual and limit row, the dense QP,
    qpsolvers' DAQP interface) or the whole ``StrictIK.solve`` call (limit check, every task's
    error and Jacobian and every limit's rows, ``HierarchicalProblem``, ``Solver.solve``);
    **solve** = the QP/LP call alone: a second, identical
    ``qpsolvers.solve_problem(mink.build_ik(...), "daqp")`` timed around the solve only, or
    ``SolveResult.wall_time_s``; **solver** = inside ``daqp.solve`` (qpsolvers'
    ``solve_time``) or ``SolveResult.solver_time_s`` (inside HiGHS ``run`` or DAQP). Targets,
    violation evaluation and integration are outside every timing.
    """
    from taskstack.benchmarks.mink_baseline import TS, make_scene
    from taskstack.benchmarks.mink_tracking import make_tracking_scene

    sc = (
        make_tracking_scene() if scene == "tracking" else make_scene(collision=scene == "clearance")
    )
    cfg = sc.configuration
    n = WARMUP + steps
    qs = []
    loop = strict_stack(sc)  # drives the recorded loop; the timed stacks are fresh
    for k in common.progress(range(n), total=n, desc=f"{scene} loop", enabled=show_progress):
        sc.set_targets(k * TS)
        qs.append(cfg.q.copy())
        v = loop.solve(cfg, TS).v
        if v is None:  # (never seen) the loop goes on with mink's answer
            v = _mink_call(cfg, split_tasks(sc), sc.limits)()[0]
        if v is not None:
            cfg.integrate_inplace(v, TS)
    stacks = {
        "strict": strict_stack(sc),
        "strict hqp": strict_stack(sc, method=Method.HQP, regularization=Regularization.L2),
    }
    flat = {"weighted 2 frames": sc.baseline_tasks, "weighted split": split_tasks(sc)}
    calls: dict[str, Any] = {m: _mink_call(cfg, tasks, sc.limits) for m, tasks in flat.items()}
    traces = {m: Trace(scene, m) for m in METHODS}
    calls.update({m: _strict_call(cfg, stack, traces[m].solves) for m, stack in stacks.items()})
    answers: dict[str, list[np.ndarray | None]] = {m: [] for m in METHODS}

    def at(k: int) -> None:
        sc.set_targets(k * TS)
        cfg.update(qs[k])

    blocks = list(range(0, n, BLOCK))
    for b0 in common.progress(blocks, total=len(blocks), desc=scene, enabled=show_progress):
        for m in METHODS:
            tr = traces[m]
            for k in range(b0, min(b0 + BLOCK, n)):
                at(k)
                t0 = time.perf_counter()
                v, solve_us, solver_us = calls[m]()
                call_us = (time.perf_counter() - t0) * 1e6
                if k >= WARMUP:
                    answers[m].append(v)
                    tr.call_us.append(call_us)
                    if solve_us is not None:
                        tr.solve_us.append(solve_us)
                        tr.solver_us.append(solver_us)
            if m in flat:  # the QP alone, a second identical solve, after the block
                for k in range(max(b0, WARMUP), min(b0 + BLOCK, n)):
                    at(k)
                    solve_us, solver_us = _mink_qp(cfg, flat[m], sc.limits)
                    tr.solve_us.append(solve_us)
                    tr.solver_us.append(solver_us)
    ref = stacks["strict"]
    for j, k in enumerate(range(WARMUP, n)):
        at(k)
        for m in METHODS:
            v, tr = answers[m][j], traces[m]
            if v is None:
                tr.failures += 1
                tr.violations.append(np.full(len(LEVEL_NAMES), np.nan))
                tr.hard.append(np.nan)
            else:
                tr.violations.append(ref.violations(cfg, v, TS))
                tr.hard.append(ref.hard_violation(cfg, v, TS))
    return list(traces.values())


_Call = tuple[np.ndarray | None, float | None, float | None]  # v, solve µs, solver µs


def _mink_call(cfg: Any, tasks: list[Any], limits: list[Any]) -> Any:
    """``mink.solve_ik`` on ``tasks`` (its solve times come from :func:`_mink_qp`)."""
    import mink
    from taskstack.benchmarks.mink_baseline import TS

    def call() -> _Call:
        try:
            return mink.solve_ik(cfg, tasks, TS, solver="daqp", limits=limits), None, None
        except mink.NoSolutionFound:
            return None, None, None

    return call


def _mink_qp(cfg: Any, tasks: list[Any], limits: list[Any]) -> tuple[float, float]:
    """The QP of ``mink.solve_ik`` built again and solved once: µs of the solve, inside DAQP."""
    import mink
    import qpsolvers
    from taskstack.benchmarks.mink_baseline import TS

    problem = mink.build_ik(cfg, tasks, TS, limits=limits)
    t0 = time.perf_counter()
    sol = qpsolvers.solve_problem(problem, solver="daqp")
    return (time.perf_counter() - t0) * 1e6, float(sol.solve_time) * 1e6


def _strict_call(cfg: Any, stack: Any, solves: list[int]) -> Any:
    """``StrictIK.solve``; each call's solve count appended to ``solves``."""
    from taskstack.benchmarks.mink_baseline import TS

    def call() -> _Call:
        sol = stack.solve(cfg, TS)
        r = sol.result
        solves.append(r.solves)
        return sol.v, r.wall_time_s * 1e6, r.solver_time_s * 1e6

    return call


def lex_compare(a: np.ndarray, b: np.ndarray) -> int:
    """+1 when ``a`` is lexicographically worse than ``b`` (LEVEL_MATCH tolerances), −1 better."""
    from taskstack.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL

    for x, y in zip(a, b, strict=True):
        if abs(x - y) > LEVEL_MATCH_ABS + LEVEL_MATCH_REL * abs(y):
            return 1 if x > y else -1
    return 0


def summarize(traces: Sequence[Trace]) -> list[dict[str, Any]]:
    """One row per (scene, method): timings, violations per level, lexicographic comparison."""
    rows = []
    for tr in traces:
        ref = next(t for t in traces if t.scene == tr.scene and t.method == "strict")
        mink_split = next(t for t in traces if t.scene == tr.scene and t.method == "weighted split")
        v = np.array(tr.violations)
        cmp = [
            lex_compare(a, b)
            for a, b in zip(tr.violations, ref.violations, strict=True)
            if np.all(np.isfinite(a)) and np.all(np.isfinite(b))
        ]
        row: dict[str, Any] = {
            "scene": tr.scene,
            "method": tr.method,
            "steps": len(tr.call_us),
            "median_us": common.median(tr.call_us),
            "p99_us": common.percentile(tr.call_us, 99),
            "median_solve_us": common.median(tr.solve_us),
            "median_solver_us": common.median(tr.solver_us),
            "vs_weighted_split": common.median(tr.call_us) / common.median(mink_split.call_us),
            "lex_worse_than_strict": int(sum(c > 0 for c in cmp)),
            "lex_better_than_strict": int(sum(c < 0 for c in cmp)),
            "max_hard_violation": float(np.nanmax(tr.hard)) if tr.hard else float("nan"),
            "failures": tr.failures,
            # calls whose answer leaves a tool's position level violated (levels 2–3)
            "position_violated_share": float(np.mean(np.any(v[:, 1:3] > VIOLATED, axis=1)))
            if v.size else float("nan"),
            "solves_per_call": common.mean(tr.solves[-len(tr.call_us):]) if tr.solves else None,
        }  # fmt: skip
        for i, name in enumerate(LEVEL_NAMES):
            key = name.replace(" ", "_")
            row[f"mean_{key}"] = float(np.nanmean(v[:, i])) if v.size else float("nan")
            row[f"max_{key}"] = float(np.nanmax(v[:, i])) if v.size else float("nan")
        rows.append(row)
    return rows


def _columns(stat: str) -> list[tuple[str, str]]:
    return [
        (f"{stat} {n} [{u}]", f"{stat}_{n.replace(' ', '_')}")
        for n, u in zip(LEVEL_NAMES, LEVEL_UNITS, strict=True)
    ]


TIME_COLUMNS = [
    ("scene", "scene"),
    ("method", "method"),
    ("median µs", "median_us"),
    ("p99 µs", "p99_us"),
    ("solve median µs", "median_solve_us"),
    ("solver median µs", "median_solver_us"),
    ("× weighted split", "vs_weighted_split"),
    ("lex worse than strict", "lex_worse_than_strict"),
    ("lex better than strict", "lex_better_than_strict"),
    ("position levels violated", "position_violated_share"),
    ("solves / call", "solves_per_call"),
    ("fail", "failures"),
]


def plot(traces: Sequence[Trace], path: Path) -> Path:
    """Per-call time and the two highest levels' violations, per scene."""
    plt = common.pyplot()
    scenes = sorted({t.scene for t in traces}, key=SCENES.index)
    fig, axes = plt.subplots(len(scenes), 2, figsize=(12, 4 * len(scenes)), squeeze=False)
    for row, scene in zip(axes, scenes, strict=True):
        for tr in (t for t in traces if t.scene == scene):
            steps = np.arange(len(tr.call_us))
            row[0].plot(steps, tr.call_us, lw=0.6, label=tr.method)
            v = np.array(tr.violations)
            if tr.method != "weighted 2 frames":  # same QP as "weighted split"
                for i in (0, 1, 2):
                    row[1].plot(
                        steps,
                        v[:, i] + 1e-16,
                        lw=0.8,
                        ls={"strict": "--", "strict hqp": ":"}.get(tr.method, "-"),
                        color=f"C{i}",
                        label=f"{tr.method}: {LEVEL_NAMES[i]} [{LEVEL_UNITS[i]}]",
                    )
        row[0].set(yscale="log", xlabel="step", ylabel="µs per call", title=f"{scene}: call time")
        row[1].set(
            yscale="log",
            xlabel="step",
            ylabel="ℓ1 violation",
            title=f"{scene}: level violations (floored at 1e-16)",
        )
    return common.save_figure(fig, [ax for r in axes for ax in r], path)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--steps",
        type=int,
        default=DEFAULT_STEPS,
        help=f"timed control steps per scene (default {DEFAULT_STEPS})",
    )
    p.add_argument(
        "--scenes",
        nargs="+",
        choices=SCENES,
        default=list(SCENES),
        help="free: configuration + velocity limits; clearance: + tool clearance; tracking: "
        "targets circling faster than the tools can follow",
    )
    common.add_common_arguments(p, seed_help="unused (the scene is deterministic)")


TITLE = "Strict vs weighted priorities: mink.solve_ik (DAQP) vs the adapter's strict stack"
WHAT = (
    "strict = wlp-adaptive, ℓ1 regularisation; strict hqp = lexicographic least squares "
    "(DAQP hierarchy), ℓ2 regularisation. call = the whole mink.solve_ik / StrictIK.solve "
    "call (task and limit rows, QP/LP build, solve); solve = the QP/LP call alone: "
    "qpsolvers.solve_problem (a second, identical solve) / Solver.solve "
    "(SolveResult.wall_time_s); solver = inside daqp.solve / inside HiGHS run or DAQP. "
    "× weighted split = median call / median of mink.solve_ik on the same five "
    "tasks. lex worse/better = steps whose level violations are lexicographically worse/better "
    "than strict's (LEVEL_MATCH tolerances)."
)


def run(args: argparse.Namespace) -> int:
    """Run from parsed arguments: print the tables, write CSV + PNG."""
    if args.steps < 1:
        print("mink: --steps must be ≥ 1")
        return 2
    try:
        import mink  # noqa: F401
    except ImportError:
        print("mink: needs mink and daqp: pip install 'taskstack[mink]'")
        return 2
    out = common.out_dir(args.out)
    report = out / "mink_levels.md"
    report.write_text("", encoding="utf-8")
    levels = ", ".join(f"{n} [{u}]" for n, u in zip(LEVEL_NAMES, LEVEL_UNITS, strict=True))
    lines = [
        TITLE,
        "=" * len(TITLE),
        f"Dual iiwa14 (15 joints), dt = 0.005 s, {args.steps} steps per scene after {WARMUP} "
        "warm-up steps; the closed loop on the strict answer recorded, then each method timed on "
        f"it in blocks of {BLOCK} consecutive steps, in turn. Levels: {levels}.",
        WHAT,
        "",
    ]
    common.emit("\n".join(lines), report)
    traces: list[Trace] = []
    for scene in args.scenes:
        traces += run_levels(steps=args.steps, scene=scene, show_progress=not args.no_progress)
    rows = summarize(traces)
    for title, cols in (
        ("Timing", TIME_COLUMNS),
        ("Mean ℓ1 violation per call", TIME_COLUMNS[:2] + _columns("mean")),
        ("Max ℓ1 violation per call", TIME_COLUMNS[:2] + _columns("max")),
    ):
        common.emit(f"\n{title}\n", report)
        common.emit(
            common.format_table([h for h, _ in cols], [[r[k] for _, k in cols] for r in rows]),
            report,
        )
    common.emit("\nTargets: median call as a multiple of mink.solve_ik on the same five "
                "tasks (weighted split); the two-frame mink call beside it, not judged\n",
                report)  # fmt: skip
    common.emit(common.format_table(["scene", "method", "target", "measured", "met",
                                     "vs weighted 2 frames"],
                                    _target_rows(rows, args.scenes)), report)  # fmt: skip
    common.write_csv(out / "mink_levels_summary.csv", rows)
    common.write_csv(out / "mink_levels_steps.csv", _step_rows(traces))
    plot(traces, out / "mink_levels.png")
    common.emit(
        f"\nwrote {out}/mink_levels_summary.csv, mink_levels_steps.csv, "
        "mink_levels.png, mink_levels.md",
        report,
    )
    return 0


def _target_rows(rows: list[dict[str, Any]], scenes: Sequence[str]) -> list[list[Any]]:
    """One row per scene and strict method: its median call / mink's, against ``TARGETS``."""
    out = []
    for scene in scenes:
        by = {r["method"]: r for r in rows if r["scene"] == scene}
        for name in STRICT:
            ratio = by[name]["median_us"] / by["weighted split"]["median_us"]
            two = by[name]["median_us"] / by["weighted 2 frames"]["median_us"]
            out.append([scene, name, f"≤ {TARGETS[name]:g}×", f"{ratio:.2f}×",
                        "yes" if ratio <= TARGETS[name] else "NO", f"{two:.2f}×"])  # fmt: skip
    return out


def _step_rows(traces: Sequence[Trace]) -> list[dict[str, Any]]:
    rows = []
    for tr in traces:
        for k, (us, sus, v) in enumerate(zip(tr.call_us, tr.solver_us, tr.violations, strict=True)):
            rows.append(
                {
                    "scene": tr.scene,
                    "method": tr.method,
                    "step": k,
                    "call_us": us,
                    "solver_us": sus,
                    "violations": tuple(float(x) for x in v),
                }
            )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m taskstack.benchmarks.mink_levels",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
