"""hqp judged level by level by a route that did not produce it (``bench hqp-accuracy``).

Per family and QP backend: how many answers are correct, wrong (reported optimal while an
explicit point keeps every higher level and improves one: the reference's point, or one found
along a descent direction by :func:`taskstack.hlp.lexls_judge.judge`) or failed (a failure
status); how many the level check verified or corrected; the median time of one solve.
Families: the hard raw documents of :func:`taskstack.hlp.random_family.hard_lexls_problem`
(dependent rows, tiny entries, rows repeated at two levels, 10^±6 scales), the
feasible-hierarchy family, and random mink stacks on the dual iiwa through the mink adapter
(:mod:`taskstack.benchmarks.hqp_mink_family`: ComTask, AxisAlignTask, one frame at two levels,
a pose split over two levels). Writes ``hqp_accuracy.csv``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from importlib.util import find_spec

from taskstack.benchmarks import common
from taskstack.hlp.lexls_judge import judge
from taskstack.hlp.lexls_reference import lexls_reference
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import feasible_hierarchy, hard_lexls_problem
from taskstack.hlp.settings import QPBackend, SolverSettings
from taskstack.hlp.solver import Solver

RAW_FAMILIES: dict[str, Callable[[int], HierarchicalProblem]] = {
    "hard raw": hard_lexls_problem,
    "feasible": lambda s: feasible_hierarchy(s, max_n=12, max_levels=7),
}
COLUMNS = ("family", "backend", "problems", "correct", "wrong", "failed", "verified",
           "corrected", "median_ms")  # fmt: skip
Verdict = tuple[str, str | None, float]  # correct / wrong / failed, verification, seconds


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problems", type=int, default=200, help="problems per family")
    p.add_argument("--no-mink", action="store_true", help="leave out the mink family")
    common.add_common_arguments(p)


def raw_verdict(problem: HierarchicalProblem, backend: str) -> Verdict:
    """Solve ``problem`` by hqp (no regularisation) on ``backend`` and judge it."""
    solver = Solver(settings=SolverSettings("hqp", "none", qp_backend=backend))
    t0 = time.perf_counter()
    r = solver.solve(problem)
    seconds = time.perf_counter() - t0
    ver = r.verification.value if r.verification is not None else None
    if not r.ok or r.x is None:
        return "failed", ver, seconds
    ref = lexls_reference(problem)
    return judge(problem, r.x, [ref.x if ref.ok else None]), ver, seconds


def _families(args: argparse.Namespace) -> dict[str, Callable[[int, str], Verdict]]:
    fams: dict[str, Callable[[int, str], Verdict]] = {
        name: (lambda s, b, make=make: raw_verdict(make(s), b))
        for name, make in RAW_FAMILIES.items()
    }
    if args.no_mink:
        return fams
    if find_spec("mink") is None:
        common.emit("mink is not installed (the test extra): the mink family is left out")
        return fams
    from taskstack.benchmarks.hqp_mink_family import judge_case, mink_case

    def mink(seed: int, backend: str) -> Verdict:
        v = judge_case(mink_case(seed), backend)
        return v.verdict, v.verification, v.seconds

    fams["mink"] = mink
    return fams


def run(args: argparse.Namespace) -> int:
    out = common.out_dir(args.out)
    rows = []
    for fam, verdict_of in _families(args).items():
        for backend in QPBackend:
            row = dict.fromkeys(COLUMNS, 0) | {"family": fam, "backend": backend.value}
            times = []
            for i in range(args.problems):
                verdict, ver, seconds = verdict_of(args.seed + i, backend.value)
                times.append(seconds)
                row["problems"] += 1
                row[verdict] += 1
                if ver in ("verified", "corrected") and verdict != "failed":
                    row[ver] += 1
            row["median_ms"] = round(1e3 * common.median(times), 3)
            rows.append(row)
    common.emit(common.format_table(COLUMNS, [[r[c] for c in COLUMNS] for r in rows]))
    common.write_csv(out / "hqp_accuracy.csv", rows)
    common.emit(f"\nwrote {out}/hqp_accuracy.csv")
    return 0
