"""The last optimal basis, checked against a changed LP before HiGHS is run.

A control loop changes its LP a little every step and the last optimal basis usually stays
optimal: hot-started, HiGHS then runs 0 simplex iterations, yet a ``passModel`` and a ``run``
cost ~100–300 µs of fixed work (model pass, scaling, factorisation, its own checks). This
module does what that run does, on the LP's dense form, for LPs up to ``KEPT_BASIS_MAX_ENTRIES``
matrix entries. In the LP

The conditions checked and why they suffice: :class:`KeptBasis`.
"""

from __future__ import annotations

from functools import cached_property
from typing import NamedTuple

import numpy as np
from taskstack.hlp import kernels
from taskstack.tolerances import (
    KEPT_BASIS_MAX_ENTRIES,
    KEPT_BASIS_RESIDUAL_REL,
    LP_DUAL_FEASIBILITY,
    LP_PRIMAL_FEASIBILITY,
)

# HiGHS's basis statuses (highspy.HighsBasisStatus).
LOWER, BASIC, UPPER, ZERO = 0, 1, 2, 3


class CheckedBasis(NamedTuple):
    """An accepted basis: the LP's optimal point, its row duals and the basis factor."""

    z: np.ndarray  # (ncol,) column values
    y: np.ndarray  # (nrow,) row duals, HiGHS's sign convention
    objective: float
    lu: np.ndarray  # LU factor of A[N_r, B_c] (LAPACK getrf), for :meth:`KeptBasis.btran`
    piv: np.ndarray
    # (ncol + nrow,) the basis' sign with this LP's fixed variables (lb = ub) at 0: the
    # optimality condition is d·open_sign ≥ 0
    open_sign: np.ndarray


class KeptDuals(NamedTuple):
    """A checked basis as the basis proof reads it (:meth:`HighsLP.kept_duals`): its statuses
    and the factor of the LP it was accepted for (``A``, dense)."""

    basis: KeptBasis
    A: np.ndarray | None  # None: not made (the kernels read ``csr``)
    factor: CheckedBasis
    csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # (starts, index, values)

    @property
    def at_lower(self) -> np.ndarray:  # (ncol + nrow,) bool: nonbasic, d ≥ 0 wanted
        return self.basis.at_lower

    @property
    def at_upper(self) -> np.ndarray:  # ... d ≤ 0 wanted (a free nonbasic is in both)
        return self.basis.at_upper

    @property
    def free(self) -> np.ndarray:  # indices of the free nonbasic variables (d = 0 wanted)
        return self.basis.free

    def duals(self, g: np.ndarray, tol: float) -> np.ndarray | None:
        """:meth:`KeptBasis.duals` of the objective ``g``."""
        return self.basis.duals(self.A, self.factor, g, tol, csr=self.csr)

    def column_duals(self, gc: np.ndarray, tol: float) -> np.ndarray | None:
        """:meth:`KeptBasis.column_duals` of the objective ``gc`` (overwritten)."""
        return self.basis.column_duals(self.A, self.factor, gc, tol, csr=self.csr)

    @property
    def open_sign(self) -> np.ndarray:  # d·open_sign ≥ 0 wanted (see CheckedBasis)
        return self.factor.open_sign


class KeptBasis:
    r"""A basis (HiGHS statuses) with the index sets its check needs.

    .. math::  \min c^\top z \quad\text{s.t.}\quad s = A z,\;\; l \le z \le u,\;\; L \le s \le U

    a basis names ``m`` basic variables among the columns ``z`` and the row activities ``s``.
    The nonbasic ones sit on the bound their status names; the basic columns solve
    ``A[N_r, B_c] z_B = s_{N_r} − A[N_r, N_c] z_N`` over the nonbasic rows (as many as there are
    basic columns); the row duals solve ``A[N_r, B_c]^\top y_{N_r} = c_{B_c}`` (``y = 0`` on basic
    rows), the reduced costs are ``d = c − A^\top y``. The basis is **accepted** only when

    * the nonbasic rows' activities land on their bounds and the basic columns' reduced costs
      vanish, to the tolerances below (else the factor is too ill-conditioned to trust);
    * the point is primal feasible: every column and every row activity within its bounds
      ± ``LP_PRIMAL_FEASIBILITY``;
    * it is dual feasible: a column at its lower bound has ``d ≥ −LP_DUAL_FEASIBILITY``, at its
      upper ``d ≤ +tol``, a free nonbasic ``|d| ≤ tol``, a fixed one any sign; a row at its lower
      bound ``y ≥ −tol``, at its upper ``y ≤ tol`` (HiGHS's sign convention), an equality any.

    Those are HiGHS's own optimality conditions with HiGHS's own tolerances (the two constants are
    the options HiGHS gets), checked on the unscaled LP: an accepted basis is an optimal basis of
    the LP, and its point is what HiGHS returns from it after 0 iterations. A rejected one is
    handed to HiGHS as the hot start (:class:`taskstack.hlp.backends.highs.HighsLP`).

    Variables are ``[columns | rows]`` (a row's variable is its activity), as in the
    bounds ``lb``, ``ub`` that :meth:`check` takes.

    Args:
        col_status: status of each column (``LOWER``, ``BASIC``, ``UPPER``, ``ZERO``).
        row_status: status of each row.
    """

    def __init__(self, col_status: np.ndarray, row_status: np.ndarray) -> None:
        ncol, nrow = col_status.size, row_status.size
        status = np.concatenate([col_status, row_status]).astype(np.int8, copy=False)
        nvar = status.size
        self.shape = (nrow, ncol)
        basic = status == BASIC
        idx = np.flatnonzero(basic)
        split = int(np.searchsorted(idx, ncol))
        self.basic_cols, self.basic_rows = idx[:split], idx[split:] - ncol
        self.rows = np.flatnonzero(~basic[ncol:])  # the nonbasic rows N_r
        self._row_vars = ncol + self.rows
        k = split
        known = nvar and status[status.argmin()] >= LOWER and status[status.argmax()] <= ZERO
        self.usable = (bool(known) and k == self.rows.size and k > 0
                       and nrow * ncol <= KEPT_BASIS_MAX_ENTRIES)  # fmt: skip
        lower, upper = status == LOWER, status == UPPER
        # Where a variable's value comes from in [lb | ub | 0]: its bound, or 0 (basic, free).
        at = np.arange(nvar)
        self._src = np.where(lower, at, np.where(upper, at + nvar, 2 * nvar))
        self.sign = lower - upper.astype(np.float64)  # d·sign ≥ 0 wanted (0: basic, free)
        self.free = np.flatnonzero(status == ZERO)  # nonbasic at 0: d = 0 wanted
        self.at_lower = lower | (status == ZERO)  # a nonbasic with d ≥ 0 wanted (free: both)
        self.at_upper = upper | (status == ZERO)  # ... with d ≤ 0 wanted
        self._square = (self.rows[:, None] * ncol + self.basic_cols).ravel()
        self._col_pos = np.full(ncol, -1, dtype=np.int64)  # a column's place among the basic
        self._col_pos[self.basic_cols] = np.arange(k)
        # The basis in HiGHS's order for a BTRAN: columns as j, rows as −1 − r.
        self.basic_variables = np.concatenate([self.basic_cols, -1 - self.basic_rows])

    @classmethod
    def of_sets(cls, status: np.ndarray, ncol: int, sets: tuple[np.ndarray, ...]) -> KeptBasis:
        """The basis of the statuses ``status`` over ``[columns | rows]`` from the index sets
        a kernel made of them (:mod:`taskstack.hlp.kernels._pivots`; ``sets`` in
        :meth:`check_arrays`' order); the sets only the numpy path and the proofs read are made
        on first use. The constructor's ~25 numpy calls cost ~50 µs inside a control step."""
        kept = _SetsBasis.__new__(_SetsBasis)
        kept._src, kept.rows, kept.basic_cols, kept._col_pos, kept.sign, kept.free = sets
        nrow, k = status.size - ncol, kept.basic_cols.size
        kept.shape = (nrow, ncol)
        kept.usable = k == kept.rows.size and k > 0 and nrow * ncol <= KEPT_BASIS_MAX_ENTRIES
        kept.__dict__["status"] = status
        return kept

    @cached_property
    def status(self) -> np.ndarray:
        """The statuses over ``[columns | rows]`` (int8, HiGHS's codes), as the pivots read
        them."""
        nvar = self._src.size
        at = np.arange(nvar)
        out = np.where(self._src == at, LOWER, np.where(self._src == at + nvar, UPPER, BASIC))
        out = out.astype(np.int8)
        out[self.free] = ZERO
        return out

    def check(
        self,
        A: np.ndarray | None,
        c: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        *,
        bounds: np.ndarray | None = None,
        csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> CheckedBasis | None:
        """The optimum of ``min cᵀz, lb ≤ [z | A z] ≤ ub`` from this basis, or None when the
        basis is not optimal for it (or singular, or its solves do not reproduce the bounds
        the nonbasic rows sit on). ``bounds``: ``[lb | ub | 0]`` in one array, if the caller
        keeps one (``lb`` and ``ub`` its views). ``csr``: ``A`` row-wise (``starts``,
        ``index``, ``values``), what the kernel reads; ``A`` may then be None."""
        if (
            not self.usable
            or (c.size, lb.size - c.size) != self.shape[::-1]
            or (A is not None and A.shape != self.shape)
        ):
            return None
        nrow, ncol = self.shape
        ptol, dtol = LP_PRIMAL_FEASIBILITY, LP_DUAL_FEASIBILITY
        rows, bc, k = self.rows, self.basic_cols, self.basic_cols.size
        if bounds is None:
            bounds = np.concatenate([lb, ub, _ZERO])
        kern = kernels.compiled()
        if kern is not None:  # the same check in one compiled call
            starts, index, values = _csr(A) if csr is None else csr
            ok, u, y, lu, piv, open_sign, obj = kern.check_basis(
                starts, index, values, c, bounds, self._src, rows, bc, self._col_pos, self.sign,
                self.free, ptol, dtol, _HUGE, KEPT_BASIS_RESIDUAL_REL,
            )  # fmt: skip
            return CheckedBasis(u[:ncol], y, obj, lu, piv, open_sign) if ok else None
        from scipy.linalg import lapack  # on first use: a slow import the CLI skips

        if A is None:
            assert csr is not None
            A = _dense(self.shape, csr)

        u = bounds.take(self._src)  # nonbasic values, basic 0
        # A nonbasic variable on a bound HiGHS reads as infinite (≥ 1e20: a limit switched
        # off since the basis was optimal) or NaN: not a vertex of this LP. Tested before the
        # solve, so no infinity enters a product (0·inf would be NaN).
        if not _finite(u):
            return None
        z = u[:ncol]
        target = u.take(self._row_vars)  # the bounds the nonbasic rows sit on
        M = A.take(self._square).reshape(k, k)  # (A is C-contiguous: flat indices)
        lu, piv, info = lapack.dgetrf(M)
        if info != 0:
            return None
        zb, _ = lapack.dgetrs(lu, piv, target - (A @ z).take(rows))
        if not _finite(zb):  # a factor singular to rounding: huge or non-finite values
            return None
        z[bc] = zb
        np.dot(A, z, out=u[ncol:])
        if not _finite(u[ncol:]):  # a row activity HiGHS would read as infinite
            return None
        out = np.maximum(lb - u, u - ub)  # primal infeasibility of every variable
        res = np.abs(u.take(self._row_vars) - target)  # nonbasic rows off their bound
        if out[out.argmax()] > ptol or res[res.argmax()] > ptol:
            return None
        if not _finite(c):
            return None  # HiGHS reads a cost ≥ 1e20 as infinite
        y = np.zeros(nrow)
        y[rows], _ = lapack.dgetrs(lu, piv, c.take(bc), trans=1)
        if not _finite(y):
            return None
        g = np.concatenate([c - A.T @ y, y])  # reduced costs of columns; a row's is its dual
        # A fixed variable (or an equality row) takes either sign.
        open_sign = np.where(lb == ub, 0.0, self.sign)
        w = open_sign * g
        gb = np.abs(g.take(bc))  # basic reduced costs: 0 up to the solve's residual
        cb = np.abs(c.take(bc))
        btol = max(dtol, KEPT_BASIS_RESIDUAL_REL * float(cb[cb.argmax()]))
        if w[w.argmin()] < -dtol or gb[gb.argmax()] > btol:
            return None
        if self.free.size and np.abs(g.take(self.free)).max() > dtol:
            return None
        return CheckedBasis(z, y, float(c @ z), lu, piv, open_sign)

    def duals(
        self, A: np.ndarray | None, factor: CheckedBasis, g: np.ndarray, tol: float, *,
        csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray | None:  # fmt: skip
        """Reduced costs of the objective ``g`` (over ``[columns | rows]``, the rows' part
        zero) at this basis, over ``[columns | rows]`` (a row's: its dual); None when the
        basic columns' do not vanish to ``tol`` (the factor is too ill-conditioned)."""
        return self.column_duals(A, factor, g[: self.shape[1]].copy(), tol, csr=csr)

    def column_duals(
        self, A: np.ndarray | None, factor: CheckedBasis, gc: np.ndarray, tol: float, *,
        csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray | None:  # fmt: skip
        """:meth:`duals` of the objective ``gc`` on the columns (0 on the rows), without
        building it over ``[columns | rows]``; ``gc`` is overwritten. ``csr`` as in
        :meth:`check`."""
        bc = self.basic_cols
        kern = kernels.compiled()
        if kern is not None:
            starts, index, values = _csr(A) if csr is None else csr
            ok, g = kern.column_duals(starts, index, values, factor.lu, factor.piv, self.rows,
                                      bc, gc, tol)  # fmt: skip
            gc[:] = g[: gc.size]
            return g if ok else None
        from scipy.linalg import lapack  # on first use: a slow import the CLI skips

        if A is None:
            assert csr is not None
            A = _dense(self.shape, csr)

        y = np.zeros(self.shape[0])
        y[self.rows], _ = lapack.dgetrs(factor.lu, factor.piv, gc.take(bc), trans=1)
        gc -= y @ A
        gb = np.abs(gc.take(bc))
        return np.concatenate([gc, y]) if gb[gb.argmax()] <= tol else None

    def check_arrays(self) -> tuple[np.ndarray, ...]:
        """What the compiled check reads of this basis, in its argument order: where each
        variable's value comes from, the nonbasic rows, the basic columns, each column's place
        among them, the sign the reduced costs must have, the free nonbasic variables."""
        return self._src, self.rows, self.basic_cols, self._col_pos, self.sign, self.free

    def btran(self, A: np.ndarray, factor: CheckedBasis, rhs: np.ndarray) -> np.ndarray:
        """``y`` with ``Bᵀy = rhs`` for ``B = [A[:, B_c] | I[:, B_r]]`` (``rhs`` in the order
        of :attr:`basic_variables`): the row duals of an objective with these basic costs."""
        from scipy.linalg import lapack  # on first use: a slow import the CLI skips

        k = self.basic_cols.size
        rc, rr = rhs[:k], rhs[k:]
        y = np.zeros(self.shape[0])
        y[self.basic_rows] = rr
        # A[N_r, B_c]ᵀ y_N + A[B_r, B_c]ᵀ y_B = rhs_c
        b = rc - A[self.basic_rows][:, self.basic_cols].T @ rr
        y[self.rows], _ = lapack.dgetrs(factor.lu, factor.piv, b, trans=1)
        return y


class _SetsBasis(KeptBasis):
    """A :class:`KeptBasis` made by :meth:`KeptBasis.of_sets`: what the compiled check reads
    set, the rest made from its statuses when first read."""

    @cached_property
    def basic_rows(self) -> np.ndarray:  # type: ignore[override]
        return np.flatnonzero(self.status[self.shape[1] :] == BASIC)

    @cached_property
    def _row_vars(self) -> np.ndarray:  # type: ignore[override]
        return self.shape[1] + self.rows

    @cached_property
    def at_lower(self) -> np.ndarray:  # type: ignore[override]
        return (self.status == LOWER) | (self.status == ZERO)

    @cached_property
    def at_upper(self) -> np.ndarray:  # type: ignore[override]
        return (self.status == UPPER) | (self.status == ZERO)

    @cached_property
    def _square(self) -> np.ndarray:  # type: ignore[override]
        return (self.rows[:, None] * self.shape[1] + self.basic_cols).ravel()

    @cached_property
    def basic_variables(self) -> np.ndarray:  # type: ignore[override]
        return np.concatenate([self.basic_cols, -1 - self.basic_rows])


_ZERO = np.zeros(1)
_HUGE = 1e20  # HiGHS's infinite bound and cost: larger numbers are not checked here


def _csr(A: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The dense ``A`` row-wise, as the kernels read it (callers without the LP's own)."""
    assert A is not None
    rows, cols = np.nonzero(A)
    starts = np.searchsorted(rows, np.arange(A.shape[0])).astype(np.int32)
    return starts, cols.astype(np.int32), np.ascontiguousarray(A[rows, cols], dtype=float)


def _dense(shape: tuple[int, int], csr: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """The row-wise ``csr`` as a dense matrix of ``shape``."""
    starts, index, values = csr
    counts = np.diff(np.append(starts, values.size))
    A = np.zeros(shape)
    A[np.repeat(np.arange(shape[0]), counts), index] = values
    return A


def _finite(v: np.ndarray) -> bool:
    """Every entry of ``v`` below HiGHS's infinity in magnitude (False for a NaN): two
    reductions, no temporary and no floating-point warning."""
    return bool(v.min(initial=0.0) > -_HUGE and v.max(initial=0.0) < _HUGE)
