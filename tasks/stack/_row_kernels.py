"""The stack's row and bound kernels (numba): imported through :mod:`taskstack.stack.kernels`."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_INF = math.inf


@njit(cache=True)
def jacobian_rows(J, jrows, nv, target, A, lb, ub):  # type: ignore[no-untyped-def]
    """``A = [J[jrows] 0]``, ``lb = ub = target`` (a world-axes frame velocity task)."""
    m, n = A.shape
    for i in range(m):
        r = jrows[i]
        for j in range(nv):
            A[i, j] = J[r, j]
        for j in range(nv, n):
            A[i, j] = 0.0
        lb[i] = target[i]
        ub[i] = target[i]


@njit(cache=True)
def path_rows(J, p, start, direction, s, gain, col, nv, A, lb, ub):  # type: ignore[no-untyped-def]
    """``A = [J_lin 0]``, ``−(B − A)`` in column ``col``; ``lb = ub = −K·(p − A − s·(B − A))``."""
    n = A.shape[1]
    for i in range(3):
        for j in range(nv):
            A[i, j] = J[i, j]
        for j in range(nv, n):
            A[i, j] = 0.0
        A[i, col] = -direction[i]
        e = (p[i] - start[i]) - s * direction[i]
        lb[i] = e * -gain
        ub[i] = lb[i]


@njit(cache=True)
def collision_row(pa, pb, Ja, Jb, fallback, zero_distance, d_min, gain, nv, A, lb, ub):  # type: ignore[no-untyped-def]
    """``−nᵀ(J_a − J_b)·q̇ ≤ −K·(d_min − ‖p_a − p_b‖)``, ``n`` the unit normal b → a
    (``fallback`` below ``zero_distance``); returns the distance [m]."""
    d0, d1, d2 = pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]
    dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if dist < zero_distance:
        n0, n1, n2 = fallback[0], fallback[1], fallback[2]
    else:
        n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
    n = A.shape[1]
    for j in range(nv):
        A[0, j] = (n0 * Jb[0, j] + n1 * Jb[1, j] + n2 * Jb[2, j]) - (
            n0 * Ja[0, j] + n1 * Ja[1, j] + n2 * Ja[2, j]
        )
    for j in range(nv, n):
        A[0, j] = 0.0
    lb[0] = -_INF
    ub[0] = -gain * (d_min - dist)
    return dist


@njit(cache=True)
def symmetric_bounds(center, index, width, scale, lo, hi):  # type: ignore[no-untyped-def]
    """``lo = c − w·scale``, ``hi = c + w·scale`` with ``c = center[index]``."""
    for i in range(lo.size):
        c = center[index[i]]
        w = width[i] * scale
        lo[i] = c - w
        hi[i] = c + w


@njit(cache=True)
def position_bounds(q, iq2, limit2, side2, k0, k1, k2, brake, inv_ts, lo, hi):  # type: ignore[no-untyped-def]
    """One-step joint position limits as bounds on q̇ [rad/s] (``JointPositionLimitTask``):
    ``d = side·(limit − q)``, with braking ``min(d, √(k0 + k1·max(d, 0)) − k2)``, ``× 1/Ts``;
    the first half of ``d`` is the upper side, the second the lower."""
    m = lo.size
    for i in range(2 * m):
        d = (limit2[i] - q[iq2[i]]) * side2[i]
        if brake:
            stop = math.sqrt(k0[i] + k1[i] * max(d, 0.0)) - k2[i]
            if stop < d or stop != stop:
                d = stop
        r = d * inv_ts
        if i < m:
            hi[i] = r
        else:
            lo[i - m] = -r


@njit(cache=True)
def box_of_entries(cols, b_lo, b_hi, lo, hi):  # type: ignore[no-untyped-def]
    """``lo``/``hi`` of every column: the largest lower and the smallest upper entry on it
    (±inf where none), NaN kept as ``np.maximum.at``/``np.minimum.at`` keep it."""
    for j in range(lo.size):
        lo[j] = -_INF
        hi[j] = _INF
    for p in range(cols.size):
        c = cols[p]
        a, x = b_lo[p], lo[c]
        if a != a or (x == x and a > x):
            lo[c] = a
        b, y = b_hi[p], hi[c]
        if b != b or (y == y and b < y):
            hi[c] = b


# Columns of the fused program's tables (built by :mod:`taskstack.stack.fused`).
# Bound entries: int (kind, index, brake), float (a0 … a9); soft tasks: int (kind, first row,
# rows, frame a, frame b, column, Jacobian rows ×3), float (12 parameters, per kind).
BOUND_SYMMETRIC, BOUND_POSITION, BOUND_PROGRESS = 0, 1, 2
SOFT_JACOBIAN, SOFT_PATH, SOFT_COLLISION, SOFT_RATE = 0, 1, 2, 3


@njit(cache=True)
def _frame(k, a0, a1, a2, a3):  # type: ignore[no-untyped-def]
    """Frame slot ``k`` of four (arrays passed one by one: a tuple costs a slow typing)."""
    if k == 0:
        return a0
    if k == 1:
        return a1
    if k == 2:
        return a2
    return a3


@njit(cache=True)
def frame_jacobians(Jd, support, p0, p1, p2, p3, out):  # type: ignore[no-untyped-def]
    """``out[k]``: the 6×nv LOCAL_WORLD_ALIGNED Jacobian of frame slot ``k`` (origin ``p_k``)
    from the joint Jacobians ``Jd``, as Pinocchio's ``getFrameJacobian`` writes it: on the
    frame's support columns ``v − p × ω`` over ``ω``, zero elsewhere; only the frames
    ``support`` has a row for (a stack without frames keeps one unused slot in ``out``)."""
    for k in range(support.shape[0]):
        p = _frame(k, p0, p1, p2, p3)
        for c in range(out.shape[2]):
            if support[k, c]:
                w0, w1, w2 = Jd[3, c], Jd[4, c], Jd[5, c]
                out[k, 0, c] = Jd[0, c] - (p[1] * w2 - p[2] * w1)
                out[k, 1, c] = Jd[1, c] - (p[2] * w0 - p[0] * w2)
                out[k, 2, c] = Jd[2, c] - (p[0] * w1 - p[1] * w0)
                out[k, 3, c], out[k, 4, c], out[k, 5, c] = w0, w1, w2
            else:
                for r in range(6):
                    out[k, r, c] = 0.0


@njit(cache=True)
def _travel(d, brake, k0, k1, k2, inv_ts):  # type: ignore[no-untyped-def]
    """One side of :func:`position_bounds`: ``d`` braked, ``× 1/Ts``."""
    if brake:
        stop = math.sqrt(k0 + k1 * max(d, 0.0)) - k2
        if stop < d or stop != stop:
            d = stop
    return d * inv_ts


@njit(cache=True)
def stack_fill(q, qdot_prev, s, t, ts, nv, bi, bf, cols, b_lo, b_hi, lo, hi, si, sf,
               A, lb, ub, own, Jd, support, Jf, p0, p1, p2, p3):  # type: ignore[no-untyped-def]  # fmt: skip
    """Every bound entry (``bi``/``bf``) into ``b_lo``/``b_hi`` and the box, then every soft
    task of the program (``si``/``sf``) into its rows: the per-task kernels above, in order.
    ``own``: the frames' Jacobians ``Jf`` made here from the joint Jacobians ``Jd``, else
    as the caller wrote them."""
    if own:
        frame_jacobians(Jd, support, p0, p1, p2, p3, Jf)
    for p in range(bi.shape[0]):
        kind, k = bi[p, 0], bi[p, 1]
        if kind == BOUND_SYMMETRIC:
            c = 0.0 if k < 0 else qdot_prev[k]
            w = bf[p, 0] * bf[p, 1]
            b_lo[p] = c - w
            b_hi[p] = c + w
        elif kind == BOUND_POSITION:
            brake, qk, inv_ts = bi[p, 2] != 0, q[k], bf[p, 8]
            b_hi[p] = _travel((bf[p, 0] - qk) * 1.0, brake, bf[p, 1], bf[p, 2], bf[p, 3], inv_ts)
            b_lo[p] = -_travel((bf[p, 4] - qk) * -1.0, brake, bf[p, 5], bf[p, 6], bf[p, 7],
                               inv_ts)  # fmt: skip
        else:
            sk = s[k]
            b_lo[p] = (bf[p, 0] - sk) / ts
            b_hi[p] = (bf[p, 1] - sk) / ts
    box_of_entries(cols, b_lo, b_hi, lo, hi)
    for i in range(si.shape[0]):
        kind, r0, m, col = si[i, 0], si[i, 1], si[i, 2], si[i, 5]
        Ai, lbi, ubi, f = A[r0 : r0 + m], lb[r0 : r0 + m], ub[r0 : r0 + m], sf[i]
        if kind == SOFT_JACOBIAN:
            jacobian_rows(Jf[si[i, 3]], si[i, 6 : 6 + m], nv, f[0:m], Ai, lbi, ubi)
        elif kind == SOFT_PATH:
            pa = _frame(si[i, 3], p0, p1, p2, p3)
            path_rows(Jf[si[i, 3]], pa, f[0:3], f[3:6], s[col - nv], f[6], col, nv, Ai, lbi, ubi)
        elif kind == SOFT_COLLISION:
            fa, fb = si[i, 3], si[i, 4]
            collision_row(_frame(fa, p0, p1, p2, p3), _frame(fb, p0, p1, p2, p3),
                          Jf[fa], Jf[fb], f[0:3], f[3],
                          f[4], f[5], nv, Ai, lbi, ubi)  # fmt: skip
        else:  # ProgressRateTask.compute_rows: the rate, or its negative on the way back
            rate, period = f[0], f[1]
            v = rate
            if period > 0.0 and (t % period) >= 0.5 * period and -rate != rate:
                v = -rate
            for j in range(Ai.shape[1]):
                Ai[0, j] = 0.0
            Ai[0, col] = 1.0
            lbi[0] = v
            ubi[0] = v


def warm_up() -> None:
    """Compile (or load from the cache) every kernel once, on tiny arrays of the types a fill
    passes (the robot's frame Jacobians and positions read-only)."""
    z3, i3 = np.zeros(3), np.arange(3)
    J, p = np.zeros((3, 3)), np.zeros(3)
    for a in (J, p):
        a.setflags(write=False)
    jacobian_rows(J, i3, 2, z3, np.zeros((3, 3)), np.zeros(3), np.zeros(3))
    path_rows(J, p, z3, z3, 0.0, 1.0, 2, 2, np.zeros((3, 3)), np.zeros(3), np.zeros(3))
    collision_row(p, p, J, J, z3, 1e-9, 0.1, 1.0, 2, np.zeros((1, 3)), np.zeros(1), np.zeros(1))
    symmetric_bounds(z3, i3, z3, 1.0, np.zeros(3), np.zeros(3))
    position_bounds(z3, np.zeros(2, dtype=np.intp), np.zeros(2), np.ones(2), np.zeros(2),
                    np.zeros(2), np.zeros(2), True, 1.0, np.zeros(1), np.zeros(1))  # fmt: skip
    box_of_entries(np.zeros(1, dtype=np.intp), z3, z3, np.zeros(3), np.zeros(3))
    bi, si = np.zeros((0, 3), dtype=np.intp), np.zeros((0, 9), dtype=np.intp)
    Jd, support = np.zeros((6, 3), order="F"), np.ones((1, 3), dtype=np.intp)  # as Pinocchio's
    Jd.setflags(write=False)
    frame_jacobians(Jd, support, p, p, p, p, np.zeros((1, 6, 3)))
    stack_fill(z3, z3, z3, 0.0, 1.0, 2, bi, np.zeros((0, 9)), np.zeros(0, dtype=np.intp),
               np.zeros(0), np.zeros(0), np.zeros(3), np.zeros(3), si, np.zeros((0, 12)),
               np.zeros((3, 3)), np.zeros(3), np.zeros(3), True, Jd, support,
               np.zeros((1, 6, 3)), p, p, p, p)  # fmt: skip
