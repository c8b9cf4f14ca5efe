"""The certifier's least-squares side (hqp): QP multipliers of each level, computed post hoc.

Stationarity in v fixes the level's own multipliers at ``y_k = −r_k(x)``; what is left is an LP,
``min g·x'`` over the level's kept set with ``g = A_kᵀ r_k(x) + c`` (the objective's gradient at
x), whose duals are the remaining multipliers (HiGHS, rows unit-normalised). Its dual bound plus
``−½‖y_k‖² − ½x·c`` is the QP's (see :class:`Certificate`), so a level is proved optimal exactly
when x minimises its linearisation over the kept set: the KKT conditions of a convex QP.
"""

from __future__ import annotations

import highspy
import numpy as np
from taskstack.hlp.certificate._form import StackForm, certified_steps
from taskstack.hlp.certificate._highs_lp import quiet_highs
from taskstack.hlp.certificate._least_squares import (
    check_least_squares,
    damping_c,
    level_rows,
    residual,
)
from taskstack.hlp.certificate._schema import L2_STEP, CertifyError, LevelCertificate
from taskstack.hlp.problem import Rows
from taskstack.tolerances import (
    CERT_QP_ACTIVE,
    CERT_QP_TRUST,
    CERT_STATIONARITY,
    SLP_KEEP_ABS,
    SLP_KEEP_REL,
    SLP_MAX_WIDEN,
)

_NOISE = 0.1  # |z| below this fraction of the stationarity tolerance is noise (as the LP side)
_RANK = 1e-10  # singular values below this fraction of the largest are rank loss (relative)


def certify_least_squares(st: StackForm, x: np.ndarray) -> list[LevelCertificate]:
    """Multipliers of every least-squares level (and ℓ2 step) of ``st`` at ``x``.

    The level's own ``y_k`` is tried at ``−r_k(x̂)`` (x̂: x polished on its active set), at
    ``−r_k(x)`` and at 0, and the largest bound is kept: x is a solver's answer, a little off
    its optimum, and the linearisation at x then reaches across the kept set (Frank–Wolfe's gap:
    a 1e-9 error in x can cost 1e-8 of bound); at the exact x̂ it does not.

    Raises:
        CertifyError: a level's LP did not solve (e.g. the hard set is empty).
    """
    out = []
    for name, obj, nblocks, _ in certified_steps(st):
        own = obj != L2_STEP
        k = nblocks - 1 if own else -1
        kept = level_rows(st, x, nblocks - own, False)  # the levels before k, at x's residuals
        candidates: list[np.ndarray | None] = [None]
        if own:
            candidates = [-residual(st.levels[k], x), np.zeros(st.levels[k].m)]
            polished = _polish(st, x, k, kept)
            if polished is not None:
                candidates.insert(0, -residual(st.levels[k], polished))
        best: tuple[float, LevelCertificate] | None = None
        for y_own in candidates:
            lc = _level(st, x, name, obj, nblocks, kept, y_own)
            if lc is None:
                continue
            bound = check_least_squares(st, x, obj, nblocks, lc)[1]
            if best is None or bound > best[0]:
                best = (bound, lc)
            if y_own is None:
                break
        if best is None:
            raise CertifyError(f"level {name!r}: its LP did not solve")
        out.append(best[1])
    return out


def _level(
    st: StackForm, x: np.ndarray, name: str, obj: str, nblocks: int, kept: Rows,
    y_own: np.ndarray | None,
) -> LevelCertificate | None:  # fmt: skip
    """The certificate of one level with its own multipliers ``y_own`` (None: the ℓ2 step)."""
    own = y_own is not None
    k = nblocks - 1 if own else -1
    c = damping_c(st, x, obj, k)
    g = c - st.levels[k].A.T @ y_own if own else c
    y_hard, y_kept = np.zeros(st.hard.m), np.zeros(kept.m)
    if np.any(g):
        duals = _lp_duals(st, kept, x, g)
        if duals is None:
            return None
        y_hard, y_kept = _sides(duals[0], st.hard), _sides(duals[1], kept)
    z = _box(st, g, y_hard, kept, y_kept)
    nk = nblocks - own
    blocks = np.split(y_kept, np.cumsum([r.m for r in st.levels[:nk]])[:-1])
    rows = tuple(blocks[:nk]) + ((y_own,) if own else ())
    return LevelCertificate(name, obj, y_hard, z, rows, np.zeros(0), 0.0, 0.0)


def _polish(st: StackForm, x: np.ndarray, k: int, kept: Rows) -> np.ndarray | None:
    """The minimiser of level k's objective with x's active set held exactly, or None.

    Active: hard and kept rows and box sides within ``CERT_QP_ACTIVE`` (a distance) of x, held
    as ``E x = e``; the level's rows x violates or meets within that distance of a bound are
    fitted to it in least squares (+ ½δxᵀQx when damped), by a null-space step from x.
    """
    rows = Rows.stack([st.hard, kept], st.n)
    nr = _norms(rows.A)
    safe = np.where(nr > 0.0, nr, 1.0)
    ax = rows.A @ x
    tol = CERT_QP_ACTIVE * (1.0 + np.abs(x).max(initial=0.0))
    at_lb = (nr > 0.0) & (np.abs(ax - rows.lb) <= tol * safe)
    at_ub = (nr > 0.0) & (np.abs(ax - rows.ub) <= tol * safe) & ~at_lb
    box_lo = np.abs(x - st.lo) <= tol
    box_hi = (np.abs(x - st.hi) <= tol) & ~box_lo
    eye = np.eye(st.n)
    E = np.vstack([rows.A[at_lb], rows.A[at_ub], eye[box_lo], eye[box_hi]])
    e = np.concatenate([rows.lb[at_lb], rows.ub[at_ub], st.lo[box_lo], st.hi[box_hi]])
    lv = st.levels[k]
    ax = lv.A @ x
    to_lb, to_ub = np.abs(ax - lv.lb), np.abs(ax - lv.ub)  # inf on a missing side
    # Fitted: every row x violates or holds within tol of a bound (a damped level's residuals
    # are tiny, and exactly what its multipliers are made of), to its nearer bound.
    fit = (residual(lv, x) != 0.0) | (np.fmin(to_lb, to_ub) <= tol * _norms(lv.A))
    target = np.where(to_ub <= to_lb, lv.ub, lv.lb)[fit]
    Av = lv.A[fit]
    x0, N = x, eye
    if E.shape[0]:
        _, sv, Vt = np.linalg.svd(E)
        rank = int(np.count_nonzero(sv > _RANK * sv[0]))
        x0 = x + np.linalg.pinv(E, rcond=_RANK) @ (e - E @ x)
        N = Vt[rank:].T
    M, rhs = Av @ N, target - Av @ x0
    if k == st.damped:
        lam, V = np.linalg.eigh(0.5 * (st.Q + st.Q.T))  # type: ignore[operator]
        L = V * np.sqrt(st.damping * np.maximum(lam, 0.0))  # δQ = L Lᵀ
        M, rhs = np.vstack([M, L.T @ N]), np.concatenate([rhs, -L.T @ x0])
    if not N.shape[1] or not M.shape[0]:
        return x0
    w = np.linalg.lstsq(M, rhs, rcond=_RANK)[0]
    out = x0 + N @ w
    return out if np.all(np.isfinite(out)) else None


def _norms(A: np.ndarray) -> np.ndarray:
    """Exact row norms: a row of norm 3e-14 is a direction (``row_norms`` calls it zero)."""
    return np.linalg.norm(A, axis=1) if A.size else np.zeros(A.shape[0])


def _sides(y: np.ndarray, rows: Rows) -> np.ndarray:
    """y with every multiplier on a missing side (lb or ub infinite) set to 0."""
    y = np.where(np.isfinite(rows.lb), y, np.minimum(y, 0.0))
    return np.where(np.isfinite(rows.ub), y, np.maximum(y, 0.0))


def _box(st: StackForm, g: np.ndarray, y_hard: np.ndarray, kept: Rows, y_kept: np.ndarray
         ) -> np.ndarray:  # fmt: skip
    """z from stationarity (``g − A_0ᵀy_0 − A_keptᵀy``), noise cleared, on existing sides only."""
    z = g - st.hard.A.T @ y_hard - kept.A.T @ y_kept
    T = np.abs(g) + np.abs(st.hard.A).T @ np.abs(y_hard) + np.abs(kept.A).T @ np.abs(y_kept)
    z[np.abs(z) <= _NOISE * CERT_STATIONARITY * (1.0 + T)] = 0.0
    z = np.where(np.isfinite(st.lo), z, np.minimum(z, 0.0))
    return np.where(np.isfinite(st.hi), z, np.maximum(z, 0.0))


def _lp_duals(
    st: StackForm, kept: Rows, x: np.ndarray, g: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """Row duals (hard, kept; document units) of ``min g·x'`` over hard ∩ kept ∩ box, or None."""
    rows = Rows.stack([st.hard, kept], st.n)
    norms = _norms(rows.A)
    live = norms > 0.0  # an all-zero row constrains nothing (or nothing can satisfy it)
    A = rows.A[live] / norms[live, None]
    lb, ub = rows.lb[live] / norms[live], rows.ub[live] / norms[live]
    reach = CERT_QP_TRUST * max(1.0, float(np.abs(x).max(initial=0.0)))
    clb = np.where(np.isfinite(st.lo), st.lo, x - reach)
    cub = np.where(np.isfinite(st.hi), st.hi, x + reach)
    m, n = A.shape
    mask = A != 0.0
    starts = np.zeros(m, dtype=np.int32)
    if m > 1:
        np.cumsum(mask.sum(axis=1)[:-1], out=starts[1:])
    index = np.nonzero(mask)[1].astype(np.int32)
    scale = float(np.abs(g).max())  # duals are linear in g: HiGHS sees a unit cost (1e10: fails)
    g = g / scale
    h = quiet_highs()
    widen = 0.0
    while widen <= SLP_MAX_WIDEN:
        # Widened rows still give valid multipliers: dual feasibility does not involve the
        # bounds, and verify recomputes the bound with the true ones.
        lo = lb - widen * (SLP_KEEP_ABS + SLP_KEEP_REL * np.abs(lb)) if widen else lb
        hi = ub + widen * (SLP_KEEP_ABS + SLP_KEEP_REL * np.abs(ub)) if widen else ub
        status = h.passModel(n, m, int(index.size), 2, 1, 0.0, g, clb, cub, lo, hi, starts,
                             index, A[mask], np.zeros(n, dtype=np.int32))  # fmt: skip
        if status != highspy.HighsStatus.kError:
            h.run()
            if h.getModelStatus() == highspy.HighsModelStatus.kOptimal:
                break
        widen = 1.0 if widen == 0.0 else 10.0 * widen
    else:
        return None
    y = np.zeros(rows.m)
    y[live] = np.asarray(h.getSolution().row_dual) * scale / norms[live]
    return y[: st.hard.m], y[st.hard.m :]
