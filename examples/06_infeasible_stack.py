"""Example 6: an infeasible hard level explained by the rows that conflict, named.

Three joint velocities x [rad/s], each in [−1, 1] (the box: ``bounds[i]``), and hard rows
(``hard[j]``, never relaxed) that cannot all hold: joint 2 locked (x2 = 0) while the three
must push x0 + x1 + x2 ≥ 2.5 — joints 0 and 1 give at most 2. Two more hard rows are
satisfiable and take no part in it. A solve never raises: it returns ``infeasible_hard`` with
``infeasible_rows``, an irreducible conflicting set (drop any one of its rows and the rest is
feasible), which the script names. Then the same from rest with a rate box (|ẍ| ≤ 100 rad/s²
over Ts = 5 ms: |x| ≤ 0.5) — the conflict moves to the rate bounds — and the stack with the
lock released, which solves.

Run: ``.venv/bin/python examples/06_infeasible_stack.py``
"""

from __future__ import annotations

import numpy as np
from taskstack import HierarchicalProblem, Level, RateBounds, Rows, Solver, Status

JOINTS = 3
HardRows = list[tuple[str, list[float], float, float]]
HARD: HardRows = [  # (name, row, lb, ub)
    ("joint 2 locked", [0, 0, 1], 0.0, 0.0),
    ("push: x0 + x1 + x2 >= 2.5", [1, 1, 1], 2.5, np.inf),
    ("joints 0 and 1 in step", [1, -1, 0], 0.0, 0.0),
    ("joint 0 not backwards", [1, 0, 0], -0.5, np.inf),
]
RATE = RateBounds(x_prev=np.zeros(JOINTS), rate_lb=np.full(JOINTS, -100.0),
                  rate_ub=np.full(JOINTS, 100.0), ts=0.005)  # [rad/s], [rad/s²], [s]  # fmt: skip


def problem(hard: HardRows) -> HierarchicalProblem:
    rows = Rows(np.array([h[1] for h in hard], float), np.array([h[2] for h in hard]),
                np.array([h[3] for h in hard]))  # fmt: skip
    task = Level("reach: x0 + 2 x1 + 3 x2 = 1", Rows([[1, 2, 3]], [1.0], [1.0]))
    return HierarchicalProblem.build(JOINTS, [task], hard=rows, x_lb=-np.ones(JOINTS),
                                     x_ub=np.ones(JOINTS))  # fmt: skip


def name(ref: tuple[str, int], hard: HardRows) -> str:
    """What a conflicting row is, from its block and index (``hard[1]``, ``bounds[0]`` …)."""
    block, i = ref
    if block == "hard":
        return f"hard[{i}]        {hard[i][0]}"
    if block == "bounds":
        return f"bounds[{i}]      |x{i}| <= 1 rad/s"
    if block == "rate_bounds":
        return f"rate_bounds[{i}] |x{i} - x{i}_prev| <= {RATE.rate_ub[i] * RATE.ts:g} rad/s"
    return f"{block}[{i}]"


def explain(label: str, hard: HardRows, rate_bounds: RateBounds | None = None) -> None:
    solver = Solver("wlp-adaptive", regularization="l1")
    result = solver.solve(problem(hard), rate_bounds=rate_bounds)
    print(f"{label}: status {result.status}")
    if result.status == Status.INFEASIBLE_HARD:
        print(f"  {len(result.infeasible_rows)} rows conflict (irreducible):")
        for ref in result.infeasible_rows:
            print(f"    {name(ref, hard)}")
    else:
        print(f"  x = {np.round(result.x, 6).tolist()}")
        for level, v in zip(result.level_names, result.violations, strict=True):
            print(f"  {level:<28} violation {v:.6f}")


explain("1. the stack", HARD)
explain("2. from rest, with the rate box", HARD, RATE)
explain("3. joint 2 released", HARD[1:])
