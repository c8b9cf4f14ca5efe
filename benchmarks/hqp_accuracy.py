"""hqp against the independent lexicographic least-squares reference (``bench hqp-accuracy``).

Per family and QP backend: how many answers match the reference at every level (correct),
differ while reported optimal (wrong), or end in a failure status (failed); how many the
level check verified or corrected; the median time of one solve. Families: the hard raw
documents of :func:`taskstack.hlp.random_family.hard_lexls_problem` (dependent rows, tiny
entries, rows repeated at two levels, 10^±6 scales) and the feasible-hierarchy family.
Writes ``hqp_accuracy.csv``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from taskstack.benchmarks import common
from taskstack.hlp.lexls_reference import lexls_reference
from taskstack.hlp.methods.hqp_check import first_mismatch, level_norms
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import feasible_hierarchy, hard_lexls_problem
from taskstack.hlp.settings import QPBackend, SolverSettings
from taskstack.hlp.solver import Solver

FAMILIES: dict[str, Callable[[int], HierarchicalProblem]] = {
    "hard raw": hard_lexls_problem,
    "feasible": lambda s: feasible_hierarchy(s, max_n=12, max_levels=7),
}
COLUMNS = ("family", "backend", "problems", "correct", "wrong", "failed", "verified",
           "corrected", "median_ms")  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problems", type=int, default=200, help="problems per family")
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    out = common.out_dir(args.out)
    rows = []
    for fam, make in FAMILIES.items():
        problems = [make(args.seed + i) for i in range(args.problems)]
        refs = [lexls_reference(p) for p in problems]
        for backend in QPBackend:
            row = dict.fromkeys(COLUMNS, 0) | {"family": fam, "backend": backend.value}
            times = []
            for p, ref in zip(problems, refs, strict=True):
                if not ref.ok:
                    continue
                solver = Solver(settings=SolverSettings("hqp", "none", qp_backend=backend))
                t0 = time.perf_counter()
                r = solver.solve(p)
                times.append(time.perf_counter() - t0)
                row["problems"] += 1
                if not r.ok or r.x is None:
                    row["failed"] += 1
                    continue
                key = (
                    "verified"
                    if r.verification and r.verification.value == "verified"
                    else "corrected"
                )
                row[key] += 1
                bad = first_mismatch(p, r.x, level_norms(p, r.x), ref.norms)
                row["correct" if bad is None else "wrong"] += 1
            row["median_ms"] = round(1e3 * common.median(times), 3)
            rows.append(row)
    common.emit(common.format_table(COLUMNS, [[r[c] for c in COLUMNS] for r in rows]))
    common.write_csv(out / "hqp_accuracy.csv", rows)
    common.emit(f"\nwrote {out}/hqp_accuracy.csv")
    return 0
