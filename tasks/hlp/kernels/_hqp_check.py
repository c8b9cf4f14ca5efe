"""The kernel (numba) of hqp's level check where a gradient is not under its floor.

:func:`hqp_stationary` is ``hqp_check.kkt_holds`` shown by explicit multipliers: the
constraints active at x (box, hard rows, higher levels' rows, as the numpy check takes them)
and, per level, a ``λ`` with the signs they allow (Lawson–Hanson's active set,
:func:`_signed_lsq`) whose residual ``‖g + Mᵀλ‖`` is within the numpy check's slack. Only a
``λ`` checked as such is a verdict; anything else goes to the numpy check, so this check
verifies nothing that one does not. On the mink stacks with a limit active or a target out
of reach the numpy check's bounded least squares (scipy's) cost ~100 µs a level.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def hqp_stationary(
    x: np.ndarray,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    hard_A: np.ndarray,
    row_lb: np.ndarray,
    row_ub: np.ndarray,
    A: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    norms: np.ndarray,
    starts: np.ndarray,
    m: int,
    floor_tol: float,
    active_tol: float,
    rank_tol: float,
    stationarity: float,
    pivot: float,
) -> bool:  # pragma: no cover - compiled
    """``hqp_check.kkt_holds`` on the first ``m`` soft rows (levels at ``starts``), shown by
    explicit multipliers: True when every level's gradient is under its floor or balanced by a
    ``λ`` over the constraints active above it with the right signs (``‖g + Mᵀλ‖`` within the
    numpy check's slack); False means only "not shown here" (the numpy check then decides).
    The ``λ`` of a level comes from :func:`_signed_lsq` (Lawson–Hanson with the free rows
    always in its set): the numpy check's minimum-norm ``λ`` of dependent active rows mostly
    has wrong signs, and its bounded least squares (scipy's) costs ~100 µs a level."""
    n = x.size
    nh = hard_A.shape[0]
    big = 0.0
    for j in range(n):
        big = max(big, abs(x[j]))
    sx = 1.0 + big
    tol = active_tol * sx
    nlev = starts.size
    ax = np.empty(m)
    v = np.empty(m)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        ax[i] = s
        v[i] = s - min(max(s, lb[i]), ub[i])
    # the active constraints in priority order (box, hard rows, soft rows), unit rows
    total = n + nh + m
    rows = np.zeros((total, n))
    kind = np.zeros(total, dtype=np.int64)  # 0 inactive, 1 free, 2 at an upper, 3 at a lower
    for j in range(n):
        lo, hi = abs(x[j] - x_lb[j]) <= tol, abs(x[j] - x_ub[j]) <= tol
        rows[j, j] = 1.0
        kind[j] = _kind(lo, hi, x_lb[j] == x_ub[j])
    for i in range(nh):
        s = 0.0
        for j in range(n):
            s += hard_A[i, j] * x[j]
            rows[n + i, j] = hard_A[i, j]
        lo, hi = abs(s - row_lb[i]) <= tol, abs(s - row_ub[i]) <= tol
        kind[n + i] = _kind(lo, hi, row_lb[i] == row_ub[i])
    for k in range(nlev):
        s0 = starts[k]
        e = starts[k + 1] if k + 1 < nlev else m
        level_max = 0.0
        for i in range(s0, e):
            level_max = max(level_max, norms[i])
        for i in range(s0, e):
            if not norms[i] > rank_tol * level_max:
                continue  # numerically zero at its level: binds nothing
            inv = 1.0 / norms[i]
            kept = abs(v[i]) * inv > tol
            lo = not kept and abs(ax[i] * inv - lb[i] * inv) <= tol
            hi = not kept and abs(ax[i] * inv - ub[i] * inv) <= tol
            kind[n + nh + i] = _kind(lo, hi, kept or lb[i] == ub[i])
            for j in range(n):
                rows[n + nh + i, j] = A[i, j] * inv
    g = np.empty(n)
    for k in range(nlev):
        s0 = starts[k]
        e = starts[k + 1] if k + 1 < nlev else m
        g[:] = 0.0
        nn = 0.0
        for i in range(s0, e):
            if v[i] != 0.0:
                for j in range(n):
                    g[j] += v[i] * A[i, j]
            nn += norms[i] * norms[i]
        g2 = 0.0
        for j in range(n):
            g2 += g[j] * g[j]
        floor = (floor_tol * sx) * nn
        if g2 <= floor * floor:
            continue
        slack = stationarity * np.sqrt(g2) + floor
        above = np.flatnonzero(kind[: n + nh + s0] > 0)  # active rows above level k
        if above.size == 0 or not _signed_lsq(rows[above], kind[above], g, slack, pivot):
            return False
    return True


@njit(cache=True, nogil=True)
def _kind(lo: bool, hi: bool, fixed: bool) -> int:  # pragma: no cover - compiled
    """An active constraint's multiplier: 1 free (fixed, or at both bounds), 2 ``λ ≥ 0`` (at
    its upper bound), 3 ``λ ≤ 0`` (at its lower), 0 inactive."""
    if fixed or (lo and hi):
        return 1
    if hi:
        return 2
    if lo:
        return 3
    return 0


@njit(cache=True, nogil=True)
def _signed_lsq(
    M: np.ndarray, kind: np.ndarray, g: np.ndarray, slack: float, pivot: float
) -> bool:  # pragma: no cover - compiled
    """Whether some ``λ`` (free where ``kind`` is 1, ``≥ 0`` at 2, ``≤ 0`` at 3) has
    ``‖g + Mᵀλ‖ ≤ slack``: Lawson–Hanson's active set over ``μ = ±λ`` (the signed rows
    flipped to ``μ ≥ 0``), the free rows always in its set, stopped as soon as the residual
    is within ``slack``. The verdict is taken only from a ``λ`` that is checked as such
    (signs exact, residual recomputed); an iteration cap or a stall answers False."""
    c, n = M.shape
    B = np.empty((n, c))  # column i: ±row i
    sign = np.ones(c)
    for i in range(c):
        if kind[i] == 3:
            sign[i] = -1.0
        for j in range(n):
            B[j, i] = sign[i] * M[i, j]
    t = -g
    for j in range(n):  # (LAPACK raises on non-finite entries: no verdict instead)
        if not np.isfinite(t[j]):
            return False
        for i in range(c):
            if not np.isfinite(B[j, i]):
                return False
    G = B.T @ B  # (the normal equations of every subset: sub-blocks of one Gram matrix)
    y = B.T @ t
    mu = np.zeros(c)
    inset = kind == 1
    r = np.empty(n)
    for _ in range(3 * c + 10):
        if inset.any():
            idx = np.flatnonzero(inset)
            s = _normal_lsq(G, y, idx, pivot)
            if s.size == 0:  # dependent columns: the SVD's minimum-norm solution
                Bp = np.ascontiguousarray(B[:, idx])
                s = np.linalg.lstsq(Bp, t, rcond=1e-15 * max(n, c))[0]  # (numpy's default)
            # keep the signed μ positive: step back to the first one reaching 0
            alpha = 1.0
            hit = -1
            for q in range(idx.size):
                i = idx[q]
                if kind[i] != 1 and s[q] <= 0.0:
                    d = mu[i] - s[q]
                    a = mu[i] / d if d > 0.0 else 0.0  # (μ = s = 0: no step, drop it)
                    if a < alpha:
                        alpha, hit = a, i
            for q in range(idx.size):
                i = idx[q]
                mu[i] += alpha * (s[q] - mu[i])
            if hit >= 0:
                for i in range(c):
                    if inset[i] and kind[i] != 1 and mu[i] <= 0.0:
                        mu[i] = 0.0
                        inset[i] = False
                continue
        r2 = 0.0
        for q in range(n):
            s_q = t[q]
            for i in range(c):
                s_q -= B[q, i] * mu[i]
            r[q] = s_q
            r2 += s_q * s_q
        if np.sqrt(r2) <= slack:
            return _certified(M, kind, sign * mu, g, slack)
        best, j = 0.0, -1
        for i in range(c):
            if not inset[i] and kind[i] != 1:
                w = 0.0
                for q in range(n):
                    w += B[q, i] * r[q]
                if w > best:
                    best, j = w, i
        if j < 0:
            return False  # optimal over the signs and still above the slack
        inset[j] = True
    return False


@njit(cache=True, nogil=True)
def _normal_lsq(
    G: np.ndarray, y: np.ndarray, idx: np.ndarray, pivot: float
) -> np.ndarray:  # pragma: no cover - compiled
    """``argmin ‖B_I s − t‖`` (``I = idx``; ``G = BᵀB``, ``y = Bᵀt``) by a Cholesky factor of
    ``G_II`` (a microsecond at these sizes, LAPACK's SVD of ``B_I`` ~20 µs); empty where a
    pivot falls under ``pivot`` × the largest diagonal (dependent columns). Its accuracy
    only steers the search: a verdict is recomputed."""
    p = idx.size
    top = 0.0
    for i in range(p):
        top = max(top, G[idx[i], idx[i]])
    L = np.zeros((p, p))
    for i in range(p):
        for j in range(i + 1):
            s = G[idx[i], idx[j]]
            for q in range(j):
                s -= L[i, q] * L[j, q]
            if i == j:
                if not s > pivot * top:
                    return np.empty(0)
                L[i, i] = np.sqrt(s)
            else:
                L[i, j] = s / L[j, j]
    w = np.empty(p)
    for i in range(p):
        s = y[idx[i]]
        for q in range(i):
            s -= L[i, q] * w[q]
        w[i] = s / L[i, i]
    out = np.empty(p)
    for i in range(p - 1, -1, -1):
        s = w[i]
        for q in range(i + 1, p):
            s -= L[q, i] * out[q]
        out[i] = s / L[i, i]
    return out


@njit(cache=True, nogil=True)
def _certified(M: np.ndarray, kind: np.ndarray, lam: np.ndarray, g: np.ndarray,
               slack: float) -> bool:  # fmt: skip  # pragma: no cover - compiled
    """``λ``'s signs and ``‖g + Mᵀλ‖ ≤ slack``, recomputed."""
    c, n = M.shape
    for i in range(c):
        if (kind[i] == 2 and lam[i] < 0.0) or (kind[i] == 3 and lam[i] > 0.0):
            return False
    r2 = 0.0
    for j in range(n):
        s = g[j]
        for i in range(c):
            s += M[i, j] * lam[i]
        r2 += s * s
    return np.sqrt(r2) <= slack


def warm_up() -> None:
    """Call the kernel once with the layouts hqp passes (loads it, or compiles it)."""
    A, x = np.ones((1, 2)), np.zeros(2)
    f1, f0 = np.ones(1), np.zeros(0)
    i1 = np.zeros(1, dtype=np.int64)
    hqp_stationary(x, x, x, A[:0], f0, f0, A, f1, f1, f1, i1, 1, 1e-11, 1e-8, 1e-10, 1e-9, 1e-12)
