"""Example 1: the library quick start — a strict hierarchy of linear rows, solved and checked.

Three variables x in [−1, 1]³, a hard budget x0 + x1 + x2 ≤ 1.5 (level 0, never relaxed),
then three relaxable levels, highest priority first:

1. ``x0 = target``     (an equality; the target is 0.8, then 0.3),
2. ``x1 >= 0.5``       (one-sided),
3. ``sum = 2``         (conflicts with the budget: it keeps a violation of 0.5),

and ℓ1 regularisation last (the smallest ‖x‖₁ among the optima). A level's violation is the ℓ1
distance to its rows, in their units; ``wlp-adaptive`` solves one weighted LP and verifies it
level by level. A kept ``Solver`` hot-starts the next call: the second solve reuses the
compiled LP (``plan_builds`` stays 1) and the last basis.
Run: ``.venv/bin/python examples/01_quick_start.py``
"""

from __future__ import annotations

import numpy as np
from taskstack import HierarchicalProblem, Level, Rows, Solver, SolveResult, Status


def budget_problem(x0_target: float) -> HierarchicalProblem:
    """The stack above, with level 1's target ``x0_target``."""
    return HierarchicalProblem.build(
        3,
        [
            Level("x0 = target", Rows([[1, 0, 0]], [x0_target], [x0_target])),
            Level("x1 >= 0.5", Rows([[0, 1, 0]], [0.5], [np.inf])),
            Level("sum = 2", Rows([[1, 1, 1]], [2.0], [2.0])),
        ],
        hard=Rows([[1, 1, 1]], [-np.inf], [1.5]),
        x_lb=[-1, -1, -1],
        x_ub=[1, 1, 1],
    )


def report(label: str, result: SolveResult) -> None:
    print(f"{label}: status {result.status}, verification {result.verification}, "
          f"{result.solves} LP solve(s), {result.wall_time_s * 1e3:.2f} ms")  # fmt: skip
    print(f"  x = {np.round(result.x, 6).tolist()}   hard violation {result.hard_violation:.1e}")
    for name, v in zip(result.level_names, result.violations, strict=True):
        print(f"  {name:<16} violation {v:.6f}")


solver = Solver("wlp-adaptive", regularization="l1")  # keep it: later calls hot-start
first = solver.solve(budget_problem(0.8))
if first.status != Status.OPTIMAL:  # a solve never raises: the status says what happened
    raise SystemExit(f"{first.status}: {first.message}")
report("x0 target 0.8", first)

second = solver.solve(budget_problem(0.3))  # same structure, new numbers: refreshed in place
report("x0 target 0.3", second)
print(f"compiled LPs: {solver.plan_builds}; solves answered by the kept basis in the second "
      f"call: {second.kept_basis_solves}")  # fmt: skip
