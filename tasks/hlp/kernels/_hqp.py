"""The kernels (numba) of hqp on DAQP: its plan refreshed, its hierarchy filled, an answer judged.

:func:`hqp_scaled_fill` is ``LexLeastSquares._hierarchy`` with ``HierarchyLayout.fill`` for
a kept layout: each level's scale ``1/ν_k``, the rows' scaled norms, the test that the short
rows are the layout's, then :func:`hqp_fill`'s products in numpy's order — DAQP gets the numpy
path's arrays bit for bit. :func:`hqp_point` is ``ElasticLP.hard_violation_at`` and the
gradient test that opens ``hqp_check.kkt_holds``, on DAQP's answer; its sums run in a loop,
not in BLAS's order (``KERNEL_MATCH_RELATIVE``), and only a passing test is taken as its
verdict (a failing one goes to the numpy check). :func:`hqp_answer` adds what the result
reports (each level's violation, ``½xᵀQx``) in the same loops as ``_rows.report_values``.
The plan's refresh: :mod:`._hqp_refresh`; the level check's multipliers: :mod:`._hqp_check`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# What hqp_scaled_fill returns.
FILLED = 0  # the step's hierarchy is written
GENERAL = 1  # a row without direction: the general build (nothing written)
RESHAPE = 2  # the short rows are not the layout's: shape the layout anew (nothing written)


@njit(cache=True, nogil=True)
def hqp_fill(
    As: np.ndarray,
    lbs: np.ndarray,
    ubs: np.ndarray,
    inv: np.ndarray,
    rel: np.ndarray,
    D: np.ndarray,
    d_norms: np.ndarray,
    hard_A: np.ndarray,
    hard_lb: np.ndarray,
    hard_ub: np.ndarray,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    M: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    sense: np.ndarray,
    idx: np.ndarray,
    rh: np.ndarray,
    n_hard: int,
    first: int,
    eq_sense: int,
) -> None:  # pragma: no cover - compiled
    """``HierarchyLayout.fill``: the step's numbers into DAQP's hierarchy arrays (``M``, bounds,
    sense), the same products in the same order (bit for bit); ``D`` the damping rows
    (none: zero rows)."""
    m_t, n = As.shape
    nh = hard_A.shape[0]
    ncol = M.shape[1]
    for i in range(nh):
        for j in range(n):
            M[i, j] = hard_A[i, j]
    for i in range(m_t):
        for j in range(n):
            M[n_hard + i, j] = As[i, j] * inv[i]
        t = rel[i] * rel[i]
        M[n_hard + i, ncol - 1] = np.sqrt(max(1.0 - t, 0.0))
    last = inv[m_t - 1]
    for i in range(D.shape[0]):
        for j in range(n):
            M[n_hard + m_t + i, j] = D[i, j] * last
        r = d_norms[i] * last
        M[n_hard + m_t + i, ncol - 1] = np.sqrt(max(1.0 - r * r, 0.0))
    for j in range(n):
        lower[j], upper[j] = x_lb[j], x_ub[j]
    for i in range(nh):
        lower[ncol + i], upper[ncol + i] = hard_lb[i], hard_ub[i]
    s0 = ncol + n_hard
    for i in range(m_t):
        lower[s0 + i] = lbs[i] * inv[i]
        upper[s0 + i] = ubs[i] * inv[i]
    for e in range(idx.size):  # short rows: the scaled row moves to the hard part
        i, h = idx[e], rh[e]
        for j in range(n):
            M[h, j] = M[n_hard + i, j]
            M[n_hard + i, j] = 0.0
        M[n_hard + i, ncol - 1] = 0.0
        lower[ncol + h], upper[ncol + h] = lower[s0 + i], upper[s0 + i]
        lower[s0 + i] = upper[s0 + i] = 0.0
    for k in range(first):
        sense[k] = eq_sense if lower[k] == upper[k] else 0


@njit(cache=True, nogil=True)
def hqp_scaled_fill(
    norms: np.ndarray,
    As: np.ndarray,
    lbs: np.ndarray,
    ubs: np.ndarray,
    starts: np.ndarray,
    zero_norm: float,
    pad: float,
    inv: np.ndarray,
    rel: np.ndarray,
    D: np.ndarray,
    d_norms: np.ndarray,
    hard_A: np.ndarray,
    hard_lb: np.ndarray,
    hard_ub: np.ndarray,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    M: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    sense: np.ndarray,
    idx: np.ndarray,
    rh: np.ndarray,
    n_hard: int,
    first: int,
    eq_sense: int,
) -> int:  # pragma: no cover - compiled
    """``LexLeastSquares._hierarchy`` on a kept layout whose short rows are ``idx``: the
    levels' scales into ``inv`` (per row) and the scaled norms into ``rel`` (numpy's
    products), then :func:`hqp_fill`. Returns :data:`FILLED`, :data:`GENERAL` (a norm under
    ``zero_norm``) or :data:`RESHAPE` (the rows under ``pad`` are not ``idx``)."""
    m_t = norms.size
    for i in range(m_t):
        if norms[i] < zero_norm:
            return GENERAL
    nlev = starts.size
    for k in range(nlev):
        s = starts[k]
        e = starts[k + 1] if k + 1 < nlev else m_t
        nu = norms[s]
        for i in range(s + 1, e):  # np.maximum: a NaN stays
            v = norms[i]
            if v > nu or v != v:
                nu = v
        scale = 1.0 / nu
        for i in range(s, e):
            inv[i] = scale
            rel[i] = norms[i] * scale
    count = 0
    for i in range(m_t):
        if rel[i] < pad:
            if count >= idx.size or idx[count] != i:
                return RESHAPE
            count += 1
    if count != idx.size:
        return RESHAPE
    hqp_fill(As, lbs, ubs, inv, rel, D, d_norms, hard_A, hard_lb, hard_ub, x_lb, x_ub, M,
             lower, upper, sense, idx, rh, n_hard, first, eq_sense)  # fmt: skip
    return FILLED


@njit(cache=True, nogil=True)
def hqp_point(
    z: np.ndarray,
    norms: np.ndarray,
    n: int,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    hard_A: np.ndarray,
    row_lb: np.ndarray,
    row_ub: np.ndarray,
    A: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    starts: np.ndarray,
    m: int,
    floor_tol: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``(hard violation, gradients under the floor)`` at ``x = z[:n]``:
    ``ElasticLP.hard_violation_at`` and ``kkt_holds``'s first test over the levels starting
    at ``starts`` within the first ``m`` soft rows (``g_k = A_kᵀv_k``, ``‖g_k‖ ≤ floor_tol ·
    (1 + ‖x‖∞) · Σ_k ‖a‖²``)."""
    worst = -np.inf
    big = 0.0
    for j in range(n):
        w = max(x_lb[j] - z[j], z[j] - x_ub[j])
        if w > worst or w != w:
            worst = w
        a = abs(z[j])
        if a > big or a != a:
            big = a
    nh, nc = hard_A.shape
    for i in range(nh):
        s = 0.0
        for j in range(nc):
            s += hard_A[i, j] * z[j]
        w = max(row_lb[i] - s, s - row_ub[i])
        if w > worst or w != w:
            worst = w
    hard = worst if worst != worst else max(worst, 0.0)
    sx = 1.0 + big
    g = np.empty(n)
    nlev = starts.size
    for k in range(nlev):
        s0 = starts[k]
        e = starts[k + 1] if k + 1 < nlev else m
        g[:] = 0.0
        nn = 0.0
        for i in range(s0, e):
            ax = 0.0
            for j in range(n):
                ax += A[i, j] * z[j]
            v = ax - min(max(ax, lb[i]), ub[i])
            if v != 0.0:
                for j in range(n):
                    g[j] += v * A[i, j]
            nn += norms[i] * norms[i]
        g2 = 0.0
        for j in range(n):
            g2 += g[j] * g[j]
        floor = (floor_tol * sx) * nn
        if not g2 <= floor * floor:
            return hard, False
    return hard, True


@njit(cache=True, nogil=True)
def hqp_answer(
    z: np.ndarray,
    norms: np.ndarray,
    n: int,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    hard_A: np.ndarray,
    row_lb: np.ndarray,
    row_ub: np.ndarray,
    A: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    starts: np.ndarray,
    m: int,
    floor_tol: float,
    lid: np.ndarray,
    out: np.ndarray,
    l1: bool,
    Q: np.ndarray,
    zero_norm: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:func:`hqp_point`, and what the result reports at ``x = z[:n]`` written into ``out``:
    each level's ℓ1 violation (``lid``: each soft row's level; ``l1``: the last entry
    ``‖x‖₁``) and, when ``Q`` has rows, ``½xᵀQx`` last. Returns ``(hard, flat, reported)``;
    nothing reported (``out`` partly written) where x is not finite or a soft row has no
    direction (numpy's report adds those rows' constant)."""
    hard, flat = hqp_point(z, norms, n, x_lb, x_ub, hard_A, row_lb, row_ub, A, lb, ub, starts, m,
                           floor_tol)  # fmt: skip
    for j in range(n):
        if not np.isfinite(z[j]):
            return hard, flat, False
    for i in range(norms.size):
        if not norms[i] >= zero_norm:
            return hard, flat, False
    nq = Q.shape[0]
    p = out.size - (1 if nq else 0)
    out[:] = 0.0
    mt, nc = A.shape
    for i in range(mt):  # (_rows.report_values's sums)
        s = 0.0
        for j in range(nc):
            s += A[i, j] * z[j]
        out[lid[i]] += max(lb[i] - s, 0.0) + max(s - ub[i], 0.0)
    if l1:
        s = 0.0
        for j in range(n):
            s += abs(z[j])
        out[p - 1] = s
    if nq:
        s = 0.0
        for i in range(nq):
            t = 0.0
            for j in range(nq):
                t += Q[i, j] * z[j]
            s += z[i] * t
        out[p] = 0.5 * s
    return hard, flat, True


def warm_up() -> None:
    """Call each kernel once with the layouts hqp passes (loads them, or compiles them)."""
    A, x = np.ones((1, 2)), np.zeros(2)
    f1, f0 = np.ones(1), np.zeros(0)
    i0, i1 = np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64)
    M = np.zeros((1, 3))
    lower, upper, sense = np.zeros(4), np.zeros(4), np.zeros(4, dtype=np.intc)
    args = (A, f1, f1, f1, f1, A[:0], f0, A[:0], f0, f0, x, x, M, lower, upper, sense, i0, i0,
            0, 4, 5)  # fmt: skip
    hqp_fill(*args)
    hqp_scaled_fill(f1, A, f1, f1, i1, 1e-12, 0.1, f1.copy(), f1.copy(), *args[5:])
    hqp_point(x, f1, 2, x, x, A[:0], f0, f0, A, f1, f1, i1, 1, 1e-11)
    hqp_answer(x, f1, 2, x, x, A[:0], f0, f0, A, f1, f1, i1, 1, 1e-11, i1, np.zeros(2), False,
               np.eye(2), 1e-12)  # fmt: skip
    from taskstack.hlp.kernels import _hqp_refresh  # (it needs _wlp, which needs _lp: loaded)

    _hqp_refresh.warm_up()
    from taskstack.hlp.kernels import _hqp_check

    _hqp_check.warm_up()
