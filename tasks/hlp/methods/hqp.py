"""Lexicographic least squares (HQP baseline): DAQP's native hierarchy, or a ProxSuite cascade.

Level ``k`` solves, over ``(x, v)`` with ``v`` free,

    min ½‖v‖²   s.t.  lb_k ≤ A_k x − v ≤ ub_k,  hard rows and bounds,
                      every higher level's residuals v_j* kept   (j < k),

in the problem's own units (``v`` is row ``j``'s distance to ``[lb_j, ub_j]`` in the document's
units, not normalised). Regularisation is HQP's Tikhonov damping: the last level adds ``½ δ xᵀQx``
(``δ = HQP_DAMPING``; ``l1`` and ``l2`` both mean it here, since the least-squares version of the
rows ``x = 0`` is ``½‖x‖²``). The letter's ℓ2 baseline: its ℓ1 violations are reported, not
minimised. The backends, the scaling and the retries: :class:`LexLeastSquares`.
"""

from __future__ import annotations

import time

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends.daqp import EQUALITY_SENSE, DaqpQP, Hierarchy, solve_hierarchy
from taskstack.hlp.backends.proxsuite import ProxQP
from taskstack.hlp.backends.qp import QP_BACKENDS
from taskstack.hlp.elastic import ElasticLP, kernel_layout
from taskstack.hlp.methods.common import Outcome, Tally, failed
from taskstack.hlp.methods.hqp_check import check_or_repair
from taskstack.hlp.model import BackendSolution, BackendStatus, LinearModel
from taskstack.hlp.problem import Rows, row_norms
from taskstack.hlp.settings import Regularization
from taskstack.tolerances import (
    HQP_DAMPING,
    HQP_DAQP_ATTEMPTS,
    HQP_FIX_TOL,
    HQP_HARD_RETRY,
    HQP_PAD,
    L2_HARD,
    QP_TIME_LIMIT,
    ZERO_ROW_NORM,
)


class LexLeastSquares:
    """Persistent lexicographic least squares.

    **DAQP** (``qp_backend="daqp"``, default): one call with ``break_points``
    (``taskstack.hlp.backends.daqp.solve_hierarchy``). DAQP weights each row of a level by
    ``1/‖a‖²`` (it normalises rows), while the levels here are in the problem's units. So every
    level's rows are given one common norm ``ν_k`` before DAQP sees them — normalising then only
    scales that level's objective by ``1/ν_k²``, which does not move its minimisers:

    * the level is divided by ``ν_k`` (its largest row norm): levels scaled 1e6 apart (the
      feasible-hierarchy family) made DAQP fail at the smaller one;
    * a row of norm ``‖a‖/ν_k ≥ HQP_PAD`` is padded with ``√(1 − ‖a‖²/ν_k²)`` on one extra column
      ``d`` fixed at 0 (its residual is unchanged, its norm becomes 1);
    * a shorter row (padding would cancel digits) gets a residual variable ``e``: hard rows
      ``lb/ν_k ≤ a·x/ν_k − e ≤ ub/ν_k``, soft row ``e = 0``;
    * the damping: rows ``√δ Lᵀx = 0`` (``Q = LLᵀ``) join the last level, padded the same way,
      so it minimises ``(Σ v_j² + δ xᵀQx)/ν_p²``.

    A first version with a residual variable for every row and 17 more variables carrying the
    damping was 2.7× slower inside DAQP; damping rows put straight into the last level without
    padding are normalised to weight 1 (both measured). DAQP fixes the residuals a level reached to
    its primal tolerance: the first attempt's 1e-11 makes it agree with an exact cascade to ~5e-10
    (its default 1e-6 to ~1e-6). What freedom is left after the last level goes to ``min ½‖z‖²``
    (DAQP's identity metric): with regularisation ``none`` the answer is the minimum-norm
    least-squares point.

    In a control loop the hierarchy's arrays are kept (``_Layout``): allocated with their constant
    entries when the structure is first seen (level sizes, short rows, damping) and refilled in
    place each step, with the elastic plan's own row norms and without its LP numbers
    (``ElasticLP(lp_values=False)``); a row without direction, or an empty level, takes the
    general build. ``tests/hlp/test_hqp_backends.py`` checks the refilled arrays against the
    general build to the bit.

    DAQP's dual active set can still fail on degenerate stacks (rank-deficient, duplicated rows)
    or return a point that misses a hard row by ~1e-8, erratically in its settings. So the call
    tries ``HQP_DAQP_ATTEMPTS`` — pairs (ρ, primal tolerance), the later ones looser — until an
    answer meets the hard level to ``HQP_HARD_RETRY``; an answer off it by more than ``L2_HARD``
    is never returned. Measured on the feasible-hierarchy family (200 problems, 1–40 variables,
    levels scaled 10^±6): 185 answered at the first attempt, all 200 within six; without the
    retries 11 failed. When no attempt answers and the hard level alone is infeasible, the
    status is INFEASIBLE (the solver then names the rows).

    **ProxSuite** (``qp_backend="proxsuite"``): the former cascade, one kept QP per level (each
    solve started cold: see the backend); a solved level's residuals become equalities (slabs
    of ±``HQP_FIX_TOL`` on a retry). A separate last QP over the fixed set would be exact but is
    often a single point, which ProxSuite then calls infeasible: hence the damping folded into
    the last level.

    Args:
        qp_backend: ``daqp`` (one hierarchical DAQP call) or ``proxsuite`` (a cascade of
            ProxSuite QPs, one kept per level).
    """

    def __init__(self, qp_backend: str = "daqp") -> None:
        name = str(qp_backend)
        if name not in QP_BACKENDS:
            raise ValueError(f"unknown QP backend {qp_backend!r}; choose one of {QP_BACKENDS}")
        self.qp_backend = name
        self._qps: dict[int, ProxQP] = {}
        self._daqp = DaqpQP()
        self._layout: _Layout | None = None
        # (the plan's Q it was last asked for, √δ·Lᵀ, its row norms)
        self._damp: tuple[np.ndarray | None, np.ndarray, np.ndarray] | None = None

    def solve(self, el: ElasticLP, tally: Tally, *, time_limit_s: float | None = None) -> Outcome:
        """The lexicographic least-squares x of ``el``'s problem (module docstring).

        Args:
            el: the compiled problem (its levels, folded bounds, hard rows, ``Q``).
            tally: the call's tally (solves added; its deadline respected).
            time_limit_s: budget of this call [s] (``QP_TIME_LIMIT`` if None; the tally's
                deadline, when earlier, wins).
        """
        deadline = time.perf_counter() + (QP_TIME_LIMIT if time_limit_s is None else time_limit_s)
        if tally.deadline is not None:
            deadline = min(deadline, tally.deadline)
        if self.qp_backend == "daqp":
            out = self._solve_daqp(el, tally, deadline)
        else:
            out = self._solve_cascade(el, tally, deadline)
        if out.status == BackendStatus.OPTIMAL:
            return check_or_repair(el, out, deadline=deadline)
        if time.perf_counter() < deadline:  # (an infeasible hard level fails the cascade too)
            return check_or_repair(el, out, from_scratch=True, deadline=deadline)
        return out

    # ------------------------------------------------------------------ DAQP
    def _solve_daqp(self, el: ElasticLP, tally: Tally, deadline: float) -> Outcome:
        n = el.n
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return Outcome(BackendStatus.TIME_LIMIT, None, "HQP: time budget used up")
        damping = None
        if el.regularization is not Regularization.NONE:
            damping = self._damping_rows(el)
        h = self._hierarchy(el, damping)
        if h is None:  # no relaxable rows: the Q-norm-minimal point of the hard level
            sol = tally.add(self._daqp.solve(_hard_qp(el), time_limit_s=left))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "HQP regularisation")
            return Outcome(BackendStatus.OPTIMAL, np.asarray(sol.z, dtype=float)[:n].copy())
        best: tuple[float, np.ndarray] | None = None
        last = None
        for rho, primal_tol in HQP_DAQP_ATTEMPTS:
            sol = tally.add(solve_hierarchy(h, time_limit_s=left, rho_soft=rho,
                                            primal_tol=primal_tol))  # fmt: skip
            last = sol
            if sol.status in (BackendStatus.TIME_LIMIT, BackendStatus.ITERATION_LIMIT):
                return failed(sol, "HQP")  # the budget is spent: no retry
            if sol.status == BackendStatus.OPTIMAL:
                x = np.asarray(sol.z, dtype=float)[:n]
                hard = el.hard_violation_at(x)
                if hard <= HQP_HARD_RETRY:
                    return Outcome(BackendStatus.OPTIMAL, x.copy(), hard_violation=hard)
                if best is None or hard < best[0]:
                    best = (hard, x.copy())
            left = deadline - time.perf_counter()
            if left <= 0.0:
                break
        if best is not None and best[0] <= L2_HARD:
            return Outcome(BackendStatus.OPTIMAL, best[1], hard_violation=best[0])
        # No usable answer: an infeasible hard level is the likely reason; say so when it is.
        check = tally.add(self._daqp.solve(_hard_qp(el), time_limit_s=max(left, 1e-3)))
        if check.status == BackendStatus.INFEASIBLE:
            return Outcome(BackendStatus.INFEASIBLE, None, "HQP: the hard level is infeasible")
        if best is not None:
            msg = f"HQP: DAQP's answers violate the hard level by {best[0]:.1e}"
            return Outcome(BackendStatus.ERROR, None, msg)
        assert last is not None
        return failed(last, "HQP")

    def _hierarchy(
        self, el: ElasticLP, damping: tuple[np.ndarray, np.ndarray] | None
    ) -> Hierarchy | None:
        """:func:`build_hierarchy`'s hierarchy, written into the kept layout of this plan while
        its structure holds (level sizes, which rows are short, damping); the general build
        where a level is empty or a row has no direction this step."""
        st = el.soft_rows_shared()
        sizes = el.level_sizes
        total = st.A.shape[0]
        if not total or 0 in sizes:
            return build_hierarchy(el, damping)
        norms = el.soft_norms
        if norms[norms.argmin()] < ZERO_ROW_NORM:  # left out of the hierarchy: the general build
            return build_hierarchy(el, damping)
        lay = self._layout
        if lay is None or lay.el is not el or lay.sizes != sizes:
            lay = self._layout = _Layout(el, sizes)
        inv = (1.0 / np.maximum.reduceat(norms, lay.starts)).take(lay.level_of_row)
        rel = norms * inv
        short = rel < HQP_PAD
        if not lay.fits(short, damping is not None):
            lay.shape_for(short, damping is not None)
        return lay.fill(st, inv, rel, damping)

    def _damping_rows(self, el: ElasticLP) -> tuple[np.ndarray, np.ndarray]:
        """``√δ·Lᵀ`` (``LLᵀ = Q``) and its row norms, cached for equal Q (the plan's Q is its
        own copy, never written: it is held, not copied again)."""
        Q = el.Q
        cached = self._damp
        if cached is not None and cached[1].shape[0] == el.n:
            cq = cached[0]
            if (
                cq is Q
                or (Q is None and cq is None)
                or (Q is not None and cq is not None and np.array_equal(cq, Q))
            ):
                self._damp = (Q, cached[1], cached[2])  # the next call of this plan: `is`
                return cached[1], cached[2]
        factor = np.eye(el.n) if Q is None else _sqrt_factor(Q)
        D = np.ascontiguousarray(np.sqrt(HQP_DAMPING) * factor)  # (the kernel's layout)
        self._damp = (Q, D, row_norms(D))
        return D, self._damp[2]

    # ------------------------------------------------------------- ProxSuite
    def _qp(self, k: int) -> ProxQP:
        return self._qps.setdefault(k, ProxQP())

    def _solve_cascade(self, el: ElasticLP, tally: Tally, deadline: float) -> Outcome:
        n = el.n
        fixed: list[Rows] = [el.hard_rows()]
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
            sol = self._timed(k, model, tally, deadline)
            if sol.status == BackendStatus.INFEASIBLE and k > 0:
                # Fixed residuals consistent only to ProxSuite's accuracy: open them to
                # slabs of ±HQP_FIX_TOL and try once more.
                nf = fixed[0].m
                model.row_lb[nf : F.m] -= HQP_FIX_TOL
                model.row_ub[nf : F.m] += HQP_FIX_TOL
                sol = self._timed(k, model, tally, deadline)
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, f"HQP level {lv.name!r}")
            x, v = sol.z[:n], sol.z[n:]  # type: ignore[index]
            fixed.append(_fix(A, lb, ub, v))
        if x is None:  # no relaxable level: the min-norm point of the hard level
            F = Rows.stack(fixed, n)
            model = LinearModel(np.zeros(n), F.A, F.lb, F.ub, el.x_lb, el.x_ub, Q)
            sol = self._timed(len(levels), model, tally, deadline)
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "HQP regularisation")
            x = sol.z
        return Outcome(BackendStatus.OPTIMAL, np.asarray(x, dtype=float).copy())

    def _timed(self, k: int, model: LinearModel, tally: Tally, deadline: float) -> BackendSolution:
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return BackendSolution(BackendStatus.TIME_LIMIT, None, float("nan"), 0, 0.0,
                                   "time budget used up")  # fmt: skip
        return tally.add(self._qp(k).solve(model, time_limit_s=left))


def _sqrt_factor(Q: np.ndarray) -> np.ndarray:
    """``Lᵀ`` with ``LLᵀ = Q`` (Cholesky; an eigen square root when Q is only semidefinite)."""
    try:
        return np.linalg.cholesky(Q).T
    except np.linalg.LinAlgError:
        lam, V = np.linalg.eigh(0.5 * (Q + Q.T))
        return np.sqrt(np.maximum(lam, 0.0))[:, None] * V.T


def build_hierarchy(
    el: ElasticLP, damping: tuple[np.ndarray, np.ndarray] | None
) -> Hierarchy | None:
    """The DAQP hierarchy of ``el``'s least-squares levels (module docstring), or None when no
    level has a non-zero row.

    Args:
        el: the compiled problem (its levels in problem units, hard rows, folded bounds).
        damping: ``(√δ·Lᵀ, its row norms)`` to join the last level, or None.

    Columns ``z = [x | e (residuals of short rows) | d]``, ``d`` fixed at 0. Level ``k``'s
    rows and bounds are divided by ``ν_k`` (its largest row norm), then brought to norm 1: a
    row of norm ``≥ HQP_PAD`` is padded to ``[a, √(1 − ‖a‖²)]`` on ``d``; a shorter one
    (padding would cancel digits) gets a residual ``e`` instead (hard ``lb ≤ a·x − e ≤ ub``,
    soft ``e = 0``). Either way DAQP sees row residuals ``v_j/ν_k``. All-zero rows are left
    out (constant violation). Hard rows first: the elastic LP's, then the residuals'
    definitions.
    """
    n = el.n
    prob = el.problem
    sizes = [lv.rows.A.shape[0] for lv in prob.levels]
    total = sum(sizes)
    if not total:
        return None
    st = prob.stacked
    if st is not None and st.A.shape[0] == total:
        A, lb, ub = st  # the problem's own buffer: no copy
    else:
        A = np.concatenate([lv.rows.A for lv in prob.levels]).reshape(total, n)
        lb = np.concatenate([lv.rows.lb for lv in prob.levels])
        ub = np.concatenate([lv.rows.ub for lv in prob.levels])
    norms = row_norms(A)
    if norms.min() <= 0.0:
        keep = norms > 0.0
        ends = np.cumsum(sizes)
        sizes = [int(keep[e - m : e].sum()) for m, e in zip(sizes, ends, strict=True)]
        A, lb, ub, norms = A[keep], lb[keep], ub[keep], norms[keep]
    sizes = [m for m in sizes if m > 0]
    if not sizes:
        return None
    m_t = A.shape[0]
    starts = np.cumsum([0, *sizes[:-1]])
    # Each level divided by its largest row norm ν_k: unit rows everywhere (levels scaled
    # 1e6 apart made DAQP fail), the level's objective only scaled by 1/ν_k².
    inv = 1.0 / np.repeat(np.maximum.reduceat(norms, starts), sizes)
    A = A * inv[:, None]
    lb, ub, rel = lb * inv, ub * inv, norms * inv
    short = rel < HQP_PAD
    n_e = int(np.count_nonzero(short))
    n_d = 0 if damping is None else n
    hard_A, hard_lb, hard_ub = el.hard_rows()
    nh = hard_A.shape[0]
    ncol = n + n_e + 1
    n_hard = nh + n_e
    M = np.zeros((n_hard + m_t + n_d, ncol))
    M[:nh, :n] = hard_A
    S = M[n_hard:]  # the soft rows (a view)
    S[:m_t, :n] = A
    S[:m_t, -1] = np.sqrt(np.maximum(1.0 - rel * rel, 0.0))
    zeros_d = np.zeros(n_d)
    if damping is not None:
        D, d_norms = damping
        S[m_t:, :n] = D * inv[-1]
        d_rel = d_norms * inv[-1]
        S[m_t:, -1] = np.sqrt(np.maximum(1.0 - d_rel * d_rel, 0.0))
        sizes = [*sizes[:-1], sizes[-1] + n]
    fill = np.empty(n_e)
    lower = np.concatenate([el.x_lb, np.full(n_e, -np.inf), [0.0], hard_lb, fill, lb, zeros_d])
    upper = np.concatenate([el.x_ub, np.full(n_e, np.inf), [0.0], hard_ub, fill, ub, zeros_d])
    if n_e:  # residual variables: hard a·x − e ∈ [lb, ub], soft e = 0 (all per ν_k)
        idx = np.flatnonzero(short)
        cols = n + np.arange(n_e)
        rh = nh + np.arange(n_e)
        M[rh, :n] = A[idx]
        M[rh, cols] = -1.0
        S[idx, :n] = 0.0
        S[idx, -1] = 0.0
        S[idx, cols] = 1.0
        lower[ncol + rh], upper[ncol + rh] = lb[idx], ub[idx]
        lower[ncol + n_hard + idx] = upper[ncol + n_hard + idx] = 0.0
    return Hierarchy(M, lower, upper, n_hard, sizes)


class _Layout:
    """The arrays of :func:`build_hierarchy`'s hierarchy for one plan, kept between steps.

    What fixes the structure: the plan (its hard rows), the level sizes, which rows are short
    (a residual variable each), whether damping rows join the last level. Constant entries (the
    residuals' ±1, the fixed column ``d``, the damping rows' bounds, DAQP's break points) are
    written when the structure is set; :meth:`fill` writes a step's numbers — the same ones
    ``build_hierarchy`` computes — into the buffers.
    """

    def __init__(self, el: ElasticLP, sizes: tuple[int, ...]) -> None:
        self.el, self.sizes = el, sizes
        self.starts = np.cumsum([0, *sizes[:-1]])
        self._no_damping = np.zeros((0, el.n))  # (C-contiguous: the kernel's one signature)
        self.level_of_row = np.repeat(np.arange(len(sizes)), sizes)
        self._key: tuple[bytes, bool] | None = None

    def fits(self, short: np.ndarray, damped: bool) -> bool:
        return self._key == (short.tobytes(), damped)

    def shape_for(self, short: np.ndarray, damped: bool) -> None:
        """Allocate the buffers and write the constant entries for this structure."""
        el = self.el
        n, nh, m_t = el.n, el.n_hard_rows, int(sum(self.sizes))
        idx = np.flatnonzero(short)
        n_e = idx.size
        n_d = n if damped else 0
        ncol, n_hard = n + n_e + 1, nh + n_e
        M = np.zeros((n_hard + m_t + n_d, ncol))
        cols, rh = n + np.arange(n_e), nh + np.arange(n_e)
        M[rh, cols] = -1.0  # hard: a·x − e ∈ [lb, ub]
        M[n_hard + idx, cols] = 1.0  # soft: e = 0
        lower, upper = np.zeros(ncol + M.shape[0]), np.zeros(ncol + M.shape[0])
        lower[n : n + n_e], upper[n : n + n_e] = -np.inf, np.inf  # e free; d and damping: 0
        level_rows = [*self.sizes[:-1], self.sizes[-1] + n_d]
        first = ncol + n_hard
        self.h = Hierarchy(M, lower, upper, n_hard, level_rows, np.zeros(lower.size, np.intc),
                           np.cumsum([first, *level_rows], dtype=np.intc))  # fmt: skip
        self._idx, self._rh, self._first = idx, rh, first
        self._rel, self._tmp = np.zeros(m_t + n_d), np.zeros(m_t + n_d)
        self._key = (short.tobytes(), damped)

    def fill(
        self,
        soft: Rows,
        inv: np.ndarray,
        rel: np.ndarray,
        damping: tuple[np.ndarray, np.ndarray] | None,
    ) -> Hierarchy:
        """This step's hierarchy: ``soft`` (the problem's stacked rows) scaled by ``inv``
        (``1/ν_k`` per row), ``rel`` their scaled norms (see :func:`build_hierarchy`)."""
        h, el = self.h, self.el
        M, lower, upper = h.A, h.lower, h.upper
        n, nh, ncol, n_hard = el.n, el.n_hard_rows, M.shape[1], h.n_hard
        m_t = inv.size
        hard_A, hard_lb, hard_ub = el.hard_rows_shared()
        kern = kernels.compiled()
        if kern is not None and kernel_layout(soft):  # the same numbers in one compiled call
            D, d_norms = (self._no_damping, inv[:0]) if damping is None else damping
            assert h.sense is not None
            kern.hqp_fill(soft.A, soft.lb, soft.ub, inv, rel, D, d_norms, hard_A, hard_lb,
                          hard_ub, el.x_lb, el.x_ub, M, lower, upper, h.sense, self._idx,
                          self._rh, n_hard, self._first, EQUALITY_SENSE)  # fmt: skip
            return h
        M[:nh, :n] = hard_A
        S = M[n_hard:]
        np.multiply(soft.A, inv[:, None], out=S[:m_t, :n])
        r, t = self._rel, self._tmp  # every soft row's scaled norm, then the pad 1 − r²
        r[:m_t] = rel
        if damping is not None:
            D, d_norms = damping
            last = inv[-1]
            np.multiply(D, last, out=S[m_t:, :n])
            np.multiply(d_norms, last, out=r[m_t:])
        np.multiply(r, r, out=t)
        np.subtract(1.0, t, out=t)
        np.maximum(t, 0.0, out=t)
        np.sqrt(t, out=S[:, -1])
        lower[:n], upper[:n] = el.x_lb, el.x_ub
        lower[ncol : ncol + nh], upper[ncol : ncol + nh] = hard_lb, hard_ub
        s0 = ncol + n_hard
        np.multiply(soft.lb, inv, out=lower[s0 : s0 + m_t])
        np.multiply(soft.ub, inv, out=upper[s0 : s0 + m_t])
        idx = self._idx
        if idx.size:  # short rows: their scaled row moves to the hard part, e = 0 stays soft
            rh = self._rh
            M[rh, :n] = S[idx, :n]
            S[idx, :n] = 0.0
            S[idx, -1] = 0.0
            lower[ncol + rh], upper[ncol + rh] = lower[s0 + idx], upper[s0 + idx]
            lower[s0 + idx] = upper[s0 + idx] = 0.0
        first = self._first
        sense = h.sense
        assert sense is not None
        np.equal(lower[:first], upper[:first], out=sense[:first], casting="unsafe")
        sense[:first] *= EQUALITY_SENSE
        return h


def _hard_qp(el: ElasticLP) -> LinearModel:
    """``min ½ xᵀQx`` over the hard level (Q the identity without ℓ2)."""
    n = el.n
    A, lb, ub = el.hard_rows()
    Q = el.Q if el.Q is not None else np.eye(n)
    return LinearModel(np.zeros(n), A, lb, ub, el.x_lb.copy(), el.x_ub.copy(), Q)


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
