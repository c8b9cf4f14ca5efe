"""Which hard rows make level 0 infeasible.

Solved only after a method reported infeasibility: the hard rows and the folded
box are relaxed by ℓ1 slacks; the rows (and bounds) still violated at the
least-violation point are the ones reported. A zero minimum means the hard level
is feasible and the method failed numerically.
"""

from __future__ import annotations

import numpy as np

from tasks.hlp.backends.highs import solve_lp
from tasks.hlp.elastic import ElasticLP
from tasks.hlp.model import BackendStatus, LinearModel
from tasks.tolerances import LP_PRIMAL_FEASIBILITY


def infeasible_hard_rows(el: ElasticLP) -> list[str] | None:
    """Names of the conflicting hard rows/bounds, [] if feasible, None if undecided."""
    n, h = el.n, el.n_hard_rows
    A = el.model.A[:h, :n]
    lb, ub = el.model.row_lb[:h], el.model.row_ub[:h]
    box_lo = np.isfinite(el.x_lb)
    box_hi = np.isfinite(el.x_ub)
    # Rows: hard rows, then x_i ≥ lb_i, then x_i ≤ ub_i, each with its own slack pair.
    eye = np.eye(n)
    R = np.vstack([A, eye[box_lo], eye[box_hi]])
    rlb = np.concatenate([lb, el.x_lb[box_lo], np.full(box_hi.sum(), -np.inf)])
    rub = np.concatenate([ub, np.full(box_lo.sum(), np.inf), el.x_ub[box_hi]])
    m = R.shape[0]
    M = np.hstack([R, np.eye(m), -np.eye(m)])
    c = np.concatenate([np.zeros(n), np.ones(2 * m)])
    model = LinearModel(
        c, M, rlb, rub,
        np.concatenate([np.full(n, -np.inf), np.zeros(2 * m)]), np.full(n + 2 * m, np.inf),
    )  # fmt: skip
    sol = solve_lp(model)
    if sol.status != BackendStatus.OPTIMAL or sol.z is None:
        return None
    slack = sol.z[n : n + m] + sol.z[n + m :]
    names = (
        [_hard_name(el, r) for r in range(h)]
        + [f"x_lb[{i}]" for i in np.flatnonzero(box_lo)]
        + [f"x_ub[{i}]" for i in np.flatnonzero(box_hi)]
    )
    return [names[j] for j in np.flatnonzero(slack > 10 * LP_PRIMAL_FEASIBILITY)]


def _hard_name(el: ElasticLP, r: int) -> str:
    return f"hard[{el.hard_row_index[r]}]"
