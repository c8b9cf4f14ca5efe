"""Compiled duality-trick LP against the former per-call build
(``python -m taskstack.benchmarks.dt_plan``).

*old* is the former DT (:mod:`taskstack.benchmarks.dt_reference`, rebuilt with scipy.sparse per
call), *new* :class:`taskstack.hlp.methods.dt.DualityTrickLP` (compiled once per elastic
structure and key; SLP answers when the folded LP fails numerically), *new LP* the same without
that fallback. Three parts: **family**, the letter's DT family ``random_problem(levels, n=20,
m=20, rank=10)`` solved cold by each, order rotating (*fail*: non-optimal; *fallbacks*: answered
by SLP; *wrong*: optimal but matching neither SLP nor adaptive WLP); **hierarchies**,
``make_hierarchy`` (without and with ℓ1) and ``feasible_hierarchy`` problems (ℓ1), counted the
same way (*refused*: over the size limits, old not run); **loop**, one ``Session`` per
implementation of each preset (dt + ℓ1), stepped alternately, step / solve / solver times from
the step records. Timings are noisy under load: compare within one run only. Writes
``dt_plan_family.csv``, ``dt_plan_hierarchies.csv``, ``dt_plan_loop.csv``, ``dt_plan.md``.
"""

from __future__ import annotations

import argparse
import functools
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from taskstack.benchmarks import common
from taskstack.benchmarks.dt_reference import LegacyDualityTrickLP
from taskstack.hlp.compare import level_mismatch
from taskstack.hlp.methods.dt import DualityTrickLP
from taskstack.hlp.methods.dt_plan import REFUSED, problem_folded_size
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import feasible_hierarchy, make_hierarchy, random_problem
from taskstack.hlp.result import SolveResult, Verification
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.hlp.solver import Solver, solve
from taskstack.tolerances import DT_BOX_RELAX, DT_MAX_NNZ, DT_MAX_ROWS

LEVELS = tuple(range(2, 9))
FAMILY = {"n": 20, "m": 20, "rank": 10}
PRESETS = ("dual_arm_assembly", "didactical")
IMPLS = ("old", "new LP", "new")


def make_solver(impl: str, regularization: str = "none") -> Solver:
    """A fresh DT ``Solver`` with the implementation ``impl`` (one of ``IMPLS``)."""
    variant = {"old": LegacyDualityTrickLP, "new LP": partial(DualityTrickLP, fallback=False)}
    build = variant.get(impl)
    return Solver(Method.DT, regularization=regularization,
                  implementation=None if build is None else build())  # fmt: skip


@dataclass
class Tally:
    """Results of one implementation on one group of problems."""

    ms: list[float] = field(default_factory=list)
    fail: Counter[str] = field(default_factory=Counter)
    fallbacks: int = 0
    wrong: int = 0
    refused: int = 0
    size: tuple[int, int, int] = (0, 0, 0)

    def add(self, r: SolveResult, ref: SolveResult, arbiter: Callable[[], SolveResult]) -> None:
        if r.message.startswith(REFUSED):
            self.refused += 1
            return
        self.ms.append(r.wall_time_s * 1e3)
        if r.lp_size is not None and r.lp_size[2] > self.size[2]:
            self.size = tuple(r.lp_size)  # type: ignore[assignment]
        if not r.ok:
            self.fail[r.message.split(";")[0][:60]] += 1
            return
        self.fallbacks += r.verification == Verification.SLP_FALLBACK
        if ref.ok and level_mismatch(r.violations, ref.violations) is not None:
            # SLP's keeps (1e-9 over each optimum) can move a later level of this family by
            # more than LEVEL_MATCH: adaptive WLP arbitrates.
            self.wrong += level_mismatch(r.violations, arbiter().violations) is not None


def run_group(problems: Sequence[tuple[HierarchicalProblem, str]], show: bool,
              desc: str) -> dict[str, Tally]:  # fmt: skip
    """Every problem by every implementation (order rotating), against SLP."""
    tallies = {impl: Tally() for impl in IMPLS}
    for i, (p, reg) in enumerate(common.progress(problems, total=len(problems), desc=desc,
                                                 enabled=show)):  # fmt: skip
        ref = solve(p, method=Method.SLP, regularization=reg)
        arbiter = functools.cache(partial(solve, p, method=Method.WLP_ADAPTIVE, regularization=reg))
        size = problem_folded_size(p, regularization=reg)
        too_big = size is not None and size.over_limit  # old would build it: not run
        order = IMPLS[i % 3 :] + IMPLS[: i % 3]
        for impl in order:
            if impl == "old" and too_big:
                tallies[impl].refused += 1
                continue
            tallies[impl].add(make_solver(impl, reg).solve(p), ref, arbiter)
    return tallies


def row(label: dict[str, Any], t: dict[str, Tally]) -> dict[str, Any]:
    out = dict(label)
    for impl, key in (("old", "old"), ("new LP", "lp"), ("new", "new")):
        x = t[impl]
        out[f"{key}_median_ms"] = common.median(x.ms)
        out[f"{key}_p99_ms"] = common.percentile(x.ms, 99)
        out[f"{key}_fail"] = sum(x.fail.values())
    out["refused"] = t["new"].refused
    out["fallbacks"] = t["new"].fallbacks
    out["wrong"] = t["new"].wrong + t["new LP"].wrong
    out["old_wrong"] = t["old"].wrong
    out["old_rows"], _, out["old_nnz"] = t["old"].size
    out["new_rows"], _, out["new_nnz"] = t["new"].size
    kinds = Counter[str]()
    for impl in IMPLS:
        kinds.update({f"{impl}: {k}": v for k, v in t[impl].fail.items()})
    out["failure_kinds"] = "; ".join(f"{k} ×{v}" for k, v in sorted(kinds.items()))
    return out


FAMILY_COLUMNS = (
    ("levels", "levels"), ("problems", "problems"),
    ("old med ms", "old_median_ms"), ("old p99 ms", "old_p99_ms"), ("old fail", "old_fail"),
    ("new LP med ms", "lp_median_ms"), ("new LP p99 ms", "lp_p99_ms"), ("new LP fail", "lp_fail"),
    ("new med ms", "new_median_ms"), ("new p99 ms", "new_p99_ms"), ("new fail", "new_fail"),
    ("fallbacks", "fallbacks"), ("wrong", "wrong"), ("refused", "refused"),
    ("old rows", "old_rows"), ("old nnz", "old_nnz"), ("new rows", "new_rows"),
    ("new nnz", "new_nnz"),
)  # fmt: skip


@dataclass
class Loop:
    """Step records of one simulated run."""

    step_ms: list[float] = field(default_factory=list)
    solve_ms: list[float] = field(default_factory=list)
    solver_ms: list[float] = field(default_factory=list)
    statuses: Counter[str] = field(default_factory=Counter)
    fallbacks: int = 0

    def summary(self, preset: str, impl: str) -> dict[str, Any]:
        return {
            "preset": preset, "impl": impl, "steps": len(self.step_ms),
            "step_median_ms": common.median(self.step_ms), "step_max_ms": max(self.step_ms),
            "solve_median_ms": common.median(self.solve_ms),
            "solve_p99_ms": common.percentile(self.solve_ms, 99),
            "solve_max_ms": max(self.solve_ms),
            "solver_median_ms": common.median(self.solver_ms),
            "solver_max_ms": max(self.solver_ms),
            "not_optimal": sum(v for k, v in self.statuses.items() if k != "optimal"),
            "fallbacks": self.fallbacks,
            "statuses": "; ".join(f"{k} ×{v}" for k, v in sorted(self.statuses.items())),
        }  # fmt: skip


LOOP_COLUMNS = (
    ("preset", "preset"), ("impl", "impl"), ("steps", "steps"),
    ("step med ms", "step_median_ms"), ("step max ms", "step_max_ms"),
    ("solve med ms", "solve_median_ms"), ("solve p99 ms", "solve_p99_ms"),
    ("solve max ms", "solve_max_ms"), ("solver med ms", "solver_median_ms"),
    ("solver max ms", "solver_max_ms"), ("not optimal", "not_optimal"),
    ("fallbacks", "fallbacks"),
)  # fmt: skip


def run_loop(preset: str, steps: int, show: bool) -> list[dict[str, Any]]:
    """Old and new DT simulations of ``preset``, stepped alternately."""
    from taskstack.presets import load_preset
    from taskstack.server.sim.session import Session

    sims = {}
    for impl in ("old", "new"):
        s = Session(load_preset(preset), solver=SolverSettings(Method.DT, Regularization.L1))
        if impl == "old":
            kept = s.solver
            s.solver = Solver.from_settings(kept.settings, time_limit_s=kept.time_limit_s,
                                            implementation=LegacyDualityTrickLP())  # fmt: skip
        sims[impl] = s
    loops = {impl: Loop() for impl in sims}
    for _ in common.progress(range(steps), total=steps, desc=preset, enabled=show):
        for impl, s in sims.items():
            rec = s.step()
            if impl == "old" and not isinstance(s.solver.implementation, LegacyDualityTrickLP):
                raise RuntimeError("the simulation replaced its solver: old timings would mix")
            lp = loops[impl]
            lp.step_ms.append(rec.step_time_s * 1e3)
            lp.solve_ms.append(rec.solve_wall_time_s * 1e3)
            lp.solver_ms.append(rec.solver_time_s * 1e3)
            lp.statuses[rec.status] += 1
            lp.fallbacks += getattr(rec, "verification", None) == Verification.SLP_FALLBACK.value
    return [loops[impl].summary(preset, impl) for impl in loops]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problems", type=int, default=100, help="problems per level count")
    p.add_argument("--levels", type=int, nargs="+", default=list(LEVELS),
                   help="level counts of the family, hard level included")  # fmt: skip
    p.add_argument("--hierarchies", type=int, default=300,
                   help="make_hierarchy seeds (each without and with ℓ1)")  # fmt: skip
    p.add_argument("--feasible", type=int, default=200, help="feasible_hierarchy seeds (ℓ1)")
    p.add_argument("--steps", type=int, default=1000, help="control steps per preset")
    p.add_argument("--presets", nargs="*", default=list(PRESETS), help="presets of the loop")
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    """Run the three parts; print tables, write CSV and a markdown report."""
    from taskstack.benchmarks.dt_vs_slp import problem_rng

    out = common.out_dir(args.out)
    report = out / "dt_plan.md"
    report.write_text("", encoding="utf-8")
    show = not args.no_progress
    common.emit(common.header("Compiled DT vs the former per-call build", [
        f"family: random_problem(levels, n=20, m=20, rank=10), levels {args.levels}, "
        f"{args.problems} problems each, seed {args.seed}, cold solves; hierarchies: "
        f"make_hierarchy seeds 0…{args.hierarchies - 1}, none and l1, feasible_hierarchy seeds "
        f"0…{args.feasible - 1}, l1; loop: {args.steps} "
        "steps per preset, dt + l1, old and new simulations stepped alternately.",
        "old: per-call scipy build; new LP: compiled, no SLP fallback; new: compiled, SLP "
        "fallback. fail: non-optimal status, refusals excluded; fallbacks: new answers by SLP; "
        "wrong: optimal but matching neither SLP nor adaptive WLP (LEVEL_MATCH); refused: over "
        "the size limits (new refuses, old is not run). Times: SolveResult.wall_time_s of "
        "each call (refusals excluded).",
        f"limits: DT_MAX_ROWS {DT_MAX_ROWS}, DT_MAX_NNZ {DT_MAX_NNZ}, DT_BOX_RELAX "
        f"{DT_BOX_RELAX:g}.",
    ]), report)  # fmt: skip
    fam = []
    for lv in args.levels:
        probs = [(random_problem(lv, seed=problem_rng(args.seed, lv, i), **FAMILY), "none")
                 for i in range(args.problems)]  # fmt: skip
        fam.append(row({"levels": lv, "problems": len(probs)},
                       run_group(probs, show, f"family {lv}")))  # fmt: skip
    common.emit("\n## Family\n\n" + common.format_table(
        [h for h, _ in FAMILY_COLUMNS], [[r[k] for _, k in FAMILY_COLUMNS] for r in fam]
    ), report)  # fmt: skip
    kinds = [f"  {r['levels']} levels: {r['failure_kinds']}" for r in fam if r["failure_kinds"]]
    if kinds:
        common.emit("\nFailures by message:\n" + "\n".join(kinds), report)
    common.write_csv(out / "dt_plan_family.csv", fam)
    hier = []
    for reg in ("none", "l1"):
        probs = [(make_hierarchy(s, n=2 + s % 5, n_levels=1 + s % 5, integer=bool(s % 2)), reg)
                 for s in range(args.hierarchies)]  # fmt: skip
        label = {"family": "make_hierarchy", "regularization": reg, "problems": len(probs)}
        hier.append(row(label, run_group(probs, show, f"hierarchies {reg}")))
    if args.feasible:
        probs = [(feasible_hierarchy(s), "l1") for s in range(args.feasible)]
        label = {"family": "feasible_hierarchy", "regularization": "l1", "problems": len(probs)}
        hier.append(row(label, run_group(probs, show, "feasible")))
    cols = (("family", "family"), ("regularization", "regularization"), *FAMILY_COLUMNS[1:14])
    common.emit("\n## Random hierarchies\n\n" + common.format_table(
        [h for h, _ in cols], [[r[k] for _, k in cols] for r in hier]
    ), report)  # fmt: skip
    common.write_csv(out / "dt_plan_hierarchies.csv", hier)
    loops = [r for preset in args.presets for r in run_loop(preset, args.steps, show)]
    if loops:
        common.emit("\n## Control loop (dt + l1)\n\n" + common.format_table(
            [h for h, _ in LOOP_COLUMNS], [[r[k] for _, k in LOOP_COLUMNS] for r in loops]
        ), report)  # fmt: skip
        common.write_csv(out / "dt_plan_loop.csv", loops)
    common.emit(f"\nwrote {out}/dt_plan_family.csv, dt_plan_hierarchies.csv, dt_plan_loop.csv, "
                "dt_plan.md")  # fmt: skip
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m taskstack.benchmarks.dt_plan", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
