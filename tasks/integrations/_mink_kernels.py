"""The compiled rows of mink's frame and posture tasks and joint limits, in one call.

mink builds each task's error and Jacobian in Python (a few numpy and MuJoCo calls per task);
:func:`mink_rows` writes the same rows, from the same MuJoCo data, into the strict adapter's
kept buffers in one compiled call (layout: :mod:`taskstack.integrations._mink_rows`). The maths
is mink's (its ``FrameTask``, ``PostureTask``, ``ConfigurationLimit`` and ``VelocityLimit``
docstrings): a frame's error is the body twist :math:`\\log(T_{bt})`, its Jacobian
:math:`-J_{\\log}(T_{tb})\\,\\mathrm{Ad}(T_{fw})\\,J_{\\mathrm{MuJoCo}}` (Solà et al., eqs. 179b,
180), with the SE(3) log and the matrix-to-quaternion conversion in mink's operation order, so
the errors agree bit for bit; the Jacobians' sums run in another order than numpy's matmul
(``MINK_ROWS_RELATIVE``). ``tests/integrations/test_mink_fast_rows.py`` holds them to mink.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_EPS = 1e-10  # mink's small-angle threshold of the SE(3) log and its Jacobian
_MINVAL = 1e-15  # MuJoCo's mjMINVAL: mju_normalize3 returns (1, 0, 0) below this norm


@njit(cache=True, nogil=True)
def _quat_from_xmat(R: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Unit quaternion (w, x, y, z) of a row-major rotation matrix (Shepperd, as mink)."""
    tr = R[0] + R[4] + R[8]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        out[0] = 0.25 * s
        out[1] = (R[7] - R[5]) / s
        out[2] = (R[2] - R[6]) / s
        out[3] = (R[3] - R[1]) / s
    elif R[0] > R[4] and R[0] > R[8]:
        s = math.sqrt(1.0 + R[0] - R[4] - R[8]) * 2.0
        out[0] = (R[7] - R[5]) / s
        out[1] = 0.25 * s
        out[2] = (R[1] + R[3]) / s
        out[3] = (R[2] + R[6]) / s
    elif R[4] > R[8]:
        s = math.sqrt(1.0 + R[4] - R[0] - R[8]) * 2.0
        out[0] = (R[2] - R[6]) / s
        out[1] = (R[1] + R[3]) / s
        out[2] = 0.25 * s
        out[3] = (R[5] + R[7]) / s
    else:
        s = math.sqrt(1.0 + R[8] - R[0] - R[4]) * 2.0
        out[0] = (R[3] - R[1]) / s
        out[1] = (R[2] + R[6]) / s
        out[2] = (R[5] + R[7]) / s
        out[3] = 0.25 * s
    n = math.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3])
    if n > 0.0:
        inv = 1.0 / n
        for i in range(4):
            out[i] *= inv


@njit(cache=True, nogil=True)
def _rotate(v: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    """``out = q v q⁻¹`` (v + 2w(u×v) + 2u×(u×v) with q = (w, u)); out may not be v."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    tx = 2.0 * (y * v[2] - z * v[1])
    ty = 2.0 * (z * v[0] - x * v[2])
    tz = 2.0 * (x * v[1] - y * v[0])
    out[0] = v[0] + w * tx + (y * tz - z * ty)
    out[1] = v[1] + w * ty + (z * tx - x * tz)
    out[2] = v[2] + w * tz + (x * ty - y * tx)


@njit(cache=True, nogil=True)
def _inverse_times(a: np.ndarray, b: np.ndarray, out: np.ndarray, w: np.ndarray) -> None:
    """``out = a⁻¹ b`` of two poses (w, x, y, z, px, py, pz); ``w``: (4, 4) scratch."""
    qi, neg, ti, rot = w[0], w[1], w[2], w[3]
    qi[0], qi[1], qi[2], qi[3] = a[0], -a[1], -a[2], -a[3]
    neg[0], neg[1], neg[2] = -a[4], -a[5], -a[6]
    _rotate(neg, qi, ti)
    out[0] = qi[0] * b[0] - qi[1] * b[1] - qi[2] * b[2] - qi[3] * b[3]
    out[1] = qi[0] * b[1] + qi[1] * b[0] + qi[2] * b[3] - qi[3] * b[2]
    out[2] = qi[0] * b[2] - qi[1] * b[3] + qi[2] * b[0] + qi[3] * b[1]
    out[3] = qi[0] * b[3] + qi[1] * b[2] - qi[2] * b[1] + qi[3] * b[0]
    _rotate(b[4:7], qi, rot)
    out[4] = rot[0] + ti[0]
    out[5] = rot[1] + ti[1]
    out[6] = rot[2] + ti[2]


@njit(cache=True, nogil=True)
def _skew(v: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    out[0, 0], out[0, 1], out[0, 2] = 0.0, -v[2], v[1]
    out[1, 0], out[1, 1], out[1, 2] = v[2], 0.0, -v[0]
    out[2, 0], out[2, 1], out[2, 2] = -v[1], v[0], 0.0


@njit(cache=True, nogil=True)
def _mul33(A: np.ndarray, B: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]


@njit(cache=True, nogil=True)
def _se3_log(T: np.ndarray, out: np.ndarray, M: np.ndarray) -> None:  # pragma: no cover
    """The twist ``(v, ω)`` of a pose: ω = log of its rotation, v = V(ω)⁻¹ p; ``M``: (2, 3,
    3) scratch."""
    w, x, y, z = T[0], T[1], T[2], T[3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    norm = math.sqrt(x * x + y * y + z * z)
    om = out[3:6]
    om[0] = om[1] = om[2] = 0.0
    if norm >= _EPS:
        inv = 1.0 / norm
        angle = 2.0 * math.atan2(norm, w)
        om[0], om[1], om[2] = angle * (x * inv), angle * (y * inv), angle * (z * inv)
    theta = math.sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2])
    t2 = theta * theta
    S, S2 = M[0], M[1]
    _skew(om, S)
    _mul33(S, S, S2)
    small = t2 < _EPS
    coeff = 0.0
    if not small:
        half = 0.5 * theta
        coeff = (1.0 - 0.5 * theta * math.cos(half) / math.sin(half)) / t2
    for i in range(3):
        acc = 0.0
        for j in range(3):
            vij = -0.5 * S[i, j] + (S2[i, j] / 12.0 if small else coeff * S2[i, j])
            if i == j:
                vij += 1.0
            acc += vij * T[4 + j]
        out[i] = acc


@njit(cache=True, nogil=True)
def _jlog(T: np.ndarray, out: np.ndarray, tau: np.ndarray, M: np.ndarray) -> None:
    """``J_r⁻¹(log T)``, 6×6: [[L, −L Q L], [0, L]] with L = J_l⁻¹(−ω) of SO(3) and Q the
    translation block of Solà et al. (eq. 180) at −log T; ``tau`` (6,), ``M`` (13, 3, 3)
    scratch."""
    _se3_log(T, tau, M)
    for i in range(6):
        tau[i] = -tau[i]
    out[:, :] = 0.0
    w = tau[3:6]
    if w[0] * w[0] + w[1] * w[1] + w[2] * w[2] < _EPS:
        for i in range(6):
            out[i, i] = 1.0
        return
    theta = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    t2 = theta * theta
    if t2 < _EPS:
        B = (1.0 / 6.0) + (1.0 / 120.0) * t2
        C = -(1.0 / 24.0) + (1.0 / 720.0) * t2
        D = -(1.0 / 60.0)
    else:
        t4 = t2 * t2
        st, ct = math.sin(theta), math.cos(theta)
        B = (theta - st) / (t2 * theta)
        C = (1.0 - 0.5 * t2 - ct) / t4
        D = (2.0 * theta - 3.0 * st + theta * ct) / (2.0 * t4 * theta)
    V, W, VW, WV, WVW, VWW, WVWW, WWVW, Q, L, QL, LQL = (
        M[0],
        M[1],
        M[2],
        M[3],
        M[4],
        M[5],
        M[6],
        M[7],
        M[8],
        M[9],
        M[10],
        M[11],
    )
    _skew(tau[0:3], V)
    _skew(w, W)
    _mul33(V, W, VW)
    for i in range(3):
        for j in range(3):
            WV[i, j] = VW[j, i]
    _mul33(WV, W, WVW)
    _mul33(VW, W, VWW)
    _mul33(WVW, W, WVWW)
    _mul33(W, WVW, WWVW)
    for i in range(3):
        for j in range(3):
            Q[i, j] = (
                0.5 * V[i, j]
                + B * (WV[i, j] + VW[i, j] + WVW[i, j])
                - C * (VWW[i, j] - VWW[j, i] - 3.0 * WVW[i, j])
                + D * (WVWW[i, j] + WWVW[i, j])
            )
    if theta < _EPS:
        beta = (1.0 / 12.0) * (1.0 + t2 / 60.0 * (1.0 + t2 / 42.0 * (1.0 + t2 / 40.0)))
    else:
        beta = (1.0 / t2) * (1.0 - (theta * math.sin(theta) / (2.0 * (1.0 - math.cos(theta)))))
    inner = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    for i in range(3):
        for j in range(3):
            L[i, j] = beta * (w[i] * w[j] - (inner if i == j else 0.0))
    a0, a1, a2 = -0.5 * w[0], -0.5 * w[1], -0.5 * w[2]
    L[0, 1] += -a2
    L[0, 2] += a1
    L[1, 0] += a2
    L[1, 2] += -a0
    L[2, 0] += -a1
    L[2, 1] += a0
    L[0, 0] += 1.0
    L[1, 1] += 1.0
    L[2, 2] += 1.0
    _mul33(Q, L, QL)
    _mul33(L, QL, LQL)
    for i in range(3):
        for j in range(3):
            out[i, j] = L[i, j]
            out[i + 3, j + 3] = L[i, j]
            out[i, j + 3] = -LQL[i, j]


@njit(cache=True, nogil=True)
def mink_rows(
    q: np.ndarray,
    poses: tuple[np.ndarray, ...],
    jac: np.ndarray,
    plan: np.ndarray,
    index: np.ndarray,
    consts: np.ndarray,
    targets: np.ndarray,
    gains: np.ndarray,
    posture: np.ndarray,
    dt: float,
    A: np.ndarray,
    b: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    vecs: np.ndarray,
    mats: np.ndarray,
    work: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Every covered task's kept rows ``(J, −αe)`` into ``A``, ``b`` and every covered limit's
    ``(G, h)`` into ``G``, ``h``.

    Args:
        q: the configuration (MuJoCo's ``qpos``; hinge and slide joints only, so nq = nv).
        poses: MuJoCo's ``site_xpos, site_xmat, xpos, xmat, geom_xpos, geom_xmat``.
        jac: (frames + pairs, 6, nv): each frame's MuJoCo Jacobian ``[jacp; jacr]``
            (world-aligned), then each collision pair's translation Jacobians at its two
            points ``[J₁; J₂]``.
        plan: int64 (items, 5), one item a row: ``(0, f, kind, id, 0)`` frame f (kind 0
            site, 1 body, 2 geom), before its tasks; ``(1, f, start, m, at)`` a frame task on
            frame f; ``(2, 0, start, m, at)`` a posture; ``(3, c, start, m, at)`` a
            configuration limit; ``(4, c, start, m, at)`` a velocity limit; ``(6, c, start,
            m, at)`` a collision limit; ``(5, c, 0, m, at)`` the configuration's own limit
            check. ``start``: the first row in ``A``/``b`` (tasks) or ``G``/``h`` (limits);
            ``m``: rows (a joint limit: 2m); ``index[at:at + m]``: a task's kept rows of its
            error, a joint limit's limited dofs, a collision limit's pairs' rows of ``jac``,
            the check's limited qpos addresses; ``consts[c:]``: a configuration limit's gain,
            m lower and m upper bounds; a velocity limit's m maximum velocities; a collision
            limit's detection and minimum distances, gain and relaxation; the check's
            tolerance, m lower and m upper bounds.
        index: int64, the kept rows and limited dofs.
        consts: float64, the limits' constants.
        targets: (frame tasks, 7) targets ``(w, x, y, z, px, py, pz)`` in the world.
        gains: each task's α (frame tasks in order, then postures).
        posture: (postures, nq) posture targets.
        dt: [s] the velocity limits' period.
        A, b: the soft rows (kept buffers); G, h: the hard rows.
        vecs: (8 + rows of jac, 7): 8 rows of scratch, each frame's pose, then each collision
            pair's distance, from and to points (MuJoCo's ``mj_geomDistance``).
        mats, work: scratch of shapes (14, 6, 6) and (frames, 6, nv).

    Returns:
        True when a joint is outside its range by more than the check's tolerance (mink's
        ``Configuration.check_limits`` then runs: it raises or logs as it does in mink).
    """
    nv = A.shape[1]
    Tbt, Ttb, err, tau, qw = vecs[0], vecs[1], vecs[2, :6], vecs[3, :6], vecs[4:8, :4]
    J6, M = mats[0], mats[1:, :3, :3]
    body = work  # body[f]: frame f's body Jacobian Ad(T_fw) J; vecs[8 + f]: its pose
    ft = 0  # frame tasks so far
    pt = 0  # postures so far
    outside = False
    for r in range(plan.shape[0]):
        kind, f, start, m, at = plan[r, 0], plan[r, 1], plan[r, 2], plan[r, 3], plan[r, 4]
        if kind == 0:  # a frame: its pose and body Jacobian
            pos = poses[2 * start][m]
            mat = poses[2 * start + 1][m]
            pf = vecs[8 + f]
            _quat_from_xmat(mat, pf[0:4])
            pf[4], pf[5], pf[6] = pos[0], pos[1], pos[2]
            for i in range(3):
                for j in range(nv):
                    sp = 0.0
                    sr = 0.0
                    for k in range(3):
                        Rki = mat[3 * k + i]
                        sp += Rki * jac[f, k, j]
                        sr += Rki * jac[f, 3 + k, j]
                    body[f, i, j] = sp
                    body[f, 3 + i, j] = sr
        elif kind == 1:  # a frame task: e = log(T_bt), J = −J_log(T_tb) body
            tgt = targets[ft]
            pf = vecs[8 + f]
            _inverse_times(pf, tgt, Tbt, qw)
            _se3_log(Tbt, err, M)
            _inverse_times(tgt, pf, Ttb, qw)
            _jlog(Ttb, J6, tau, M)
            ng = -gains[ft]
            for s in range(m):
                i = index[at + s]
                b[start + s] = ng * err[i]
                for j in range(nv):
                    acc = 0.0
                    for k in range(6):
                        acc += -J6[i, k] * body[f, k, j]
                    A[start + s, j] = acc
            ft += 1
        elif kind == 2:  # a posture: e = q − q* (mj_differentiatePos over dt = 1), J = I
            ng = -gains[targets.shape[0] + pt]
            for s in range(m):
                i = index[at + s]
                b[start + s] = ng * ((q[i] - posture[pt, i]) / 1.0)
                A[start + s, :] = 0.0
                A[start + s, i] = 1.0
            pt += 1
        elif kind == 3:  # configuration limit: [P; −P] Δq ≤ [α(q_max − q); α(q − q_min)]
            gain = consts[f]
            for s in range(m):
                i = index[at + s]
                G[start + s, :] = 0.0
                G[start + m + s, :] = 0.0
                G[start + s, i] = 1.0
                G[start + m + s, i] = -1.0
                h[start + s] = gain * ((consts[f + 1 + m + s] - q[i]) / 1.0)
                h[start + m + s] = gain * ((q[i] - consts[f + 1 + s]) / 1.0)
        elif kind == 4:  # velocity limit: [P; −P] Δq ≤ [dt v_max; dt v_max]
            for s in range(m):
                i = index[at + s]
                G[start + s, :] = 0.0
                G[start + m + s, :] = 0.0
                G[start + s, i] = 1.0
                G[start + m + s, i] = -1.0
                h[start + s] = dt * consts[f + s]
                h[start + m + s] = dt * consts[f + s]
        elif kind == 6:  # collision pairs: −sign(d) n·(J₂ − J₁) Δq ≤ α(d − d_min)/dt + relax
            dmax, dmin, gain, relax = consts[f], consts[f + 1], consts[f + 2], consts[f + 3]
            for s in range(m):
                c = index[at + s]  # the pair's jac row ([J₁; J₂]); vecs[8 + c]: d, from, to
                v = vecs[8 + c]
                d = v[0]
                G[start + s, :] = 0.0
                if abs(d - dmax) < 1e-12:  # farther than the detection distance
                    h[start + s] = np.inf
                    continue
                n0, n1, n2 = v[4] - v[1], v[5] - v[2], v[6] - v[3]
                norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
                if norm < _MINVAL:
                    n0, n1, n2 = 1.0, 0.0, 0.0
                else:
                    inv = 1.0 / norm
                    n0, n1, n2 = n0 * inv, n1 * inv, n2 * inv
                h[start + s] = gain * (d - dmin) / dt + relax if d > dmin else relax
                sign = -1.0 if d >= 0.0 else 1.0
                for j in range(nv):
                    row = (n0 * (jac[c, 3, j] - jac[c, 0, j]) + n1 * (jac[c, 4, j] - jac[c, 1, j])
                           + n2 * (jac[c, 5, j] - jac[c, 2, j]))  # fmt: skip
                    G[start + s, j] = sign * row
        elif kind == 5:  # Configuration.check_limits: a joint outside its range by > tol
            tol = consts[f]
            for s in range(m):
                qi = q[index[at + s]]
                if qi < consts[f + 1 + s] - tol or qi > consts[f + 1 + m + s] + tol:
                    outside = True
    return outside


def warm_up() -> None:
    """Call the kernel once with the layouts the adapter passes (loads it from numba's cache,
    or compiles it on a machine's first run)."""
    p = np.zeros((1, 3))
    m = np.zeros((1, 9))
    m[0, 0] = m[0, 4] = m[0, 8] = 1.0
    plan = np.array([[0, 0, 0, 0, 0], [1, 0, 0, 1, 0]], dtype=np.int64)
    mink_rows(np.zeros(1), (p, m, p, m, p, m), np.zeros((1, 6, 1)), plan,
              np.zeros(1, dtype=np.int64), np.zeros(1), np.array([[1.0, 0, 0, 0, 0, 0, 0]]),
              np.ones(1), np.zeros((0, 1)), 0.005, np.zeros((1, 1)), np.zeros(1),
              np.zeros((0, 1)), np.zeros(0), np.zeros((9, 7)), np.zeros((14, 6, 6)),
              np.zeros((1, 6, 1)))  # fmt: skip
