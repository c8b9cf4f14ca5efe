"""hqp's DAQP hierarchy: built from a compiled plan, or kept and refilled in place per step.

:func:`build_hierarchy` is the general build (any step); :class:`HierarchyLayout` keeps the
arrays of one plan's structure and writes a step's numbers into them — with the kernels in one
compiled call (``taskstack.hlp.kernels._hqp``), else with numpy, the same numbers either way.
The scaling, padding and residual variables: ``taskstack.hlp.methods.hqp.LexLeastSquares``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends.daqp import EQUALITY_SENSE, Hierarchy
from taskstack.hlp.elastic import ElasticLP, kernel_layout
from taskstack.hlp.problem import Rows, row_norms
from taskstack.tolerances import HQP_PAD, ZERO_ROW_NORM


def sqrt_factor(Q: np.ndarray) -> np.ndarray:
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


class HierarchyLayout:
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
        self.damped: bool | None = None  # the damping rows' presence the buffers are shaped for
        m_t = int(sum(sizes))
        self._inv, self._rel_k = np.zeros(m_t), np.zeros(m_t)  # the fused kernel's scratch
        self._args_key: tuple[object, ...] | None = None
        self._args: tuple[object, ...] | None = None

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
        self.damped = damped
        self._args_key: tuple[object, ...] | None = None  # the buffers changed: gather again

    def fill_compiled(
        self, kernel: Callable[..., int], damping: tuple[np.ndarray, np.ndarray] | None
    ) -> int | None:
        """:meth:`fill` with the levels' scales computed and the short rows tested in one
        compiled call (``_hqp.hqp_scaled_fill``): its code, or None where the rows are not in
        the kernel's layout. The call's arrays are the plan's and this layout's own, the same
        objects step after step: gathered once, while the soft rows and damping are the same."""
        el = self.el
        soft = el.soft_rows_shared()
        D = self._no_damping if damping is None else damping[0]
        key = self._args_key
        if key is None or key[0] is not soft or key[1] is not D or key[2] is not el.x_lb:
            self._args = self._kernel_args(soft, damping) if kernel_layout(soft) else None
            self._args_key = (soft, D, el.x_lb)
        args = self._args
        return None if args is None else kernel(el.soft_norms, *args)

    def _kernel_args(
        self, soft: Rows, damping: tuple[np.ndarray, np.ndarray] | None
    ) -> tuple[object, ...]:
        """``hqp_scaled_fill``'s arguments after the step's row norms."""
        h, el = self.h, self.el
        hard_A, hard_lb, hard_ub = el.hard_rows_shared()
        inv = self._inv
        D, d_norms = (self._no_damping, inv[:0]) if damping is None else damping
        return (soft.A, soft.lb, soft.ub, self.starts, ZERO_ROW_NORM, HQP_PAD, inv, self._rel_k,
                D, d_norms, hard_A, hard_lb, hard_ub, el.x_lb, el.x_ub, h.A, h.lower, h.upper,
                h.sense, self._idx, self._rh, h.n_hard, self._first, EQUALITY_SENSE)  # fmt: skip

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
        if kernels.compiled() is not None and kernel_layout(soft):  # one compiled call
            from taskstack.hlp.kernels import _hqp  # loaded with the kernels

            D, d_norms = (self._no_damping, inv[:0]) if damping is None else damping
            assert h.sense is not None
            _hqp.hqp_fill(soft.A, soft.lb, soft.ub, inv, rel, D, d_norms, hard_A, hard_lb,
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
