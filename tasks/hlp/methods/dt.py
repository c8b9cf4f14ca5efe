"""Duality-trick LP (letter §II-C): the sequential problem as one LP.

Every LP is kept in the general form

    min cᵀz   s.t.  E z = e,  G z ≥ h,  z_j ≥ 0 (j ∈ P),  z_j free (j ∉ P),

whose dual is ``max eᵀμ + hᵀλ`` s.t. ``(Eᵀμ + Gᵀλ)_j = c_j`` (j ∉ P),
``(Eᵀμ + Gᵀλ)_j ≤ c_j`` (j ∈ P), ``λ ≥ 0``. Level 1's LP is that of SLP. Level
``k+1`` keeps level ``k``'s constraints, adds its own soft rows and slacks, the
dual feasibility of level ``k`` over new variables ``(μ_k, λ_k)``, and the
*reversed weak-duality row* ``eᵀμ_k + hᵀλ_k ≥ c_kᵀz``: only a zero duality gap
satisfies it, so level ``k``'s violation is held at its optimum without ever
solving level ``k``. Sign-constrained variables are kept as column signs (they
dualise to inequality rows, not to new variables), which keeps the growth to
what the recursion needs. One HiGHS solve of the last LP gives every level's
optimum; with ℓ2 regularisation one more QP over the optimum set DT found follows, as in SLP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from tasks.hlp.backends.highs import HighsLP
from tasks.hlp.backends.proxsuite import ProxQP
from tasks.hlp.elastic import ElasticLP
from tasks.hlp.methods.common import Outcome, Tally, failed
from tasks.hlp.methods.slp import l2_step
from tasks.hlp.model import BackendStatus, LinearModel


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
        A = sp.vstack([self.E, self.G], format="csr")
        inf = np.full(self.h.size, np.inf)
        col_lb = np.where(self.nonneg, 0.0, -np.inf)
        return LinearModel(
            self.c, A, np.concatenate([self.e, self.h]), np.concatenate([self.e, inf]),
            col_lb, np.full(self.ncol, np.inf),
        )  # fmt: skip


def _rows_to_general(A: np.ndarray, lb: np.ndarray, ub: np.ndarray):
    """Split double-sided rows into equalities and ``≥`` rows."""
    eq = lb == ub
    lo = ~eq & np.isfinite(lb)
    hi = ~eq & np.isfinite(ub)
    G = np.vstack([A[lo], -A[hi]])
    h = np.concatenate([lb[lo], -ub[hi]])
    return A[eq], lb[eq], G, h


def first_level(el: ElasticLP, k: int) -> GeneralLP:
    """General form of SLP's LP for LP level ``k`` alone (x, hard rows, its slacks)."""
    n = el.n
    M, rlb, rub = el.model.A, el.model.row_lb, el.model.row_ub
    b = el.blocks[k]
    cols = np.concatenate([np.arange(n), b.slack_cols])
    rows = _level_rows(el, k)
    A = np.vstack([M[: el.n_hard_rows][:, cols], M[rows][:, cols]])
    lb = np.concatenate([rlb[: el.n_hard_rows], rlb[rows]])
    ub = np.concatenate([rub[: el.n_hard_rows], rub[rows]])
    E, e, G, h = _rows_to_general(A, lb, ub)
    # x bounds become rows (they are not sign constraints); fixed x → equalities.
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


def _level_rows(el: ElasticLP, k: int) -> np.ndarray:
    rows = el.blocks[k].rows
    return np.arange(rows.start, rows.stop)


def fold(lp: GeneralLP, el: ElasticLP, k: int | None) -> GeneralLP:
    """Next LP: ``lp``'s constraints, its dual with a zero gap, level ``k``'s rows.

    ``k=None`` adds no level (used before an ℓ2 step); the new objective is then 0.
    """
    nz, ne, ng = lp.ncol, lp.e.size, lp.h.size
    n = el.n
    if k is None:
        A_k = np.zeros((0, n))
        lb_k = ub_k = np.zeros(0)
        ns, s_cost = 0, np.zeros(0)
        S = np.zeros((0, 0))
    else:
        b = el.blocks[k]
        rows = _level_rows(el, k)
        A_k = el.model.A[rows][:, :n]
        S = el.model.A[rows][:, b.slack_cols]
        lb_k, ub_k = el.model.row_lb[rows], el.model.row_ub[rows]
        ns, s_cost = b.slack_cols.size, b.slack_cost
    # Column layout: [z (nz) | new slacks (ns) | μ (ne) | λ (ng)].
    # Level-k soft rows on (x, slacks).
    Ak_full = sp.hstack([sp.csr_matrix(A_k), sp.csr_matrix((A_k.shape[0], nz - n)),
                         sp.csr_matrix(S), sp.csr_matrix((A_k.shape[0], ne + ng))])  # fmt: skip
    Ek, ek, Gk, hk = _rows_to_general(Ak_full.toarray(), lb_k, ub_k)
    zeros = lambda r, c: sp.csr_matrix((r, c))  # noqa: E731
    # Old constraints padded.
    E_old = sp.hstack([lp.E, zeros(ne, ns + ne + ng)])
    G_old = sp.hstack([lp.G, zeros(ng, ns + ne + ng)])
    # Dual feasibility: D = Eᵀμ + Gᵀλ over the old columns.
    D = sp.hstack([zeros(nz, nz + ns), lp.E.T, lp.G.T], format="csr")
    free = ~lp.nonneg
    E_dual, e_dual = D[np.flatnonzero(free)], lp.c[free]
    G_dual, h_dual = -D[np.flatnonzero(lp.nonneg)], -lp.c[lp.nonneg]
    # Reversed weak duality: eᵀμ + hᵀλ − cᵀz ≥ 0.
    gap = sp.csr_matrix(np.concatenate([-lp.c, np.zeros(ns), lp.e, lp.h])[None, :])
    E = sp.vstack([E_old, sp.csr_matrix(Ek), E_dual], format="csr")
    e = np.concatenate([lp.e, ek, e_dual])
    G = sp.vstack([G_old, sp.csr_matrix(Gk), G_dual, gap], format="csr")
    h = np.concatenate([lp.h, hk, h_dual, [0.0]])
    c = np.concatenate([np.zeros(nz), s_cost, np.zeros(ne + ng)])
    nonneg = np.concatenate([lp.nonneg, np.ones(ns, bool), np.zeros(ne, bool), np.ones(ng, bool)])
    return GeneralLP(c, E, e, G, h, nonneg)


def build_dt(el: ElasticLP) -> GeneralLP | None:
    """The single LP over all LP levels (None when no level has rows)."""
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    if not active:
        return None
    lp = first_level(el, active[0])
    for k in active[1:]:
        lp = fold(lp, el, k)
    return lp


class DualityTrickLP:
    """Persistent DT: the folded LP is rebuilt per call, HiGHS kept (hot start by shape)."""

    def __init__(self) -> None:
        self._lp = HighsLP()
        self._qp = ProxQP()

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        lp = build_dt(el)
        if lp is None:  # no relaxable rows: the hard level alone (ℓ2: its min-norm point)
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
            # ℓ2: one QP over the optimum set DT found (as SLP's last step).
            return l2_step(el, el.level_values_at(sol.z[: el.n]), self._qp, tally)  # type: ignore[index]
        if sol.status != BackendStatus.OPTIMAL:
            return failed(sol, "DT")
        return Outcome(BackendStatus.OPTIMAL, sol.z[: el.n].copy())  # type: ignore[index]
