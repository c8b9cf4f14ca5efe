"""The kernel (numba) that puts HiGHS's optimal basis in the kept-basis check's form.

After a kept basis, adaptive WLP's level proofs read the kept-basis check's LU, duals and
signs in one compiled call (:func:`taskstack.hlp.kernels._lp.adaptive_proofs`). After HiGHS
answered they had HiGHS's factor behind one BTRAN per objective and numpy around it, several
times the cost. So HiGHS's basis is given the kept basis' index sets here (its basic variables;
each nonbasic on the bound nearer its value, as the numpy proof reads it), the kept-basis check
refactors and holds it to HiGHS's optimality conditions, and the same proofs run on that factor.
The numpy reference: ``highs_basis.highs_basis_statuses`` and
:class:`taskstack.hlp.backends.kept_basis.KeptBasis` (the index sets). This module reads
:mod:`._lp`'s kernels and ``_lp`` imports it at its end: use it through
:func:`taskstack.hlp.kernels.compiled`.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from taskstack.hlp.kernels._lp import adaptive_proofs, check_basis
from taskstack.hlp.kernels._pivots import status_sets

# HiGHS's basis statuses (kept_basis.LOWER, BASIC, UPPER, ZERO).
_LOWER, _BASIC, _UPPER, _ZERO = 0, 1, 2, 3


@njit(cache=True, nogil=True)
def highs_basis_sets(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    bounds: np.ndarray,
    basic: np.ndarray,
    z: np.ndarray,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The basis ``basic`` (HiGHS's order: column ``j`` as ``j``, row ``r`` as ``−1 − r``) at
    the point ``z`` of the LP (row-wise ``starts``, ``index``, ``values``; ``bounds`` =
    ``[lb | ub | 0]`` over ``[columns | rows]``) in :class:`KeptBasis`'s form:
    ``(ok, status, rows, basic_cols, col_pos, src, sign, free)``. A nonbasic variable sits on
    the nearer finite bound of its value (a row's: its activity at ``z``), free with neither.
    ``ok`` False: an index out of range, or not a basis the check can factor."""
    nrow, ncol = starts.size, z.size
    nvar = nrow + ncol
    status = np.full(nvar, -1, dtype=np.int8)
    ok = nvar > 0
    for b in basic:
        i = b if b >= 0 else ncol - 1 - b
        if 0 <= i < nvar:
            status[i] = _BASIC
        else:
            ok = False
    k = 0
    for i in range(nvar):
        if status[i] == _BASIC:
            k += i < ncol
            continue
        if i < ncol:
            value = z[i]
        else:
            r = i - ncol
            end = starts[r + 1] if r + 1 < nrow else values.size
            value = 0.0
            for e in range(starts[r], end):
                value += values[e] * z[index[e]]
        lb, ub = bounds[i], bounds[nvar + i]
        if abs(value - lb) <= abs(value - ub) and lb > -np.inf:
            status[i] = _LOWER
        elif ub < np.inf:
            status[i] = _UPPER
        else:
            status[i] = _ZERO
    src, rows, bc, col_pos, sign, free = status_sets(status, ncol)
    ok = ok and k > 0 and k == rows.size
    return ok, status, rows, bc, col_pos, src, sign, free


@njit(cache=True, nogil=True)
def highs_basis_proofs(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    c: np.ndarray,
    bounds: np.ndarray,
    basic: np.ndarray,
    z: np.ndarray,
    n: int,
    slack_level: np.ndarray,
    slack_cost: np.ndarray,
    v: np.ndarray,
    norm_sum: np.ndarray,
    eps: np.ndarray,
    ptol: float,
    huge: float,
    imp_abs: float,
    imp_rel: float,
    dual_tol: float,
    batched: bool,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`highs_basis_sets`, the kept-basis check of those sets on the LP (``c``,
    ``bounds``; the weighted cost's dual signs not tested: ``dtol`` = ∞), its point held to
    ``z`` within ``ptol``, then (``batched``) :func:`adaptive_proofs` on its factor, in one call:
    ``(ok, first, proved, status, u, y, lu, piv, open_sign, objective)``; ``ok`` False: the
    basis refused (the rest unset)."""
    ncol = c.size
    ok, status, rows, bc, col_pos, src, sign, free = highs_basis_sets(
        starts, index, values, bounds, basic, z
    )
    if not ok:
        e = np.empty(0)
        return (False, 0, 0, status, e, e, np.empty((0, 0)), np.empty(0, dtype=np.int32), e,
                0.0)  # fmt: skip
    ok, u, y, lu, piv, open_sign, obj = check_basis(
        starts,
        index,
        values,
        c,
        bounds,
        src,
        rows,
        bc,
        col_pos,
        sign,
        free,
        ptol,
        np.inf,
        huge,
        0.0,
    )
    for j in range(ncol):
        if not ok:
            break
        ok = abs(u[j] - z[j]) <= ptol
    if not ok or not batched:
        return ok, 0, 0, status, u, y, lu, piv, open_sign, obj
    first, proved = adaptive_proofs(
        starts, index, values, lu, piv, rows, bc, open_sign, free, n, slack_level, slack_cost,
        v, norm_sum, eps, imp_abs, imp_rel, dual_tol,
    )  # fmt: skip
    return True, first, proved, status, u, y, lu, piv, open_sign, obj
