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
