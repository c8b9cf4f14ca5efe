"""Dual simplex pivots from the kept basis (numba): the LP moved, its last basis did not.

When row bounds move, the last optimal basis usually stays dual feasible and turns primal
infeasible by a little; a few bounded dual simplex pivots reach the new optimum, at a fraction
of a HiGHS ``run``'s fixed cost on these small dense LPs. :func:`dual_pivots` pivots on the
LP's own row-wise arrays, refactoring the basis block ``A[N_r, B_c]`` each pivot, and accepts
the result only by :func:`check_basis` (HiGHS's optimality conditions and tolerances, as for a
kept basis). Anything else (a dual infeasible start, the cap, a singular block, no entering
variable, the check refusing) is a code, and the caller runs HiGHS from the original basis.

Pricing: the largest infeasibility (rows have unit norm; exact dual steepest edge took as many
pivots on the dual-arm sequences, each dearer). Ratio test: Harris's two passes, relaxed by
less than the dual tolerance, the largest pivot among the near-ties. The check runs after a
pivot whose primal update (one solve on the old factor) lands feasible, else the next pricing.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from taskstack.tolerances import KEPT_BASIS_RESIDUAL_REL

# HiGHS's basis statuses (as kept_basis.py).
_LOWER, _BASIC, _UPPER, _ZERO = 0, 1, 2, 3

#: dual_pivots' outcome codes (what the caller reports, and tests read).
ACCEPTED, DUAL_INFEASIBLE, CAPPED, SINGULAR, NO_ENTERING, REJECTED = 0, 1, 2, 3, 4, 5


@njit(cache=True, nogil=True)
def _split(status: np.ndarray, ncol: int):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The basic columns ``bc``, the nonbasic rows ``rows`` (both increasing) and every column's
    place among the basic ones (``col_pos``, −1 if nonbasic)."""
    nvar = status.size
    k = 0
    for j in range(ncol):
        k += status[j] == _BASIC
    nr = 0
    for i in range(ncol, nvar):
        nr += status[i] != _BASIC
    bc = np.empty(k, dtype=np.int64)
    rows = np.empty(nr, dtype=np.int64)
    col_pos = np.full(ncol, -1, dtype=np.int64)
    a = 0
    for j in range(ncol):
        if status[j] == _BASIC:
            bc[a] = j
            col_pos[j] = a
            a += 1
    b = 0
    for i in range(ncol, nvar):
        if status[i] != _BASIC:
            rows[b] = i - ncol
            b += 1
    return bc, rows, col_pos


@njit(cache=True, nogil=True)
def _point(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    c: np.ndarray,
    bounds: np.ndarray,
    status: np.ndarray,
    bc: np.ndarray,
    rows: np.ndarray,
    col_pos: np.ndarray,
    u: np.ndarray,
    g: np.ndarray,
    huge: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """The basis' point ``u`` (over ``[columns | rows]``) and reduced costs ``g = [c − Aᵀy | y]``,
    both written; returns ``(ok, lu, piv)`` (False: a singular block, or a value HiGHS reads as
    infinite, or a NaN)."""
    nrow, ncol = starts.size, c.size
    nvar = nrow + ncol
    k = bc.size
    lu = np.zeros((k, k))
    piv = np.empty(k, dtype=np.int32)
    for i in range(nvar):
        s = status[i]
        u[i] = bounds[i] if s == _LOWER else bounds[nvar + i] if s == _UPPER else 0.0
        if not -huge < u[i] < huge:
            return False, lu, piv
    zb = np.empty(k)
    for i in range(k):
        r = rows[i]
        end = starts[r + 1] if r + 1 < nrow else values.size
        s = 0.0
        for e in range(starts[r], end):
            j = index[e]
            s += values[e] * u[j]
            if col_pos[j] >= 0:
                lu[i, col_pos[j]] = values[e]
        zb[i] = u[ncol + r] - s
    if not lu_factor(lu, piv):
        return False, lu, piv
    lu_solve(lu, piv, zb)
    for i in range(k):
        if not -huge < zb[i] < huge:
            return False, lu, piv
        u[bc[i]] = zb[i]
    y = np.zeros(nrow)
    for i in range(k):
        zb[i] = c[bc[i]]
    lu_solve_transposed(lu, piv, zb)
    for i in range(k):
        if not -huge < zb[i] < huge:
            return False, lu, piv
        y[rows[i]] = zb[i]
    for j in range(ncol):
        g[j] = c[j]
    for r in range(nrow):
        end = starts[r + 1] if r + 1 < nrow else values.size
        s = 0.0
        yr = y[r]
        for e in range(starts[r], end):
            s += values[e] * u[index[e]]
            g[index[e]] -= values[e] * yr
        u[ncol + r] = s
        g[ncol + r] = yr
    for i in range(nvar):  # a cost HiGHS reads as infinite (or NaN) ends the pivots
        if not -huge < g[i] < huge:
            return False, lu, piv
    return True, lu, piv


@njit(cache=True, nogil=True)
def _btran_row(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    lu: np.ndarray,
    piv: np.ndarray,
    rows: np.ndarray,
    col_pos: np.ndarray,
    p: int,
    ncol: int,
    rho: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Row ``p`` of ``B⁻¹`` (``p`` a basic variable of ``[columns | rows]``) into ``rho`` (over
    the rows, zeroed first)."""
    nrow = starts.size
    k = rows.size
    w = np.zeros(k)
    rho[:] = 0.0
    if p < ncol:  # a basic column: e_pos of M⁻ᵀ on the nonbasic rows
        w[col_pos[p]] = 1.0
    else:  # a basic row r: M⁻ᵀ A[r, B_c]ᵀ on the nonbasic rows, −1 on r itself
        r = p - ncol
        end = starts[r + 1] if r + 1 < nrow else values.size
        for e in range(starts[r], end):
            q = col_pos[index[e]]
            if q >= 0:
                w[q] = values[e]
        rho[r] = -1.0
    lu_solve_transposed(lu, piv, w)
    for i in range(k):
        rho[rows[i]] = w[i]


@njit(cache=True, nogil=True)
def _lands_feasible(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    lu: np.ndarray,
    piv: np.ndarray,
    rows: np.ndarray,
    col_pos: np.ndarray,
    status: np.ndarray,
    u: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    p: int,
    q: int,
    target: float,
    ptol: float,
) -> bool:  # pragma: no cover - compiled
    """Whether the basis after ``p`` leaves (to ``target``) and ``q`` enters is primal
    feasible, by the primal update on the current factor (one solve): the point moves along
    the direction that keeps every other nonbasic variable on its bound."""
    nrow = starts.size
    ncol = col_pos.size
    k = rows.size
    v = np.zeros(k)
    dz = np.zeros(ncol)
    if q < ncol:  # a column enters: +1 on it, the basic columns keep the nonbasic rows
        dz[q] = 1.0
        for i in range(k):
            r = rows[i]
            end = starts[r + 1] if r + 1 < nrow else values.size
            for e in range(starts[r], end):
                if index[e] == q:
                    v[i] = -values[e]
    else:  # a nonbasic row enters: its activity +1, the other nonbasic rows kept
        for i in range(k):
            if rows[i] == q - ncol:
                v[i] = 1.0
    lu_solve(lu, piv, v)
    for j in range(ncol):
        if col_pos[j] >= 0:
            dz[j] = v[col_pos[j]]
    du = np.empty(ncol + nrow)
    du[:ncol] = dz
    for r in range(nrow):
        end = starts[r + 1] if r + 1 < nrow else values.size
        s = 0.0
        for e in range(starts[r], end):
            s += values[e] * dz[index[e]]
        du[ncol + r] = s
    if du[p] == 0.0:
        return False
    t = (target - u[p]) / du[p]
    for i in range(ncol + nrow):
        if (status[i] == _BASIC and i != p) or i == q:
            w = u[i] + t * du[i]
            if w < lb[i] - ptol or w > ub[i] + ptol:
                return False
    return True


@njit(cache=True, nogil=True)
def dual_pivots(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    c: np.ndarray,
    bounds: np.ndarray,
    status0: np.ndarray,
    ptol: float,
    dtol: float,
    huge: float,
    cap: int,
    harris: float,
    pivot_tol: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """Bounded dual simplex from the statuses ``status0`` (over ``[columns | rows]``, HiGHS's
    codes) of ``min cᵀz, lb ≤ [z | A z] ≤ ub`` (``bounds`` = ``[lb | ub | 0]``), at most ``cap``
    pivots, then :func:`check_basis` on the result: ``(code, status, pivots, u, y, lu, piv,
    open_sign, objective, sets)`` — ``code`` ``ACCEPTED`` when the check accepted the final
    basis (``u, y, lu, piv, open_sign, objective`` are then its, ``sets`` its index sets as
    :func:`_checked` has them), else why not.

    ``harris``: the ratio test's relaxation of the reduced costs' signs (below ``dtol``, so a
    pivot never leaves a sign the check refuses); ``pivot_tol``: the smallest ``|α|`` entering.
    """
    nrow, ncol = starts.size, c.size
    nvar = nrow + ncol
    status = status0.copy()
    u = np.empty(nvar)
    g = np.empty(nvar)
    rho = np.empty(nrow)
    alpha = np.empty(nvar)
    lb, ub = bounds[:nvar], bounds[nvar : 2 * nvar]
    code = CAPPED
    pivots = 0
    checked = True  # the current basis was checked (the start: by the caller)
    for it in range(cap + 1):
        bc, rows, col_pos = _split(status, ncol)
        if bc.size != rows.size or bc.size == 0:
            code = SINGULAR
            break
        ok, lu, piv = _point(starts, index, values, c, bounds, status, bc, rows, col_pos, u, g,
                             huge)  # fmt: skip
        if not ok:
            code = SINGULAR
            break
        if it == 0:  # the start must be dual feasible (HiGHS's signs and tolerance)
            feasible = True
            for i in range(nvar):
                s = status[i]
                if s == _BASIC or lb[i] == ub[i]:
                    continue
                if (s == _LOWER and g[i] < -dtol) or (s == _UPPER and g[i] > dtol) \
                        or (s == _ZERO and abs(g[i]) > dtol):  # fmt: skip
                    feasible = False
                    break
            if not feasible:
                code = DUAL_INFEASIBLE
                break
        # Pricing: the largest infeasibility among the basic variables.
        best, p = 0.0, -1
        for i in range(nvar):
            if status[i] != _BASIC:
                continue
            out = max(lb[i] - u[i], u[i] - ub[i])
            if out > ptol:
                score = out
                if score > best:
                    best, p = score, i
        if p < 0:  # primal feasible: the check decides (the start's was the caller's)
            if it > 0 and not checked:
                done, sets = _checked(starts, index, values, c, bounds, status, ptol, dtol, huge)
                if done[0]:
                    return (ACCEPTED, status, pivots, *done[1:], sets)
            code = REJECTED
            break
        if it == cap:
            break
        _btran_row(starts, index, values, lu, piv, rows, col_pos, p, ncol, rho)
        up = u[p] > ub[p]  # leaves to its upper bound (d_p ≤ 0), else to its lower
        # α_j = ρᵀ a_j over [A | −I], signed so that every candidate's step t ≥ 0.
        for j in range(ncol):
            alpha[j] = 0.0
        for r in range(nrow):
            pr = rho[r]
            alpha[ncol + r] = -pr if up else pr
            if pr != 0.0:
                if not up:
                    pr = -pr
                end = starts[r + 1] if r + 1 < nrow else values.size
                for e in range(starts[r], end):
                    alpha[index[e]] += pr * values[e]
        # Harris pass 1: the largest step keeping every sign to within the relaxation.
        tmax = np.inf
        for j in range(nvar):
            s = status[j]
            if s == _BASIC or (lb[j] == ub[j] and s != _ZERO):
                continue
            a = alpha[j]
            if a > pivot_tol and s != _UPPER:
                tmax = min(tmax, (g[j] + harris) / a)
            elif a < -pivot_tol and s != _LOWER:
                tmax = min(tmax, (g[j] - harris) / a)
        if tmax == np.inf:
            code = NO_ENTERING  # dual unbounded: the LP is primal infeasible, HiGHS says so
            break
        # Pass 2: among the ratios within it, the largest pivot.
        q, big = -1, 0.0
        for j in range(nvar):
            s = status[j]
            if s == _BASIC or (lb[j] == ub[j] and s != _ZERO):
                continue
            a = alpha[j]
            enters = (a > pivot_tol and s != _UPPER) or (a < -pivot_tol and s != _LOWER)
            if enters and g[j] / a <= tmax and abs(a) > big:
                q, big = j, abs(a)
        if q < 0:
            code = NO_ENTERING
            break
        checked = _lands_feasible(starts, index, values, lu, piv, rows, col_pos, status, u, lb,
                                  ub, p, q, ub[p] if up else lb[p], ptol)  # fmt: skip
        status[p] = _UPPER if up else _LOWER
        status[q] = _BASIC
        pivots += 1
        if not checked:
            continue  # more pivots to come: the next point first
        # Primal feasible after this pivot (by the update): likely optimal, so the check first
        # (it factors the new basis itself); the next pricing only if it refuses.
        done, sets = _checked(starts, index, values, c, bounds, status, ptol, dtol, huge)
        if done[0]:
            return (ACCEPTED, status, pivots, *done[1:], sets)
    i0, f0 = np.empty(0, dtype=np.int64), np.empty(0)
    return (code, status, pivots, u, np.zeros(nrow), np.zeros((0, 0)), np.empty(0, np.int32),
            np.empty(nvar), 0.0, (i0, i0, i0, i0, f0, i0))  # fmt: skip


@njit(cache=True, nogil=True)
def status_sets(status: np.ndarray, ncol: int):  # type: ignore[no-untyped-def]  # pragma: no cover
    """The index sets ``KeptBasis`` makes of the statuses ``status`` over ``[columns | rows]``,
    in :meth:`KeptBasis.check_arrays`' order: ``(src, rows, bc, col_pos, sign, free)``."""
    nvar = status.size
    bc, rows, col_pos = _split(status, ncol)
    src = np.empty(nvar, dtype=np.int64)
    sign = np.empty(nvar)
    nfree = 0
    for i in range(nvar):
        s = status[i]
        src[i] = i if s == _LOWER else nvar + i if s == _UPPER else 2 * nvar
        sign[i] = 1.0 if s == _LOWER else -1.0 if s == _UPPER else 0.0
        nfree += s == _ZERO
    free = np.empty(nfree, dtype=np.int64)
    nfree = 0
    for i in range(nvar):
        if status[i] == _ZERO:
            free[nfree] = i
            nfree += 1
    return src, rows, bc, col_pos, sign, free


@njit(cache=True, nogil=True)
def _checked(
    starts: np.ndarray,
    index: np.ndarray,
    values: np.ndarray,
    c: np.ndarray,
    bounds: np.ndarray,
    status: np.ndarray,
    ptol: float,
    dtol: float,
    huge: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`check_basis` of the basis ``status``: ``((ok, u, y, lu, piv, open_sign,
    objective), sets)``, ``sets`` = ``(src, rows, bc, col_pos, sign, free)`` its index sets as
    ``KeptBasis`` makes them (and :meth:`KeptBasis.check_arrays` orders them)."""
    src, rows, bc, col_pos, sign, free = status_sets(status, c.size)
    done = check_basis(starts, index, values, c, bounds, src, rows, bc, col_pos, sign, free, ptol,
                       dtol, huge, KEPT_BASIS_RESIDUAL_REL)  # fmt: skip
    return done, (src, rows, bc, col_pos, sign, free)


def warm_up() -> None:
    """Call the kernel once on a tiny LP (loads it from the cache, or compiles it)."""
    starts, index = np.zeros(1, dtype=np.int32), np.array([0, 1], dtype=np.int32)
    values, c = np.ones(2), np.array([1.0, 2.0])
    bounds = np.array([0.0, 0.0, 1.5, 1.0, 1.0, 2.0, 0.0])  # [lb | ub | 0], vars [x0 x1 r]
    status = np.array([_BASIC, _LOWER, _LOWER], dtype=np.int8)  # x0 = 1.5 > 1: one pivot
    out = dual_pivots(starts, index, values, c, bounds, status, 1e-9, 1e-9, 1e20, 2, 5e-10, 1e-9)
    assert out[0] == ACCEPTED and out[2] == 1, out[:3]


# The kept basis' kernels import this module at their end: imported last, either way round.
from taskstack.hlp.kernels._lp import (  # noqa: E402
    check_basis,
    lu_factor,
    lu_solve,
    lu_solve_transposed,
)
