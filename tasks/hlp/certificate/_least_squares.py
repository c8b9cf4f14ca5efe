"""Checking one least-squares level (hqp) or its ℓ2 step: the QP dual bound of :class:`Certificate`.

Level k's rows as a certificate sees them: ``[hard | box | kept rows of levels i < k | level k]``,
the kept rows with bounds shifted by the answer's residuals ``v_i`` (so they hold at x exactly).
Numpy only, like the rest of the verifier.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp.certificate._form import StackForm
from taskstack.hlp.certificate._schema import L2_STEP, LevelCertificate
from taskstack.hlp.problem import Rows
from taskstack.tolerances import (
    CERT_GAP_ABS,
    CERT_GAP_DISTANCE,
    CERT_GAP_REL,
    CERT_SIGN,
    CERT_STATIONARITY,
)


def residual(rows: Rows, x: np.ndarray) -> np.ndarray:
    """Signed residual ``A x − clip(A x, lb, ub)``: > 0 above ub, < 0 below lb, 0 inside."""
    ax = rows.A @ x
    return ax - np.clip(ax, rows.lb, rows.ub)


def level_rows(st: StackForm, x: np.ndarray, nblocks: int, own: bool) -> Rows:
    """The rows of a least-squares step over ``nblocks`` levels: the first ``nblocks − own`` kept
    at x's residuals (``lb + v ≤ A x ≤ ub + v``), then, if ``own``, the last with its bounds."""
    kept = [Rows(r.A, r.lb + v, r.ub + v) for r in st.levels[: nblocks - own]
            for v in (residual(r, x),)]  # fmt: skip
    return Rows.stack([*kept, *st.levels[nblocks - own : nblocks]], st.n)


def damping_c(st: StackForm, x: np.ndarray, objective: str, k: int) -> np.ndarray:
    """``c``, the gradient at x of the step's x-quadratic: ``Qx`` (ℓ2 step), ``δQx`` (the damped
    level) or 0."""
    if objective == L2_STEP:
        return st.Q @ x  # type: ignore[operator]
    if k == st.damped:
        return st.damping * (st.Q @ x)  # type: ignore[operator]
    return np.zeros(st.n)


def check_least_squares(
    st: StackForm, x: np.ndarray, objective: str, nblocks: int, lc: LevelCertificate
) -> tuple[float, float, float, float, float, float, str, list[str]]:
    """One least-squares level's (or ℓ2 step's) check at x.

    Returns (value, bound, gap, gap_tol, stationarity, sign violation, where, messages):
    ``value = ½‖r_k(x)‖² + ½ x·c``, ``bound = D_k`` (see :class:`Certificate`), and the
    tolerances of the LP side, with ``W_k = Σ|y|‖a‖ + Σ|z| + ‖c‖`` over every row.
    """
    own = objective != L2_STEP
    k = nblocks - 1 if own else -1
    c = damping_c(st, x, objective, k)
    rows = level_rows(st, x, nblocks, own)
    y = np.concatenate(lc.rows) if lc.rows else np.zeros(0)
    y_own = lc.rows[-1] if own else np.zeros(0)
    msgs: list[str] = []

    # Signs (exact) over [hard | box | rows]: a multiplier only on a side that exists.
    lb = np.concatenate([st.hard.lb, st.lo, rows.lb])
    ub = np.concatenate([st.hard.ub, st.hi, rows.ub])
    yall = np.concatenate([lc.hard, lc.box, y])
    pos, neg = np.maximum(yall, 0.0), np.maximum(-yall, 0.0)
    side = np.where(np.isfinite(lb), 0.0, pos) + np.where(np.isfinite(ub), 0.0, neg)
    worst, where = float(side.max(initial=0.0)), ""
    if worst > 0.0:
        where = _name(st, int(side.argmax()), nblocks)
    if worst > CERT_SIGN:
        msgs.append(f"level {lc.name!r}: sign condition violated by {worst:.3g} at {where} (a "
                    "multiplier on a missing side)")  # fmt: skip

    # Stationarity in x, relative to the terms summed per variable.
    s = st.hard.A.T @ lc.hard + rows.A.T @ y + lc.box - c
    T = (np.abs(st.hard.A).T @ np.abs(lc.hard) + np.abs(rows.A).T @ np.abs(y) + np.abs(lc.box)
         + np.abs(c))  # fmt: skip
    scaled = np.abs(s) / (1.0 + T)
    stat = float(scaled.max(initial=0.0))
    if not stat <= CERT_STATIONARITY:
        msgs.append(f"level {lc.name!r}: stationarity residual {stat:.3g} > "
                    f"{CERT_STATIONARITY:.0e} at x[{int(scaled.argmax())}]")  # fmt: skip

    # Dual bound D = Σ (lb·y⁺ − ub·y⁻) − ½‖y_k‖² − ½ x·c; a missing side adds nothing.
    terms = np.where(np.isfinite(lb), lb, 0.0) * pos - np.where(np.isfinite(ub), ub, 0.0) * neg
    r = residual(st.levels[k], x) if own else np.zeros(0)
    quad, xc = 0.5 * float(y_own @ y_own), 0.5 * float(x @ c)
    value = 0.5 * float(r @ r) + xc
    D = float(terms.sum()) - quad - xc
    S = abs(value) + float(np.abs(terms).sum()) + quad + abs(xc)
    # A margin δ on every row and the box, and x itself δ from the optimum (see the LP side).
    W = float(np.abs(lc.hard) @ np.linalg.norm(st.hard.A, axis=1) + np.abs(lc.box).sum()
              + np.abs(y) @ np.linalg.norm(rows.A, axis=1) + np.linalg.norm(c))  # fmt: skip
    gap = value - D
    gap_tol = CERT_GAP_ABS + CERT_GAP_REL * S + CERT_GAP_DISTANCE * W
    if not gap <= gap_tol:
        msgs.append(f"level {lc.name!r}: duality gap {gap:.3g} > {gap_tol:.3g}: value "
                    f"{value:.9g} is not proved minimal (proved bound {D:.9g})")  # fmt: skip
    return value, D, gap, gap_tol, stat, worst, where, msgs


def _name(st: StackForm, j: int, nblocks: int) -> str:
    mh, n = st.hard.m, st.n
    if j < mh:
        return f"hard[{j}]"
    if j < mh + n:
        return f"box[{j - mh}]"
    j -= mh + n
    i = int(np.searchsorted(st.start, j, side="right")) - 1
    return f"rows[{i}][{j - st.start[i]}] (level {st.names[i]!r})"
