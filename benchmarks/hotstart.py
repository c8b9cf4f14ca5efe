"""Hot-started control loop on a dual-arm-sized problem (letter §V-D, Fig. 4).

A synthetic stand-in with the dual-arm stack's *structure* and sizes but no robot kinematics
(:func:`step_problem`): 17 variables, a hard level of velocity, acceleration, joint and
progress bounds, then orientation + collision rows (L1), path rows (L2) and two progress
targets (L3, L4). Its blocks vary smoothly in time and its collision bound dips, so levels
conflict and recover as on the robot. The states are recorded once by a closed-loop SLP run
(:func:`record_sequence`); every method then solves the *same* problems, one persistent
``Solver`` per method, the methods interleaved step by step (:func:`run_hotstart`).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from taskstack.benchmarks import common
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.result import SolveResult, Verification
from taskstack.hlp.settings import Method, Regularization
from taskstack.hlp.solver import Solver
from taskstack.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL

N = 17
LEFT, RIGHT = np.arange(0, 7), np.arange(7, 14)
THETA, S_L, S_R = 14, 15, 16
TS = 0.005  # [s]
VMAX = np.deg2rad(50.0)  # [rad/s]
AMAX = np.deg2rad(150.0)  # [rad/s²]
Q_LIM = np.array([2.967, 2.094, 2.967, 2.094, 2.967, 2.094, 3.054])  # [rad], per arm joint
Q0 = np.array([-0.5536, 0.1867, -0.1323, -2.0676, 0.0312, 0.8890, -0.7033,
               0.3615, 0.1956, 0.3434, -2.0676, -0.0843, 0.8913, 0.7513])  # fmt: skip
D_L = np.array([0.3, 0.44, -0.15])  # path directions B − A (letter §V-D)
D_R = np.array([0.3, -0.44, -0.15])
SDOT_L, SDOT_R = 0.25, 0.5  # [1/s]
OMEGA = 2.0 * np.pi / 2.0  # [rad/s] variation of the Jacobian-like blocks
DEFAULT_STEPS = 1000
TARGET_SPEEDUP = 5.0


@dataclass(frozen=True)
class Family:
    """Fixed random blocks of the synthetic dual-arm stack (``A0``, ``A1`` per block)."""

    W0: np.ndarray  # (2 arms, 2, 8)
    W1: np.ndarray
    J0: np.ndarray  # (2 arms, 3, 8)
    J1: np.ndarray
    r_phase: np.ndarray  # (2, 3)

    @staticmethod
    def make(seed: int) -> Family:
        rng = np.random.default_rng(seed)
        return Family(
            W0=rng.standard_normal((2, 2, 8)),
            W1=rng.standard_normal((2, 2, 8)),
            J0=0.3 * rng.standard_normal((2, 3, 8)),
            J1=0.3 * rng.standard_normal((2, 3, 8)),
            r_phase=rng.uniform(0.0, 2.0 * np.pi, (2, 3)),
        )


def _arm_cols(arm: int) -> np.ndarray:
    return np.append(LEFT if arm == 0 else RIGHT, THETA)


def clearance(t: float) -> float:
    """``h(t)`` of the collision row: dips below what the progress targets need (≈0.33)."""
    return 0.25 + 0.3 * np.sin(2.0 * np.pi * t / 2.5)


def step_problem(fam: Family, t: float, q: np.ndarray, s: np.ndarray,
                 x_prev: np.ndarray) -> HierarchicalProblem:  # fmt: skip
    """The hierarchical problem of the step at time ``t`` and state (q, s, x_prev).

    Variables ``x = [q̇_L (7), q̇_R (7), θ̇, ṡ_L, ṡ_R]``. Hard level: 46 two-sided rows on
    single variables — |q̇| ≤ ``VMAX`` (15), |q̇ − q̇_prev| ≤ ``AMAX``·Ts (15), arm joint limits
    ``q_min ≤ q + Ts·q̇ ≤ q_max`` (14), progress ``0 ≤ s + Ts·ṡ ≤ 1`` (2) — which the elastic
    LP folds into column bounds. Then L1: orientation rows ``W(t)·[q̇_arm, θ̇] = 0`` (2 per
    arm) and one collision row ``uᵀ(J_R q̇_R − J_L q̇_L) ≤ h(t)``; L2: path rows
    ``J(t)·[q̇_arm, θ̇] − d·ṡ = r(t)`` (3 per arm); L3: ``ṡ_L = SDOT_L``; L4: ``ṡ_R = SDOT_R``.
    ``A(t) = A0 + 0.05·sin(ωt)·A1`` for every Jacobian-like block; :func:`clearance` ``h(t)``
    dips so the collision row forces ``ṡ_R`` (L4) and at times ``ṡ_L`` (L3) below their
    targets; the acceleration box makes the path rows (L2) lag after fast changes.
    """
    wobble = 0.05 * np.sin(OMEGA * t)
    eye = np.eye(N)
    # Hard level: 46 two-sided single-variable rows.
    joints = np.arange(15)
    dq = AMAX * TS
    arms = np.arange(14)
    hard = Rows(
        np.vstack([eye[joints], eye[joints], eye[arms], eye[[S_L, S_R]]]),
        np.concatenate([np.full(15, -VMAX), x_prev[joints] - dq,
                        (-np.tile(Q_LIM, 2) - q) / TS, -s / TS]),
        np.concatenate([np.full(15, VMAX), x_prev[joints] + dq,
                        (np.tile(Q_LIM, 2) - q) / TS, (1.0 - s) / TS]),
    )  # fmt: skip
    W = fam.W0 + wobble * fam.W1
    J = fam.J0 + wobble * fam.J1
    orient = np.zeros((4, N))
    path = np.zeros((6, N))
    for arm in (0, 1):
        cols = _arm_cols(arm)
        orient[2 * arm : 2 * arm + 2, cols] = W[arm]
        path[3 * arm : 3 * arm + 3, cols] = J[arm]
        path[3 * arm : 3 * arm + 3, S_L if arm == 0 else S_R] = -(D_L if arm == 0 else D_R)
    r = 0.02 * np.sin(OMEGA * t + fam.r_phase).reshape(6)
    u = np.array([0.0, -1.0, 0.0])  # direction from the left toward the right flange
    coll = np.zeros((1, N))
    coll[0, _arm_cols(1)] += u @ J[1]
    coll[0, _arm_cols(0)] -= u @ J[0]
    l1 = Rows(np.vstack([orient, coll]), np.append(np.zeros(4), -np.inf),
              np.append(np.zeros(4), clearance(t)))  # fmt: skip
    l3 = Rows(eye[[S_L]], np.array([SDOT_L]), np.array([SDOT_L]))
    l4 = Rows(eye[[S_R]], np.array([SDOT_R]), np.array([SDOT_R]))
    return HierarchicalProblem(
        n=N,
        levels=(Level("L1", l1), Level("L2", Rows(path, r, r)), Level("L3", l3), Level("L4", l4)),
        hard=hard,
    )


def record_sequence(steps: int, seed: int) -> list[HierarchicalProblem]:
    """The problem sequence, states integrated from a closed-loop SLP (ℓ1) run."""
    fam = Family.make(seed)
    q, s, x_prev = Q0.copy(), np.zeros(2), np.zeros(N)
    ref = Solver(Method.SLP, regularization=Regularization.L1)
    seq = []
    for k in range(steps):
        prob = step_problem(fam, k * TS, q, s, x_prev)
        res = ref.solve(prob)
        if not res.ok:
            raise RuntimeError(f"recording SLP failed at step {k}: {res.message}")
        x = res.x
        assert x is not None
        seq.append(prob)
        q = q + TS * x[:14]
        s = np.clip(s + TS * x[[S_L, S_R]], 0.0, 1.0)
        x_prev = x
    return seq


@dataclass(frozen=True)
class MethodSpec:
    label: str
    method: Method
    regularization: Regularization

    def solver(self) -> Solver:
        return Solver(self.method, regularization=self.regularization)


METHODS: tuple[MethodSpec, ...] = (
    MethodSpec(Method.SLP, Method.SLP, Regularization.L1),
    MethodSpec(Method.WLP, Method.WLP, Regularization.L1),
    MethodSpec(Method.WLP_ADAPTIVE, Method.WLP_ADAPTIVE, Regularization.L1),
    MethodSpec(Method.HQP, Method.HQP, Regularization.L2),
    MethodSpec(Method.DT, Method.DT, Regularization.L1),
)


@dataclass
class Trace:
    """Per-step results of one method."""

    spec: MethodSpec
    wall_us: list[float] = field(default_factory=list)
    solver_us: list[float] = field(default_factory=list)
    solves: list[int] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    verification: dict[str, int] = field(default_factory=dict)
    failures: dict[str, int] = field(default_factory=dict)
    results: list[SolveResult] = field(default_factory=list)

    def add(self, res: SolveResult) -> None:
        self.wall_us.append(res.wall_time_s * 1e6)
        self.solver_us.append(res.solver_time_s * 1e6)
        self.solves.append(res.solves)
        self.iterations.append(res.iterations)
        self.results.append(res)
        if res.verification is not None:
            key = res.verification.value
            self.verification[key] = self.verification.get(key, 0) + 1
        if not res.ok:
            self.failures[res.status.value] = self.failures.get(res.status.value, 0) + 1


def task_match(res: SolveResult, ref: SolveResult) -> bool:
    """Level-wise match with SLP; the regularisation level only when both use ℓ1."""
    if res.regularization == ref.regularization:
        return common.matches(res, ref)
    if not (res.ok and ref.ok):
        return False
    k = len(ref.level_names) - 1  # task levels only
    v, r = np.asarray(res.violations[:k]), np.asarray(ref.violations[:k])
    return bool(np.all(np.abs(v - r) <= LEVEL_MATCH_ABS + LEVEL_MATCH_REL * np.abs(r)))


def run_hotstart(
    *,
    steps: int = DEFAULT_STEPS,
    seed: int = 0,
    methods: Sequence[MethodSpec] = METHODS,
    show_progress: bool = True,
) -> tuple[list[Trace], list[HierarchicalProblem]]:
    """Record the sequence, then solve it with one persistent solver per method."""
    seq = record_sequence(steps, seed)
    solvers = [spec.solver() for spec in methods]
    traces = [Trace(spec) for spec in methods]
    for prob in common.progress(seq, total=len(seq), desc="hotstart", enabled=show_progress):
        for solver, trace in zip(solvers, traces, strict=True):
            trace.add(solver.solve(prob))
    return traces, seq


def summarize(traces: Sequence[Trace]) -> list[dict[str, Any]]:
    ref = next(t for t in traces if t.spec.label == Method.SLP)
    slp_med, slp_mean = common.median(ref.wall_us), common.mean(ref.wall_us)
    rows = []
    for tr in traces:
        steps = len(tr.results)
        match = sum(task_match(r, s) for r, s in zip(tr.results, ref.results, strict=True))
        ver = {v.value: tr.verification.get(v.value, 0) for v in Verification}
        adaptive = tr.spec.method == Method.WLP_ADAPTIVE
        rows.append({
            "method": tr.spec.label,
            "regularization": tr.spec.regularization,
            "steps": steps,
            "median_wall_us": common.median(tr.wall_us),
            "p99_wall_us": common.percentile(tr.wall_us, 99),
            "median_solver_us": common.median(tr.solver_us),
            "p99_solver_us": common.percentile(tr.solver_us, 99),
            "solver_share": float(np.sum(tr.solver_us) / np.sum(tr.wall_us)),
            "mean_solves": common.mean(tr.solves),
            "mean_iterations": common.mean(tr.iterations),
            "match_slp": match / steps if steps else float("nan"),
            "speedup_median": slp_med / common.median(tr.wall_us),
            "speedup_mean": slp_mean / common.mean(tr.wall_us),
            **{k: (ver[k] if adaptive else None) for k in ver},
            "failures": sum(tr.failures.values()),
            "lp_size": tr.results[-1].lp_size,
        })  # fmt: skip
    return rows


COLUMNS = (
    ("method", "method"), ("reg", "regularization"), ("median µs", "median_wall_us"),
    ("p99 µs", "p99_wall_us"), ("solver median µs", "median_solver_us"),
    ("solver p99 µs", "p99_solver_us"), ("solver share", "solver_share"),
    ("solves/step", "mean_solves"), ("iters/step", "mean_iterations"),
    ("match slp", "match_slp"), ("speedup (median)", "speedup_median"),
    ("speedup (mean)", "speedup_mean"), ("verified", "verified"),
    ("corrected", "corrected"), ("slp fb", "slp_fallback"), ("fail", "failures"),
)  # fmt: skip


def conflict_summary(ref: Trace) -> str:
    """How often each level of SLP's answers is violated (> 1e-6)."""
    v = np.array([r.violations for r in ref.results if r.ok])
    names = ref.results[0].level_names
    parts = [f"{nm}: {np.mean(v[:, k] > 1e-6):.3f} (max {v[:, k].max():.3g})"
             for k, nm in enumerate(names) if nm != "regularization"]  # fmt: skip
    return "SLP steps with the level violated (> 1e-6), max violation: " + ", ".join(parts)


def plot(traces: Sequence[Trace], path: Path) -> Path:
    plt = common.pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for tr in traces:
        ax1.plot(np.arange(len(tr.wall_us)) * TS, tr.wall_us, lw=0.6, label=tr.spec.label)
    ax1.set(xlabel="t [s]", ylabel="wall time per step [µs]", yscale="log",
            title="per-step Solver.solve wall time")  # fmt: skip
    all_us = np.concatenate([tr.wall_us for tr in traces])
    bins = np.logspace(np.log10(all_us.min()), np.log10(all_us.max()), 80)
    for tr in traces:
        ax2.hist(tr.wall_us, bins=bins, histtype="step", label=tr.spec.label)
    ax2.set(xscale="log", xlabel="wall time per step [µs]", ylabel="steps", title="histogram")
    return common.save_figure(fig, (ax1, ax2), path)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", "--problems", dest="steps", type=int, default=DEFAULT_STEPS,
                   help=f"control steps (default {DEFAULT_STEPS})")  # fmt: skip
    p.add_argument("--methods", nargs="+", default=None,
                   help="method labels (slp always runs); default: "
                        + " ".join(m.label for m in METHODS))  # fmt: skip
    common.add_common_arguments(p, seed_help="seed of the synthetic blocks")


def run(args: argparse.Namespace) -> int:
    """Run the benchmark from parsed arguments; print tables, write CSV + PNG."""
    if args.steps < 1:
        print("hotstart: --steps must be ≥ 1")
        return 2
    try:
        methods = common.select_methods(args.methods, METHODS)
    except ValueError as err:
        print(f"hotstart: {err}")
        return 2
    out = common.out_dir(args.out)
    report = out / "hotstart.md"
    report.write_text("", encoding="utf-8")
    common.emit(common.header(
        "Hot-started control loop, dual-arm-sized synthetic stack",
        [f"17 variables, 46 hard single-variable rows (folded into bounds), L1 4 eq + 1 ineq, "
         f"L2 6 eq, L3 1 eq, L4 1 eq, ℓ1 regularisation; {args.steps} steps, Ts = {TS} s, "
         f"seed {args.seed}. Same recorded problem sequence for every method.",
         "One persistent Solver per method, methods interleaved per step (HiGHS basis / "
         "ProxSuite warm start kept across steps). hqp: ℓ2 hierarchy (least-squares levels) + "
         "its own Tikhonov step ½‖x‖² (regularization='l2'); its match is on L1…L4 only and "
         "is not expected to be 1 (ℓ2 ≠ ℓ1 optimum).",
         "match slp: fraction of steps whose every level (ℓ1 reg. included) matches SLP within "
         f"{LEVEL_MATCH_ABS:g} + {LEVEL_MATCH_REL:g}·|v|. speedup = slp time / method time. "
         "solver share = Σ solver time / Σ wall time."],
    ), report)  # fmt: skip
    traces, _ = run_hotstart(steps=args.steps, seed=args.seed, methods=methods,
                             show_progress=not args.no_progress)  # fmt: skip
    rows = summarize(traces)
    table = common.format_table([h for h, _ in COLUMNS], [[r[k] for _, k in COLUMNS] for r in rows])
    common.emit(table, report)
    common.emit("\nLP size (rows, cols, nnz) of the last step: "
                + ", ".join(f"{r['method']}: {r['lp_size']}" for r in rows), report)  # fmt: skip
    common.emit(conflict_summary(traces[0]), report)
    wlp = next((r for r in rows if r["method"] == Method.WLP), None)
    if wlp is not None:
        met = wlp["speedup_median"] >= TARGET_SPEEDUP
        common.emit(f"target wlp ≥ {TARGET_SPEEDUP:g}× faster than slp (median wall per step): "
                    f"{'met' if met else 'NOT met'} ({wlp['speedup_median']:.2f}×; mean "
                    f"{wlp['speedup_mean']:.2f}×)", report)  # fmt: skip
    common.write_csv(out / "hotstart_summary.csv", rows)
    common.write_csv(out / "hotstart_steps.csv", _step_rows(traces))
    plot(traces, out / "hotstart.png")
    common.emit(f"\nwrote {out}/hotstart_summary.csv, hotstart_steps.csv, hotstart.png, "
                "hotstart.md")  # fmt: skip
    return 0


def _step_rows(traces: Sequence[Trace]) -> list[dict[str, Any]]:
    rows = []
    for tr in traces:
        for k, res in enumerate(tr.results):
            rows.append({
                "step": k, "method": tr.spec.label, "status": res.status.value,
                "wall_us": res.wall_time_s * 1e6, "solver_us": res.solver_time_s * 1e6,
                "solves": res.solves, "iterations": res.iterations,
                "verification": None if res.verification is None else res.verification.value,
                "violations": res.violations,
            })  # fmt: skip
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m taskstack.benchmarks.hotstart", description=__doc__)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
