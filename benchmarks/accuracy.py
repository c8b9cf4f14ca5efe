"""Accuracy benchmark on the letter's random family (letter Table I).

For each level count (hard level included) ``problems`` unrelated problems
``random_problem(levels, seed=…)`` are solved by every method with a *fresh*
``Solver`` per problem (cold solves, same care for all). A method is correct on
a problem when every level's ℓ1 violation matches SLP's within
``LEVEL_MATCH_ABS + LEVEL_MATCH_REL·|v^slp|``; a non-optimal status never matches
and is counted as a failure. Methods run interleaved per problem, so machine
noise hits all of them alike.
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
from taskstack.hlp.result import SolveResult, Verification
from taskstack.hlp.settings import Method
from taskstack.hlp.solver import Solver
from taskstack.hlp.weights import DEFAULT_ADAPTIVE_GAMMA0, DEFAULT_GAMMA
from taskstack.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL

LEVELS = tuple(range(2, 11))
DEFAULT_PROBLEMS = 300
#: Letter Table I: fixed γ per level count, fixed accuracy, adaptive accuracy, times [ms].
LETTER = {
    2: (0.2, 1.0, 1.0, 29, 28, 24),
    3: (500, 1.0, 1.0, 40, 46, 41),
    4: (500, 1.0, 1.0, 50, 54, 57),
    5: (45, 0.9567, 1.0, 54, 60, 71),
    6: (10, 0.9067, 1.0, 57, 64, 83),
    7: (5, 0.6867, 1.0, 61, 69, 89),
    8: (3, 0.54, 1.0, 65, 69, 109),
    9: (1, 0.1733, 0.997, 70, 74, 97),
    10: (1, 0.1467, 0.997, 69, 75, 113),
}
TARGET_ACCURACY = 0.997
TARGET_FASTER_FROM = 5  # adaptive faster than SLP (mean wall) at ≥ this many levels
ADAPTIVE = Method.WLP_ADAPTIVE.value


@dataclass(frozen=True)
class MethodSpec:
    """One benchmarked configuration: a label and how to build its ``Solver``."""

    label: str
    method: Method
    gamma: float | None = None  # None: solver default (or the letter's, see letter_gamma)
    letter_gamma: bool = False  # use the letter's fixed γ for the level count
    pin: bool = True
    note: str = ""

    def solver(self, levels: int) -> Solver:
        gamma = LETTER[levels][0] if self.letter_gamma else self.gamma
        return Solver(self.method, gamma=gamma, adaptive_pin=self.pin)

    def gamma_text(self, levels: int) -> str:
        if self.letter_gamma:
            return f"{LETTER[levels][0]:g}"
        if self.gamma is not None:
            return f"{self.gamma:g}"
        if self.method == Method.WLP:
            return f"{DEFAULT_GAMMA:g}"
        if self.method == ADAPTIVE:
            return f"{DEFAULT_ADAPTIVE_GAMMA0:g}→"
        return ""


METHODS: tuple[MethodSpec, ...] = (
    MethodSpec(Method.SLP, Method.SLP, note="reference"),
    MethodSpec("wlp-letter", Method.WLP, letter_gamma=True, note="fixed γ of Table I"),
    MethodSpec(Method.WLP, Method.WLP, note="DEFAULT_GAMMA"),
    MethodSpec("wlp-g20", Method.WLP, gamma=20.0),
    MethodSpec("wlp-g2000", Method.WLP, gamma=2000.0),
    MethodSpec(ADAPTIVE, ADAPTIVE, note="default settings"),
    MethodSpec("adaptive-nopin", ADAPTIVE, pin=False, note="letter-style γ loop"),
    MethodSpec("adaptive-g0.2", ADAPTIVE, gamma=0.2),
    MethodSpec("adaptive-g1", ADAPTIVE, gamma=1.0),
)


@dataclass
class Cell:
    """Results of one method at one level count."""

    spec: MethodSpec
    levels: int
    correct: int = 0
    solved: int = 0
    wall_ms: list[float] = field(default_factory=list)
    solver_ms: list[float] = field(default_factory=list)
    solves: list[int] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    failures: dict[str, int] = field(default_factory=dict)
    verification: dict[str, int] = field(default_factory=dict)
    worst_error: float = 0.0  # largest |Δv| over the problems it got wrong (NaN-free)

    def add(self, res: SolveResult, ok: bool, err: np.ndarray) -> None:
        self.solved += 1
        self.correct += ok
        self.wall_ms.append(res.wall_time_s * 1e3)
        self.solver_ms.append(res.solver_time_s * 1e3)
        self.solves.append(res.solves)
        self.iterations.append(res.iterations)
        if not res.ok:
            self.failures[res.status.value] = self.failures.get(res.status.value, 0) + 1
        if res.verification is not None:
            key = res.verification.value
            self.verification[key] = self.verification.get(key, 0) + 1
        if not ok and np.isfinite(err).any():
            self.worst_error = max(self.worst_error, float(np.nanmax(err)))

    @property
    def accuracy(self) -> float:
        return self.correct / self.solved if self.solved else float("nan")

    def summary(self) -> dict[str, Any]:
        ver = {v.value: self.verification.get(v.value, 0) for v in Verification}
        letter = LETTER[self.levels]
        is_adaptive = self.spec.method == ADAPTIVE
        letter_acc = {"wlp-letter": letter[1], ADAPTIVE: letter[2]}.get(self.spec.label)
        letter_ms = {"wlp-letter": letter[3], ADAPTIVE: letter[4], Method.SLP: letter[5]}
        return {
            "levels": self.levels,
            "method": self.spec.label,
            "gamma": self.spec.gamma_text(self.levels),
            "problems": self.solved,
            "accuracy": self.accuracy,
            "mean_wall_ms": common.mean(self.wall_ms),
            "median_wall_ms": common.median(self.wall_ms),
            "mean_solver_ms": common.mean(self.solver_ms),
            "mean_solves": common.mean(self.solves),
            "mean_iterations": common.mean(self.iterations),
            "verified": ver["verified"] if is_adaptive else None,
            "corrected": ver["corrected"] if is_adaptive else None,
            "slp_fallback": ver["slp_fallback"] if is_adaptive else None,
            "failures": sum(self.failures.values()),
            "failure_statuses": ";".join(f"{k}:{v}" for k, v in sorted(self.failures.items())),
            "worst_wrong_dv": self.worst_error if self.correct < self.solved else None,
            "letter_accuracy": letter_acc,
            "letter_ms": letter_ms.get(self.spec.label),
        }


def problem_rng(seed: int, levels: int, index: int) -> np.random.Generator:
    """Independent stream per (seed, level count, problem index)."""
    return np.random.default_rng(np.random.SeedSequence((seed, levels, index)))


def _warm_up(methods: Sequence[MethodSpec]) -> None:
    """One untimed solve per method (imports, HiGHS banner, first-call costs)."""
    prob = random_problem(4, seed=12345)
    for spec in methods:
        spec.solver(4).solve(prob)


def run_accuracy(
    *,
    levels: Sequence[int] = LEVELS,
    problems: int = DEFAULT_PROBLEMS,
    seed: int = 0,
    methods: Sequence[MethodSpec] = METHODS,
    show_progress: bool = True,
    raw: list[dict[str, Any]] | None = None,
) -> list[Cell]:
    """Solve every problem with every method; return one ``Cell`` per (levels, method).

    ``raw`` (if given) receives one dict per (problem, method) solve.
    """
    _warm_up(methods)
    cells: list[Cell] = []
    jobs = [(lv, i) for lv in levels for i in range(problems)]
    by_level = {lv: [Cell(spec, lv) for spec in methods] for lv in levels}
    for lv, i in common.progress(jobs, total=len(jobs), desc="accuracy", enabled=show_progress):
        prob = random_problem(lv, seed=problem_rng(seed, lv, i))
        results = [spec.solver(lv).solve(prob) for spec in methods]
        ref = results[0]
        for cell, res in zip(by_level[lv], results, strict=True):
            if not ref.ok:  # no reference: count the problem for nobody but SLP's failures
                if cell.spec.label == Method.SLP:
                    cell.add(res, False, np.array([np.nan]))
                continue
            err = common.level_errors(res, ref)
            ok = common.matches(res, ref)
            cell.add(res, ok, err)
            if raw is not None:
                raw.append(_raw_row(lv, i, cell.spec, res, ok, err))
    for lv in levels:
        cells.extend(by_level[lv])
    return cells


def _raw_row(lv: int, i: int, spec: MethodSpec, res: SolveResult, ok: bool,
             err: np.ndarray) -> dict[str, Any]:  # fmt: skip
    return {
        "levels": lv,
        "problem": i,
        "method": spec.label,
        "status": res.status.value,
        "match": ok,
        "max_abs_dv": float(np.nanmax(err)) if np.isfinite(err).any() else float("nan"),
        "wall_ms": res.wall_time_s * 1e3,
        "solver_ms": res.solver_time_s * 1e3,
        "solves": res.solves,
        "iterations": res.iterations,
        "verification": None if res.verification is None else res.verification.value,
        "message": res.message,
    }


def targets(cells: Sequence[Cell]) -> list[str]:
    """The brief's targets for adaptive WLP, each with met / NOT met."""
    ada = {c.levels: c for c in cells if c.spec.label == ADAPTIVE}
    slp = {c.levels: c for c in cells if c.spec.label == Method.SLP}
    if not ada:
        return []
    lines = []
    worst = min(ada.values(), key=lambda c: c.accuracy)
    strict = all(c.accuracy >= TARGET_ACCURACY for c in ada.values())
    rounded = all(round(c.accuracy, 3) >= TARGET_ACCURACY for c in ada.values())
    below = ", ".join(f"{c.levels}: {c.correct}/{c.solved}" for c in ada.values()
                      if c.accuracy < TARGET_ACCURACY)  # fmt: skip
    lines.append(f"target wlp-adaptive accuracy ≥ {TARGET_ACCURACY} at every level count: "
                 f"{'met' if strict else 'NOT met'} strictly (lowest {worst.accuracy:.4f} at "
                 f"{worst.levels} levels{'; below: ' + below if below else ''}); "
                 f"{'met' if rounded else 'NOT met'} rounded to 3 decimals as the letter "
                 "rounds 299/300")  # fmt: skip
    faster = []
    for lv in sorted(ada):
        if lv >= TARGET_FASTER_FROM and lv in slp:
            a, s = common.mean(ada[lv].wall_ms), common.mean(slp[lv].wall_ms)
            faster.append((lv, a < s, a, s))
    if faster:
        met = all(f[1] for f in faster)
        detail = ", ".join(f"{lv}: {a:.2f} vs {s:.2f} ms{'' if ok else ' (slower)'}"
                           for lv, ok, a, s in faster)  # fmt: skip
        lines.append(f"target wlp-adaptive faster than slp (mean wall) at ≥ {TARGET_FASTER_FROM} "
                     f"levels: {'met' if met else 'NOT met'} ({detail})")  # fmt: skip
    return lines


SUMMARY_COLUMNS = (
    ("levels", "levels"), ("method", "method"), ("γ", "gamma"), ("acc", "accuracy"),
    ("letter acc", "letter_accuracy"), ("mean ms", "mean_wall_ms"),
    ("median ms", "median_wall_ms"), ("solver ms", "mean_solver_ms"),
    ("letter ms", "letter_ms"), ("solves", "mean_solves"), ("verified", "verified"),
    ("corrected", "corrected"), ("slp fb", "slp_fallback"), ("fail", "failures"),
)  # fmt: skip


def summary_table(summaries: Sequence[dict[str, Any]]) -> str:
    return common.format_table(
        [h for h, _ in SUMMARY_COLUMNS], [[s[k] for _, k in SUMMARY_COLUMNS] for s in summaries]
    )


def pivot_table(summaries: Sequence[dict[str, Any]], key: str) -> str:
    """Level counts down, method labels across, ``key`` in the cells."""
    methods = list(dict.fromkeys(s["method"] for s in summaries))
    levels = sorted({s["levels"] for s in summaries})
    look = {(s["levels"], s["method"]): s[key] for s in summaries}
    return common.format_table(
        ["levels", *methods], [[lv, *(look.get((lv, m)) for m in methods)] for lv in levels]
    )


def plot(summaries: Sequence[dict[str, Any]], path: Path) -> Path:
    plt = common.pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for idx, m in enumerate(dict.fromkeys(s["method"] for s in summaries)):
        rows = [s for s in summaries if s["method"] == m]
        lv = [s["levels"] for s in rows]
        style = "-o" if m in (Method.SLP, ADAPTIVE, "wlp-letter") else "--."
        if m != Method.SLP:
            ax1.plot(lv, [s["accuracy"] for s in rows], style, color=f"C{idx}", label=m)
        ax2.plot(lv, [s["mean_wall_ms"] for s in rows], style, color=f"C{idx}", label=m)
    letter_lv = sorted(LETTER)
    ax1.plot(letter_lv, [LETTER[k][2] for k in letter_lv], "k:", label="letter adaptive")
    ax1.plot(letter_lv, [LETTER[k][1] for k in letter_lv], "k-.", label="letter fixed")
    ax1.set(xlabel="levels (incl. hard)", ylabel="fraction matching SLP", title="accuracy")
    ax2.set(xlabel="levels (incl. hard)", ylabel="mean wall time [ms]", yscale="log",
            title="mean wall time per cold solve")  # fmt: skip
    return common.save_figure(fig, (ax1, ax2), path)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problems", type=int, default=DEFAULT_PROBLEMS,
                   help=f"problems per level count (default {DEFAULT_PROBLEMS})")  # fmt: skip
    p.add_argument("--levels", type=int, nargs="+", default=list(LEVELS),
                   help="level counts, hard level included (default 2…10)")  # fmt: skip
    p.add_argument("--methods", nargs="+", default=None,
                   help=f"method labels (slp always runs); default all: "
                        f"{' '.join(m.label for m in METHODS)}")  # fmt: skip
    common.add_common_arguments(p, seed_help="base seed of the problem streams")


def run(args: argparse.Namespace) -> int:
    """Run the benchmark from parsed arguments; print tables, write CSV + PNG."""
    if args.problems < 1 or any(lv < 2 for lv in args.levels):
        print("accuracy: --problems must be ≥ 1 and every level count ≥ 2")
        return 2
    try:
        methods = common.select_methods(args.methods, METHODS)
    except ValueError as err:
        print(f"accuracy: {err}")
        return 2
    out = common.out_dir(args.out)
    report = out / "accuracy.md"
    report.write_text("", encoding="utf-8")
    common.emit(common.header(
        "Accuracy on the letter's random family (Table I)",
        [f"n=25, m=25 (rank 15) equalities + inequalities; levels {args.levels}; "
         f"{args.problems} problems per level count; seed {args.seed}.",
         "Fresh Solver per problem and method (cold solves). acc = fraction whose ℓ1 violation "
         f"matches SLP at every level within {LEVEL_MATCH_ABS:g} + {LEVEL_MATCH_REL:g}·|v_slp|; "
         "fail = non-optimal statuses (counted wrong).",
         "γ: wlp* fixed γ; adaptive* starting γ (→ it grows). verified/corrected/slp fb: "
         "adaptive's Verification counts. letter: Table I (qpOASES, ℓ2-regularised, i7-8850H)."],
    ), report)  # fmt: skip
    raw: list[dict[str, Any]] = []
    cells = run_accuracy(levels=args.levels, problems=args.problems, seed=args.seed,
                         methods=methods, show_progress=not args.no_progress, raw=raw)  # fmt: skip
    summaries = [c.summary() for c in cells]
    common.emit(summary_table(summaries), report)
    common.emit("\naccuracy (fraction matching SLP):\n" + pivot_table(summaries, "accuracy"),
                report)  # fmt: skip
    common.emit("\nmean wall ms:\n" + pivot_table(summaries, "mean_wall_ms"), report)
    common.emit("\nmean solves:\n" + pivot_table(summaries, "mean_solves"), report)
    slp_fail = sum(c.solved - c.correct for c in cells if c.spec.label == Method.SLP)
    if slp_fail:
        common.emit(f"\nSLP failed on {slp_fail} problems: excluded for the other methods.",
                    report)  # fmt: skip
    if lines := targets(cells):
        common.emit("\n" + "\n".join(lines), report)
    common.write_csv(out / "accuracy_summary.csv", summaries)
    common.write_csv(out / "accuracy_raw.csv", raw)
    plot(summaries, out / "accuracy.png")
    common.emit(f"\nwrote {out}/accuracy_summary.csv, accuracy_raw.csv, accuracy.png, "
                "accuracy.md", None)  # fmt: skip
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m taskstack.benchmarks.accuracy", description=__doc__)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
