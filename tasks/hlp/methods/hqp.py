"""Lexicographic least squares (HQP baseline): a cascade of QPs with ProxSuite.

Level ``k`` solves, over ``(x, v)`` with ``v`` free,

    min ½‖v‖²   s.t.  lb_k ≤ A_k x − v ≤ ub_k,  hard rows and bounds,
                      lb_j + v_j* ≤ A_j x ≤ ub_j + v_j*   (j < k, optima fixed),

in the problem's own units. Regularisation is HQP's Tikhonov damping: the last
level adds ``½ δ xᵀQx`` (``δ = HQP_DAMPING``; ``l1`` and ``l2`` both mean it here,
since the least-squares version of the rows ``x = 0`` is ``½‖x‖²``). A separate
last QP over the fixed set would be exact but is often a single point, which
ProxSuite then calls infeasible. This is the ℓ2
hierarchy the letter compares sparsity against; its ℓ1 violations are reported
but are not those of the ℓ1 hierarchy. One kept ProxSuite QP per stage.
"""

from __future__ import annotations

import numpy as np

from tasks.hlp.backends.proxsuite import ProxQP
from tasks.hlp.elastic import ElasticLP
from tasks.hlp.methods.common import Outcome, Tally, failed
from tasks.hlp.model import BackendStatus, LinearModel
from tasks.hlp.problem import Rows
from tasks.tolerances import HQP_DAMPING, HQP_FIX_TOL


class LexLeastSquares:
    """Persistent cascade of least-squares QPs."""

    def __init__(self) -> None:
        self._qps: dict[int, ProxQP] = {}

    def _qp(self, k: int) -> ProxQP:
        return self._qps.setdefault(k, ProxQP())

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        n = el.n
        fixed: list[Rows] = [_hard_rows_folded(el)]
        levels = [lv for lv in el.problem.levels if lv.rows.m > 0]
        x = None
        Q = el.Q if el.Q is not None else np.eye(n)
        damping = el.regularization.value != "none"
        for k, lv in enumerate(levels):
            A, lb, ub = lv.rows
            m = A.shape[0]
            F = Rows.stack(fixed, n)
            ncol = n + m
            H = np.zeros((ncol, ncol))
            H[n:, n:] = np.eye(m)
            if k == len(levels) - 1 and damping:  # Tikhonov step folded into the last level
                H[:n, :n] = HQP_DAMPING * Q
            rows_A = np.vstack([np.hstack([F.A, np.zeros((F.m, m))]), np.hstack([A, -np.eye(m)])])
            model = LinearModel(
                np.zeros(ncol), rows_A, np.concatenate([F.lb, lb]), np.concatenate([F.ub, ub]),
                np.concatenate([el.x_lb, np.full(m, -np.inf)]),
                np.concatenate([el.x_ub, np.full(m, np.inf)]), H,
            )  # fmt: skip
            sol = tally.add(self._qp(k).solve(model))
            if sol.status == BackendStatus.INFEASIBLE and k > 0:
                # Fixed residuals consistent only to ProxSuite's accuracy: open them to
                # slabs of ±HQP_FIX_TOL and try once more.
                nf = fixed[0].m
                model.row_lb[nf : F.m] -= HQP_FIX_TOL
                model.row_ub[nf : F.m] += HQP_FIX_TOL
                sol = tally.add(self._qp(k).solve(model))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, f"HQP level {lv.name!r}")
            x, v = sol.z[:n], sol.z[n:]  # type: ignore[index]
            fixed.append(_fix(A, lb, ub, v))
        if x is None:  # no relaxable level: the min-norm point of the hard level
            F = Rows.stack(fixed, n)
            model = LinearModel(np.zeros(n), F.A, F.lb, F.ub, el.x_lb, el.x_ub, Q)
            sol = tally.add(self._qp(len(levels)).solve(model))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "HQP regularisation")
            x = sol.z
        return Outcome(BackendStatus.OPTIMAL, np.asarray(x, dtype=float).copy())


def _fix(A: np.ndarray, lb: np.ndarray, ub: np.ndarray, v: np.ndarray) -> Rows:
    """Rows of a solved level with their least-squares residual ``v*`` kept.

    A row that was met (``|v*|`` within ``HQP_FIX_TOL``) keeps its own bounds; a violated
    row becomes the equality ``a·x = bound + v*`` on the side it violated (an equality
    row: ``b + v*``). Equalities, not thin slabs ``[b + v* − tol, b + v* + tol]``:
    ProxSuite's proximal iterations crawl on such slabs (MAX_ITER on the dual arm).
    """
    met = np.abs(v) <= HQP_FIX_TOL
    target = np.where(v > 0, ub + v, lb + v)  # v > 0: above ub; v < 0: below lb
    return Rows(A, np.where(met, lb, target), np.where(met, ub, target))


def _hard_rows_folded(el: ElasticLP) -> Rows:
    """The hard rows that stay rows after folding (normalised), as in the elastic LP."""
    h = el.n_hard_rows
    m = el.model
    return Rows(m.A[:h, : el.n], m.row_lb[:h], m.row_ub[:h])
