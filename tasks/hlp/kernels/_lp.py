"""The kernels (numba) of the kept basis: its check, its dual solves and its level proofs; and
every kernel's warm-up (the row kernels: :mod:`._rows`).

Each mirrors a numpy reference line for line — :meth:`KeptBasis.check`,
:meth:`KeptBasis.column_duals`, ``basis_proof._kept_basis_proof`` — with the same tests in the
same order. The factor is LAPACK's ``getrf`` form (``lu`` packed, ``piv`` 0-based row
interchanges), so either path's solves read the other's; only the rounding of the sums
differs (``KERNEL_MATCH_RELATIVE``).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from taskstack.hlp.kernels import _hqp, _hqp_check
from taskstack.hlp.kernels._rows import refresh_soft, report_values


@njit(cache=True, nogil=True)
def lu_factor(M: np.ndarray, piv: np.ndarray) -> bool:  # pragma: no cover - compiled
    """``M`` overwritten by its LU factor with partial pivoting (``getrf``); False when a pivot
    is exactly zero (LAPACK's ``info > 0``)."""
    k = M.shape[0]
    for j in range(k):
        p = j
        big = abs(M[j, j])
        for i in range(j + 1, k):
            a = abs(M[i, j])
            if a > big:
                big, p = a, i
        piv[j] = p
        if p != j:
            for t in range(k):
                M[j, t], M[p, t] = M[p, t], M[j, t]
        d = M[j, j]
        if d == 0.0:
            return False
        inv = 1.0 / d
        for i in range(j + 1, k):
            M[i, j] *= inv
        for i in range(j + 1, k):
            f = M[i, j]
            if f != 0.0:
                for t in range(j + 1, k):
                    M[i, t] -= f * M[j, t]
    return True


@njit(cache=True, nogil=True)
def lu_solve(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:  # pragma: no cover
    """``b`` overwritten by ``M⁻¹ b`` (``getrs``, no transpose)."""
    k = lu.shape[0]
    for i in range(k):
        p = piv[i]
        if p != i:
            b[i], b[p] = b[p], b[i]
    for i in range(k):
        s = b[i]
        for t in range(i):
            s -= lu[i, t] * b[t]
        b[i] = s
    for i in range(k - 1, -1, -1):
        s = b[i]
        for t in range(i + 1, k):
            s -= lu[i, t] * b[t]
        b[i] = s / lu[i, i]


@njit(cache=True, nogil=True)
def lu_solve_transposed(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:  # pragma: no cover
    """``b`` overwritten by ``M⁻ᵀ b`` (``getrs`` with ``trans = 1``)."""
    k = lu.shape[0]
    for i in range(k):  # Uᵀ w = b
        s = b[i]
        for t in range(i):
            s -= lu[t, i] * b[t]
        b[i] = s / lu[i, i]
    for i in range(k - 1, -1, -1):  # Lᵀ v = w
        s = b[i]
        for t in range(i + 1, k):
            s -= lu[t, i] * b[t]
        b[i] = s
    for i in range(k - 1, -1, -1):
        p = piv[i]
        if p != i:
            b[i], b[p] = b[p], b[i]


@njit(cache=True, nogil=True)
def _finite(v: np.ndarray, huge: float) -> bool:  # pragma: no cover - compiled
    for a in v:  # noqa: SIM110 - (a loop numba compiles)
        if not (-huge < a < huge):  # a NaN fails too
            return False
    return True


@njit(cache=True, nogil=True)
def _row_dot(
    starts: np.ndarray, index: np.ndarray, values: np.ndarray, r: int, v: np.ndarray
) -> float:  # pragma: no cover - compiled
    end = starts[r + 1] if r + 1 < starts.size else values.size
    s = 0.0
    for e in range(starts[r], end):
        s += values[e] * v[index[e]]
    return s


@njit(cache=True, nogil=True)
def check_basis(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    c: np.ndarray,
    bounds: np.ndarray,
    src: np.ndarray,
    rows: np.ndarray,
    bc: np.ndarray,
    col_pos: np.ndarray,
    sign: np.ndarray,
    free: np.ndarray,
    ptol: float,
    dtol: float,
    huge: float,
    rtol: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:meth:`KeptBasis.check` in one call on the LP's row-wise matrix (``starts``, ``index``,
    ``values``; ``col_pos[j]``: column ``j``'s place among the basic ones, −1 if nonbasic):
    ``(ok, u, y, lu, piv, open_sign, objective)``, ``u`` the variables ``[columns | rows]``."""
    nrow, ncol = starts.size, c.size
    nvar = nrow + ncol
    k = bc.size
    u = np.empty(nvar)
    y = np.zeros(nrow)
    lu = np.zeros((k, k))
    piv = np.empty(k, dtype=np.int32)
    open_sign = np.empty(nvar)
    fail = (False, u, y, lu, piv, open_sign, 0.0)
    for i in range(nvar):
        u[i] = bounds[src[i]]
    if not _finite(u, huge):
        return fail
    target = np.empty(k)
    zb = np.empty(k)
    for i in range(k):
        r = rows[i]
        target[i] = u[ncol + r]
        end = starts[r + 1] if r + 1 < nrow else values.size
        s = 0.0
        for e in range(starts[r], end):
            j = index[e]
            s += values[e] * u[j]
            if col_pos[j] >= 0:
                lu[i, col_pos[j]] = values[e]
        zb[i] = target[i] - s
    if not lu_factor(lu, piv):
        return fail
    lu_solve(lu, piv, zb)
    if not _finite(zb, huge):
        return fail
    for j in range(k):
        u[bc[j]] = zb[j]
    for r in range(nrow):
        u[ncol + r] = _row_dot(starts, index, values, r, u)
    if not _finite(u[ncol:], huge):
        return fail
    lb, ub = bounds[:nvar], bounds[nvar : 2 * nvar]
    for i in range(nvar):
        if max(lb[i] - u[i], u[i] - ub[i]) > ptol:
            return fail
    for i in range(k):
        if abs(u[ncol + rows[i]] - target[i]) > ptol:
            return fail
    if not _finite(c, huge):
        return fail
    yk = np.empty(k)
    for j in range(k):
        yk[j] = c[bc[j]]
    lu_solve_transposed(lu, piv, yk)
    if not _finite(yk, huge):
        return fail
    for i in range(k):
        y[rows[i]] = yk[i]
    g = np.empty(nvar)
    _reduced_costs(starts, index, values, c, y, g)
    for i in range(nvar):
        open_sign[i] = 0.0 if lb[i] == ub[i] else sign[i]
        if open_sign[i] * g[i] < -dtol:
            return fail
    cmax = 0.0
    for j in range(k):
        cmax = max(cmax, abs(c[bc[j]]))
    btol = max(dtol, rtol * cmax)  # the basic reduced costs' residual (KEPT_BASIS_RESIDUAL_REL)
    for j in range(k):
        if abs(g[bc[j]]) > btol:
            return fail
    for i in free:
        if abs(g[i]) > dtol:
            return fail
    obj = 0.0
    for j in range(ncol):
        obj += c[j] * u[j]
    return (True, u, y, lu, piv, open_sign, obj)


@njit(cache=True, nogil=True)
def _reduced_costs(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    c: np.ndarray,
    y: np.ndarray,
    g: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``g = [c − Aᵀy | y]``, the rows in increasing order for every column (as the dense
    product sums them)."""
    nrow, ncol = starts.size, c.size
    for j in range(ncol):
        g[j] = c[j]
    for r in range(nrow):
        yr = y[r]
        end = starts[r + 1] if r + 1 < nrow else values.size
        for e in range(starts[r], end):
            g[index[e]] -= values[e] * yr
        g[ncol + r] = yr


@njit(cache=True, nogil=True)
def column_duals(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    lu: np.ndarray,
    piv: np.ndarray,
    rows: np.ndarray,
    bc: np.ndarray,
    gc: np.ndarray,
    tol: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:meth:`KeptBasis.column_duals`: ``(ok, [reduced costs of the columns | row duals])``."""
    nrow, ncol = starts.size, gc.size
    k = bc.size
    yk = np.empty(k)
    for j in range(k):
        yk[j] = gc[bc[j]]
    lu_solve_transposed(lu, piv, yk)
    y = np.zeros(nrow)
    for i in range(k):
        y[rows[i]] = yk[i]
    out = np.empty(ncol + nrow)
    _reduced_costs(starts, index, values, gc, y, out)
    for j in range(k):
        if not abs(out[bc[j]]) <= tol:
            return False, out
    return True, out


@njit(cache=True, nogil=True)
def kept_level_proof(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    lu: np.ndarray,
    piv: np.ndarray,
    rows: np.ndarray,
    bc: np.ndarray,
    open_sign: np.ndarray,
    free: np.ndarray,
    n: int,
    slack_level: np.ndarray,
    slack_cost: np.ndarray,
    i: int,
    loud: np.ndarray,
    lam: np.ndarray,
    vs: np.ndarray,
    tol: float,
    margin: float,
) -> bool:  # pragma: no cover - compiled
    """``basis_proof._kept_basis_proof``: level ``i`` proved from the kept basis with
    ``g = c_i + Σ_loud λ_k c_k`` (``loud[k]``: level ``k`` above ``i`` violated)."""
    ncol = open_sign.size - starts.size
    gc = np.zeros(ncol)
    for j in range(n, ncol):
        lv = slack_level[j - n]
        if lv == i:
            gc[j] = slack_cost[j - n]
        elif lv < i and loud[lv]:
            gc[j] = lam[lv] * slack_cost[j - n]
    ok, d = column_duals(starts, index, values, lu, piv, rows, bc, gc, tol)
    if not ok:
        return False
    for j in range(d.size):
        w = d[j] * open_sign[j]
        if n <= j < ncol:
            lv = slack_level[j - n]
            if lv < i and not loud[lv]:
                w = 0.0
        if w < -tol:
            return False
    for j in free:
        if abs(d[j]) > tol:
            return False
    buy = 0.0
    for k in range(i):
        if loud[k] or not vs[k] > 0.0:
            continue
        rate = 0.0
        for j in range(n, ncol):
            if slack_level[j - n] == k and slack_cost[j - n] > 0.0:
                rate = max(rate, -d[j] / slack_cost[j - n])
        buy += vs[k] * max(rate, 0.0)
    return buy <= margin


@njit(cache=True, nogil=True)
def adaptive_proofs(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    lu: np.ndarray,
    piv: np.ndarray,
    rows: np.ndarray,
    bc: np.ndarray,
    open_sign: np.ndarray,
    free: np.ndarray,
    n: int,
    slack_level: np.ndarray,
    slack_cost: np.ndarray,
    v: np.ndarray,
    norm_sum: np.ndarray,
    eps: np.ndarray,
    imp_abs: float,
    imp_rel: float,
    dual_tol: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Adaptive WLP's level checks from the kept basis (``AdaptiveWLP._check`` with
    :func:`kept_level_proof`, the WLP's weights ``eps`` as the multipliers), top down:
    ``(the first violated level not proved, or −1; how many were proved)``."""
    p = v.size
    ms = np.empty(p)
    for k in range(p):  # a level's check margin (normalised units), as _check has it
        ms[k] = imp_abs * max(norm_sum[k], 1e-300) + imp_rel * abs(v[k])
    loud = np.zeros(p, dtype=np.bool_)
    lam = np.zeros(p)
    proved = 0
    for i in range(p - 1):  # the last level needs no check
        if not v[i] > ms[i]:
            continue
        for k in range(i):
            loud[k] = not v[k] <= ms[k]
            lam[k] = eps[k] / eps[i] if loud[k] else 0.0
        top = 0.0
        for e in range(slack_level.size):
            if slack_level[e] == i:
                top = max(top, slack_cost[e])
        tol = dual_tol * max(top, 1e-300)
        if not kept_level_proof(starts, index, values, lu, piv, rows, bc, open_sign, free, n,
                                slack_level, slack_cost, i, loud, lam, v, tol, ms[i]):  # fmt: skip
            return i, proved
        proved += 1
    return -1, proved


def warm_up() -> None:
    """Call every kernel once on a tiny LP (loads them from the cache, or compiles them)."""
    A = np.array([[1.0, 1.0]])
    i1 = np.zeros(1, dtype=np.int64)
    f0 = np.zeros(0, dtype=np.int64)
    starts, index = np.zeros(1, dtype=np.int32), np.array([0, 1], dtype=np.int32)
    values = np.ones(2)
    bounds = np.array([0.0, 0.0, 1.0, 0.0, 10.0, 1.0, 0.0])  # [lb | ub | 0], vars [x0 x1 r]
    src = np.array([0, 6, 5], dtype=np.int64)
    col_pos = np.array([-1, 0], dtype=np.int64)
    sign = np.array([1.0, 0.0, -1.0])
    c = np.array([1.0, 1.0])
    _, _, _, lu, piv, _, _ = check_basis(starts, index, values, c, bounds, src, i1, i1 + 1,
                                         col_pos, sign, f0, 1e-7, 1e-7, 1e20, 1e-14)  # fmt: skip
    column_duals(starts, index, values, lu, piv, i1, i1 + 1, c.copy(), 1e-7)
    x = np.zeros(2)
    keep = np.ones(1, dtype=np.bool_)
    lv = np.zeros(2, dtype=np.int64)
    kept_level_proof(starts, index, values, lu, piv, i1, i1 + 1, sign, f0, 1, lv[:1], c[:1], 0,
                     keep, c, c, 1e-10, 1e-9)  # fmt: skip
    adaptive_proofs(starts, index, values, lu, piv, i1, i1 + 1, sign, f0, 1, lv[:1], c[:1],
                    c.copy(), c.copy(), c.copy(), 1e-9, 1e-9, 1e-10)  # fmt: skip
    _hqp.warm_up()
    report_values(x, A, bounds[:1], bounds[3:4], i1, keep, False, 2, True, x, True, x, x, A,
                  bounds[:1], bounds[3:4])  # fmt: skip
    refresh_soft(A, bounds[:1], bounds[3:4], x[:1], f0, keep, keep, x[:1], x[1:], x.copy(), f0,
                 f0, f0, x[:0].copy(), f0, f0, i1, 1e-12)  # fmt: skip
    basic = np.array([1], dtype=np.int32)  # HiGHS's basic variables (getBasicVariables)
    highs_basis_proofs(starts, index, values, c, bounds, basic, x, 1, lv[:1], c[:1], c.copy(),
                       c.copy(), c.copy(), 1e-9, 1e20, 1e-9, 1e-9, 1e-10, True)  # fmt: skip
    warm_pivots()


# The pivots and the proofs after HiGHS read the kernels above (they import this module):
# imported once those exist.
from taskstack.hlp.kernels._pivots import dual_pivots  # noqa: E402
from taskstack.hlp.kernels._pivots import warm_up as warm_pivots  # noqa: E402
from taskstack.hlp.kernels._proofs import highs_basis_proofs  # noqa: E402

# The kernels a solve calls (:func:`taskstack.hlp.kernels.cached` reads their cache index).
KERNELS = (
    check_basis,
    column_duals,
    kept_level_proof,
    adaptive_proofs,
    report_values,
    refresh_soft,
    _hqp.hqp_fill,
    _hqp.hqp_scaled_fill,
    _hqp.hqp_point,
    _hqp.hqp_answer,
    _hqp_check.hqp_stationary,
    highs_basis_proofs,
    dual_pivots,
)
