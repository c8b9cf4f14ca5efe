"""The former duality-trick build, kept as the reference for the compiled plan.

The folded LP rebuilt with scipy.sparse on every call, the way DT was first written: the
compiled :class:`taskstack.hlp.methods.dt_plan.DTPlan` must give the very same LP (matrix,
bounds, costs) when it leaves no bound out (tests/hlp/test_dt_plan.py), and
``python -m taskstack.benchmarks.dt_plan`` times the two against each other. Not a solver to
use: it is slower, it keeps the ±1e6 box as rows and it has no SLP fallback.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.proxsuite import ProxQP
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Outcome, Tally, failed
from taskstack.hlp.methods.l2 import l2_step
from taskstack.hlp.model import BackendStatus, LinearModel

__all__ = ["GeneralLP", "LegacyDualityTrickLP", "ref_build_dt", "ref_first_level", "ref_fold"]


@dataclass
class GeneralLP:
    """``min cᵀz  s.t.  E z = e,  G z ≥ h,  z[P] ≥ 0``."""

    c: np.ndarray
    E: sp.csr_matrix
    e: np.ndarray
    G: sp.csr_matrix
    h: np.ndarray
    nonneg: np.ndarray  # bool per column

    @property
    def ncol(self) -> int:
        return self.c.size

    def to_model(self) -> LinearModel:
        """The LP as a sparse :class:`LinearModel`."""
        A = sp.vstack([self.E, self.G], format="csr")
        inf = np.full(self.h.size, np.inf)
        col_lb = np.where(self.nonneg, 0.0, -np.inf)
        return LinearModel(
            self.c, A, np.concatenate([self.e, self.h]), np.concatenate([self.e, inf]),
            col_lb, np.full(self.ncol, np.inf),
        )  # fmt: skip


def _rows_to_general(
    A: np.ndarray, lb: np.ndarray, ub: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows ``lb ≤ A x ≤ ub`` as ``E x = e`` (equalities) and ``G x ≥ h`` (finite sides)."""
    eq = lb == ub
    lo = ~eq & np.isfinite(lb)
    hi = ~eq & np.isfinite(ub)
    G = np.vstack([A[lo], -A[hi]])
    h = np.concatenate([lb[lo], -ub[hi]])
    return A[eq], lb[eq], G, h


def _level_rows(el: ElasticLP, k: int) -> np.ndarray:
    """The elastic LP's rows of level ``k``."""
    rows = el.blocks[k].rows
    return np.arange(rows.start, rows.stop)


def ref_first_level(el: ElasticLP, k: int) -> GeneralLP:
    """SLP's LP of level ``k``: x, the hard rows, the x bounds as rows, level ``k``'s rows."""
    n = el.n
    M, rlb, rub = el.model.A, el.model.row_lb, el.model.row_ub
    b = el.blocks[k]
    cols = np.concatenate([np.arange(n), b.slack_cols])
    rows = _level_rows(el, k)
    A = np.vstack([M[: el.n_hard_rows][:, cols], M[rows][:, cols]])
    lb = np.concatenate([rlb[: el.n_hard_rows], rlb[rows]])
    ub = np.concatenate([rub[: el.n_hard_rows], rub[rows]])
    E, e, G, h = _rows_to_general(A, lb, ub)
    ncol = cols.size
    eye = np.eye(ncol)[:n]
    fixed = el.x_lb == el.x_ub
    lo = ~fixed & np.isfinite(el.x_lb)
    hi = ~fixed & np.isfinite(el.x_ub)
    E = np.vstack([E, eye[fixed]])
    e = np.concatenate([e, el.x_lb[fixed]])
    G = np.vstack([G, eye[lo], -eye[hi]])
    h = np.concatenate([h, el.x_lb[lo], -el.x_ub[hi]])
    c = np.concatenate([np.zeros(n), b.slack_cost])
    nonneg = np.concatenate([np.zeros(n, bool), np.ones(b.slack_cols.size, bool)])
    return GeneralLP(c, sp.csr_matrix(E), e, sp.csr_matrix(G), h, nonneg)


def ref_fold(lp: GeneralLP, el: ElasticLP, k: int) -> GeneralLP:
    """The next LP: ``lp``'s constraints, its dual with a zero gap, level ``k``'s rows."""
    nz, ne, ng = lp.ncol, lp.e.size, lp.h.size
    n = el.n
    b = el.blocks[k]
    rows = _level_rows(el, k)
    A_k = el.model.A[rows][:, :n]
    S = el.model.A[rows][:, b.slack_cols]
    lb_k, ub_k = el.model.row_lb[rows], el.model.row_ub[rows]
    ns, s_cost = b.slack_cols.size, b.slack_cost
    Ak_full = sp.hstack([sp.csr_matrix(A_k), sp.csr_matrix((A_k.shape[0], nz - n)),
                         sp.csr_matrix(S), sp.csr_matrix((A_k.shape[0], ne + ng))])  # fmt: skip
    Ek, ek, Gk, hk = _rows_to_general(Ak_full.toarray(), lb_k, ub_k)
    zeros = lambda r, c: sp.csr_matrix((r, c))  # noqa: E731
    E_old = sp.hstack([lp.E, zeros(ne, ns + ne + ng)])
    G_old = sp.hstack([lp.G, zeros(ng, ns + ne + ng)])
    D = sp.hstack([zeros(nz, nz + ns), lp.E.T, lp.G.T], format="csr")
    free = ~lp.nonneg
    E_dual, e_dual = D[np.flatnonzero(free)], lp.c[free]
    G_dual, h_dual = -D[np.flatnonzero(lp.nonneg)], -lp.c[lp.nonneg]
    gap = sp.csr_matrix(np.concatenate([-lp.c, np.zeros(ns), lp.e, lp.h])[None, :])
    E = sp.vstack([E_old, sp.csr_matrix(Ek), E_dual], format="csr")
    e = np.concatenate([lp.e, ek, e_dual])
    G = sp.vstack([G_old, sp.csr_matrix(Gk), G_dual, gap], format="csr")
    h = np.concatenate([lp.h, hk, h_dual, [0.0]])
    c = np.concatenate([np.zeros(nz), s_cost, np.zeros(ne + ng)])
    nonneg = np.concatenate([lp.nonneg, np.ones(ns, bool), np.zeros(ne, bool), np.ones(ng, bool)])
    return GeneralLP(c, E, e, G, h, nonneg)


def ref_build_dt(el: ElasticLP) -> GeneralLP | None:
    """The folded LP of ``el`` (None: no level has rows)."""
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    if not active:
        return None
    lp = ref_first_level(el, active[0])
    for k in active[1:]:
        lp = ref_fold(lp, el, k)
    return lp


class LegacyDualityTrickLP:
    """The former DT method: the folded LP rebuilt with scipy.sparse on every call."""

    def __init__(self) -> None:
        self._lp = HighsLP()
        self._qp = ProxQP()

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        """One call: build the folded LP, solve it (then the ℓ2 QP, if any)."""
        lp = ref_build_dt(el)
        if lp is None:
            if el.Q is not None:
                return l2_step(el, np.full(el.p, np.inf), self._qp, tally)
            self._lp.load(el.rowwise(np.zeros(el.shape[1])))
            sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "DT")
            return Outcome(sol.status, sol.z[: el.n].copy())  # type: ignore[index]
        model = lp.to_model()
        tally.lp_size = (*model.A.shape, int(model.A.nnz))
        self._lp.load(model)
        sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
        if sol.status == BackendStatus.OPTIMAL and el.Q is not None:
            return l2_step(el, el.level_values_at(sol.z[: el.n]), self._qp, tally)  # type: ignore[index]
        if sol.status != BackendStatus.OPTIMAL:
            return failed(sol, "DT")
        return Outcome(BackendStatus.OPTIMAL, sol.z[: el.n].copy())  # type: ignore[index]
