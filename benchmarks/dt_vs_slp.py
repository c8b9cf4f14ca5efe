"""Duality-trick LP vs sequential LP on the letter's Fig. 3 family.

``random_problem(levels, n=20, m=20, rank=10)`` for level counts 2…8 (hard level
included); each problem is solved cold by a fresh ``Solver(Method.SLP)`` and a fresh
``Solver(Method.DT)``. DT folds every level into one LP whose size grows with the
level count; its per-level optima must equal SLP's. A DT answer counts as
agreeing at a tolerance when every level's ℓ1 violation is within
``tol + tol·|v_slp|`` of SLP's (1e-6, and the project's ``LEVEL_MATCH``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from taskstack.benchmarks import common
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Method
from taskstack.hlp.solver import Solver
from taskstack.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL

LEVELS = tuple(range(2, 9))
DEFAULT_PROBLEMS = 300
FAMILY = {"n": 20, "m": 20, "rank": 10}
STRICT_TOL = 1e-6


@dataclass
class LevelStats:
    """SLP and DT results at one level count."""

    levels: int
    slp_ms: list[float] = field(default_factory=list)
    dt_ms: list[float] = field(default_factory=list)
    slp_solver_ms: list[float] = field(default_factory=list)
    dt_solver_ms: list[float] = field(default_factory=list)
    dt_sizes: list[tuple[int, int, int]] = field(default_factory=list)
    slp_sizes: list[tuple[int, int, int]] = field(default_factory=list)
    strict: int = 0
    loose: int = 0
    both_ok: int = 0
    slp_fail: int = 0
    dt_fail: dict[str, int] = field(default_factory=dict)
    dt_higher: int = 0  # first level off by > 1e-6: DT's violation above SLP's
    dt_lower: int = 0  # … below SLP's
    max_dv: float = 0.0

    def add(self, slp: SolveResult, dt: SolveResult) -> None:
        self.slp_ms.append(slp.wall_time_s * 1e3)
        self.dt_ms.append(dt.wall_time_s * 1e3)
        self.slp_solver_ms.append(slp.solver_time_s * 1e3)
        self.dt_solver_ms.append(dt.solver_time_s * 1e3)
        if dt.lp_size is not None:
            self.dt_sizes.append(dt.lp_size)
        if slp.lp_size is not None:
            self.slp_sizes.append(slp.lp_size)
        if not slp.ok:
            self.slp_fail += 1
        if not dt.ok:
            key = f"{dt.status.value} ({dt.message})"
            self.dt_fail[key] = self.dt_fail.get(key, 0) + 1
        if slp.ok and dt.ok:
            self.both_ok += 1
            self.strict += common.matches(dt, slp, abs_tol=STRICT_TOL, rel_tol=STRICT_TOL)
            self.loose += common.matches(dt, slp)
            self._compare(dt, slp)

    def _compare(self, dt: SolveResult, slp: SolveResult) -> None:
        v, r = np.asarray(dt.violations), np.asarray(slp.violations)
        off = np.flatnonzero(np.abs(v - r) > STRICT_TOL + STRICT_TOL * np.abs(r))
        self.max_dv = max(self.max_dv, float(np.max(np.abs(v - r), initial=0.0)))
        if off.size:
            k = int(off[0])
            self.dt_higher += bool(v[k] > r[k])
            self.dt_lower += bool(v[k] < r[k])

    def summary(self) -> dict[str, Any]:
        n = len(self.dt_ms)
        size = np.max(np.array(self.dt_sizes), axis=0) if self.dt_sizes else (None,) * 3
        slp_size = np.max(np.array(self.slp_sizes), axis=0) if self.slp_sizes else (None,) * 3
        fails = sum(self.dt_fail.values())
        return {
            "levels": self.levels,
            "problems": n,
            "slp_mean_ms": common.mean(self.slp_ms),
            "slp_median_ms": common.median(self.slp_ms),
            "dt_mean_ms": common.mean(self.dt_ms),
            "dt_median_ms": common.median(self.dt_ms),
            "slp_solver_ms": common.mean(self.slp_solver_ms),
            "dt_solver_ms": common.mean(self.dt_solver_ms),
            "dt_over_slp": common.mean(self.dt_ms) / common.mean(self.slp_ms),
            "dt_rows": _int(size[0]),
            "dt_cols": _int(size[1]),
            "dt_nnz": _int(size[2]),
            "slp_rows": _int(slp_size[0]),
            "slp_cols": _int(slp_size[1]),
            "slp_nnz": _int(slp_size[2]),
            "agree_1e-6": self.strict / self.both_ok if self.both_ok else float("nan"),
            "agree_match": self.loose / self.both_ok if self.both_ok else float("nan"),
            "agree_1e-6_of_all": self.strict / n if n else float("nan"),
            "dt_first_off_higher": self.dt_higher,
            "dt_first_off_lower": self.dt_lower,
            "max_abs_dv": self.max_dv,
            "dt_failures": fails,
            "dt_failure_kinds": "; ".join(f"{k}: {v}" for k, v in sorted(self.dt_fail.items())),
            "slp_failures": self.slp_fail,
        }


def _int(v: Any) -> int | None:
    return None if v is None else int(v)


def problem_rng(seed: int, levels: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence((seed, 20, levels, index)))


def run_dt(*, levels: Sequence[int] = LEVELS, problems: int = DEFAULT_PROBLEMS, seed: int = 0,
           show_progress: bool = True) -> list[LevelStats]:  # fmt: skip
    """Solve every problem with fresh SLP and DT solvers (order alternates per problem)."""
    warm = random_problem(3, seed=999, **FAMILY)
    Solver(Method.SLP).solve(warm)
    Solver(Method.DT).solve(warm)
    stats = {lv: LevelStats(lv) for lv in levels}
    jobs = [(lv, i) for lv in levels for i in range(problems)]
    for lv, i in common.progress(jobs, total=len(jobs), desc="dt vs slp", enabled=show_progress):
        prob = random_problem(lv, seed=problem_rng(seed, lv, i), **FAMILY)
        if i % 2 == 0:
            slp, dt = Solver(Method.SLP).solve(prob), Solver(Method.DT).solve(prob)
        else:
            dt, slp = Solver(Method.DT).solve(prob), Solver(Method.SLP).solve(prob)
        stats[lv].add(slp, dt)
    return [stats[lv] for lv in levels]


COLUMNS = (
    ("levels", "levels"), ("slp mean ms", "slp_mean_ms"), ("slp median ms", "slp_median_ms"),
    ("dt mean ms", "dt_mean_ms"), ("dt median ms", "dt_median_ms"), ("dt/slp", "dt_over_slp"),
    ("slp solver ms", "slp_solver_ms"), ("dt solver ms", "dt_solver_ms"),
    ("dt rows", "dt_rows"), ("dt cols", "dt_cols"), ("dt nnz", "dt_nnz"),
    ("agree 1e-6", "agree_1e-6"), ("agree LEVEL_MATCH", "agree_match"),
    ("off: dt>slp", "dt_first_off_higher"), ("off: dt<slp", "dt_first_off_lower"),
    ("max Δv", "max_abs_dv"),
    ("dt fail", "dt_failures"), ("slp fail", "slp_failures"),
)  # fmt: skip


def plot(summaries: Sequence[dict[str, Any]], path: Path) -> Path:
    plt = common.pyplot()
    lv = [s["levels"] for s in summaries]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.plot(lv, [s["slp_mean_ms"] for s in summaries], "-o", label="SLP mean")
    ax1.plot(lv, [s["dt_mean_ms"] for s in summaries], "-o", label="DT mean")
    ax1.plot(lv, [s["slp_median_ms"] for s in summaries], "--", color="C0", label="SLP median")
    ax1.plot(lv, [s["dt_median_ms"] for s in summaries], "--", color="C1", label="DT median")
    ax1.set(xlabel="levels (incl. hard)", ylabel="wall time per cold solve [ms]", yscale="log",
            title="SLP vs duality trick")  # fmt: skip
    for key, style in (("rows", "-o"), ("cols", "-s"), ("nnz", "-^")):
        ax2.plot(lv, [s[f"dt_{key}"] for s in summaries], style, label=f"DT {key}")
        ax2.plot(lv, [s[f"slp_{key}"] for s in summaries], style.replace("-", ":"),
                 color="gray", label=f"SLP {key}")  # fmt: skip
    ax2.set(xlabel="levels (incl. hard)", ylabel="size", yscale="log", title="LP size")
    return common.save_figure(fig, (ax1, ax2), path)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problems", type=int, default=DEFAULT_PROBLEMS,
                   help=f"problems per level count (default {DEFAULT_PROBLEMS})")  # fmt: skip
    p.add_argument("--levels", type=int, nargs="+", default=list(LEVELS),
                   help="level counts, hard level included (default 2…8)")  # fmt: skip
    common.add_common_arguments(p, seed_help="base seed of the problem streams")


def run(args: argparse.Namespace) -> int:
    """Run the benchmark from parsed arguments; print tables, write CSV + PNG."""
    if args.problems < 1 or any(lv < 2 for lv in args.levels):
        print("dt: --problems must be ≥ 1 and every level count ≥ 2")
        return 2
    out = common.out_dir(args.out)
    report = out / "dt_vs_slp.md"
    report.write_text("", encoding="utf-8")
    common.emit(common.header(
        "Duality trick vs sequential LP (letter Fig. 3)",
        [f"n=20, m=20 (rank 10) equalities + inequalities; levels {args.levels}; "
         f"{args.problems} problems per level count; seed {args.seed}; fresh solvers (cold).",
         "dt rows/cols/nnz: largest folded LP (SolveResult.lp_size) at that level count. "
         "agree: fraction of problems both solved whose every level matches SLP within "
         f"1e-6 + 1e-6·|v| / {LEVEL_MATCH_ABS:g} + {LEVEL_MATCH_REL:g}·|v|. dt fail: "
         "non-optimal DT statuses (HiGHS message in the CSV). off: dt>slp / dt<slp: at the "
         "first level off by > 1e-6, DT's violation is above / below SLP's; "
         "max Δv = max |v_dt − v_slp| over problems both solved."],
    ), report)  # fmt: skip
    stats = run_dt(levels=args.levels, problems=args.problems, seed=args.seed,
                   show_progress=not args.no_progress)  # fmt: skip
    summaries = [s.summary() for s in stats]
    cells = [[r[k] for _, k in COLUMNS] for r in summaries]
    table = common.format_table([h for h, _ in COLUMNS], cells)
    common.emit(table, report)
    kinds = [f"  {s['levels']} levels: {s['dt_failure_kinds']}" for s in summaries
             if s["dt_failures"]]  # fmt: skip
    if kinds:
        common.emit("\nDT failures by status (message):\n" + "\n".join(kinds), report)
    common.emit("\nSLP LP size (rows, cols, nnz): "
                + ", ".join(f"{s['levels']}: ({s['slp_rows']}, {s['slp_cols']}, {s['slp_nnz']})"
                            for s in summaries), report)  # fmt: skip
    common.write_csv(out / "dt_vs_slp.csv", summaries)
    plot(summaries, out / "dt_vs_slp.png")
    common.emit(f"\nwrote {out}/dt_vs_slp.csv, dt_vs_slp.png, dt_vs_slp.md")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m taskstack.benchmarks.dt_vs_slp", description=__doc__
    )
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
