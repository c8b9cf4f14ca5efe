"""A problem cell: one raw hierarchical problem solved by the cell's method and by SLP.

Problems of the letter's family are drawn as ``taskstack bench accuracy`` draws them (one
stream per spec seed, level count and index), so a sweep with ``seed: 0`` regenerates Table I
problem for problem, at any size. Both solvers are fresh (cold), as in that benchmark. A cell
matches when every level's violation equals SLP's within the tolerances of
:func:`taskstack.hlp.compare.levels_match`; without an SLP answer ``matched`` is empty.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from taskstack.hlp.compare import level_mismatch
from taskstack.hlp.document import ProblemDocument
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Method, RateBounds
from taskstack.hlp.solver import Solver


def family_rng(seed: int, levels: int, index: int) -> np.random.Generator:
    """The stream of problem ``index`` at ``levels`` (``benchmarks/accuracy.problem_rng``)."""
    return np.random.default_rng(np.random.SeedSequence((seed, levels, index)))


def cell_problem(cell: dict[str, Any]) -> tuple[HierarchicalProblem, RateBounds | None]:
    """The problem (and rate bounds) of a problem cell."""
    axes, job = cell["axes"], cell["job"]
    if "document" in job:
        doc = ProblemDocument.model_validate(job["document"])
        return doc.to_problem(), doc.to_rate_bounds()
    rng = family_rng(int(job["spec_seed"]), int(axes["levels"]), int(axes["problem"]))
    return random_problem(int(axes["levels"]), seed=rng, **job["family"]), None


def _solve(axes: dict[str, Any], method: str, problem: HierarchicalProblem,
           rates: RateBounds | None, budget: float) -> SolveResult:  # fmt: skip
    solver = Solver(method, regularization=axes.get("regularization") or "none",
                    gamma=axes.get("gamma") if method == axes.get("method") else None,
                    qp_backend=axes.get("qp_backend") or "daqp", time_limit_s=budget)  # fmt: skip
    return solver.solve(problem, rate_bounds=rates)


def run_problem_cell(cell: dict[str, Any]) -> dict[str, Any]:
    """Solve one problem cell; the row of its result against SLP's."""
    axes, budget = cell["axes"], float(cell["job"]["timeout_s"])
    problem, rates = cell_problem(cell)
    method = axes.get("method") or Method.WLP.value
    res = _solve(axes, method, problem, rates, budget)
    ref = res if method == Method.SLP.value else _solve(axes, "slp", problem, rates, budget)
    matched: bool | None = None
    first: int | None = None
    if ref.ok:
        same = res.ok and len(res.violations) == len(ref.violations)
        first = level_mismatch(res.violations, ref.violations) if same else 0
        matched = first is None
    row: dict[str, Any] = {
        "method": method, "regularization": res.regularization,
        "solve_status": res.status.value, "reference_status": ref.status.value,
        "matched": matched, "first_mismatch": first,
        "wall_time_ms": res.wall_time_s * 1e3, "solver_time_ms": res.solver_time_s * 1e3,
        "solves": res.solves, "iterations": res.iterations,
        "verification": None if res.verification is None else res.verification.value,
        "hard_violation": res.hard_violation if res.ok else None,
        "failures": int(not res.ok),
    }  # fmt: skip
    for name, v, r in zip(res.level_names, res.violations, ref.violations, strict=False):
        row[f"violation.{name}"] = float(v) if np.isfinite(v) else None
        row[f"violation_error.{name}"] = float(abs(v - r)) if np.isfinite(v - r) else None
    return row


__all__ = ["cell_problem", "family_rng", "run_problem_cell"]
