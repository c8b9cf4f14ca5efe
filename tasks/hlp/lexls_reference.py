"""An independent lexicographic least-squares reference (tests and ``bench hqp-accuracy``).

Level ``k`` solves ``min ½‖v_k‖²`` over ``x`` with every higher level's optimal residual vector
``v_j*`` kept (unique: the objective is strictly convex in ``v``), ``v_kj`` row ``j``'s distance
to ``[lb, ub]`` in the document's units. A different route from ``hqp``'s DAQP hierarchy: the
equalities so far (hard ones, and rows kept at a non-zero residual) are eliminated through an
SVD — rank by singular values relative to the largest, on unit rows — so ``x = x_p + Z y``;
each level is then a primal active-set least-squares solve in ``(y, v)`` (every step an exact
minimum-norm least-squares point on its working set, multipliers checked for sign), started
from the previous level's point. Only the residual norms are compared (a level's optimal x is
not unique; its residuals are).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.tolerances import HQP_REF_ACTIVE, HQP_REF_MAX_ITER, HQP_REF_MET, HQP_REF_RANK

TIME_LIMIT_MESSAGE = "time limit"  # a cascade stopped by its deadline


@dataclass(frozen=True)
class LexReference:
    """The reference's answer: ``norms[k] = ‖v_k*‖₂`` per relaxable level (document units)."""

    ok: bool
    x: np.ndarray | None
    norms: tuple[float, ...]
    message: str = ""


def residuals(rows: Rows, x: np.ndarray) -> np.ndarray:
    """Signed residuals of ``rows`` at ``x``: ``a·x − ub`` above, ``a·x − lb`` below, else 0."""
    ax = rows.A @ x
    with np.errstate(invalid="ignore"):
        return np.where(ax > rows.ub, ax - rows.ub, np.where(ax < rows.lb, ax - rows.lb, 0.0))


def lexls_reference(
    problem: HierarchicalProblem, start: np.ndarray | None = None, deadline: float | None = None
) -> LexReference:
    """Level-by-level exact lexicographic least squares of ``problem`` (module docstring).

    Args:
        problem: the hierarchy (its box and hard rows are the hard level).
        start: a point of the hard level to start every level's active set from (a candidate
            answer: where it is optimal, no level moves it); None: a point found here.
        deadline: ``time.perf_counter()`` past which it stops (``ok`` False, message
            ``TIME_LIMIT_MESSAGE``), checked at every level and active-set iteration.
    """
    n = problem.n
    Ah, lbh, ubh = _unit(*problem.hard)
    fin = np.isfinite(problem.x_lb) | np.isfinite(problem.x_ub)
    A0 = np.vstack([Ah, np.eye(n)[fin]])
    l0 = np.concatenate([lbh, problem.x_lb[fin]])
    u0 = np.concatenate([ubh, problem.x_ub[fin]])
    eq = l0 == u0
    E, e = A0[eq], l0[eq]
    C, clo, chi = A0[~eq], l0[~eq], u0[~eq]
    xp, Z, gap = _affine(E, e, n)
    if start is not None:
        x = xp + Z @ (Z.T @ (np.asarray(start, dtype=float) - xp))
        cx = C @ x
        if np.any(cx < clo - HQP_REF_ACTIVE) or np.any(cx > chi + HQP_REF_ACTIVE):
            x = _hard_point(C, clo, chi, xp, Z, deadline)
    else:
        x = _hard_point(C, clo, chi, xp, Z, deadline)
    if deadline is not None and time.perf_counter() > deadline:
        return LexReference(False, None, (), TIME_LIMIT_MESSAGE)
    if x is None or gap > 1e-6 * (1.0 + np.abs(e).max(initial=0.0)):
        return LexReference(False, None, (), "the hard level is infeasible")
    norms: list[float] = []
    for k, lv in enumerate(problem.levels):
        rows = _significant(lv.rows)
        A, lb, ub = _unit(*rows)
        if A.shape[0]:
            scale = np.linalg.norm(rows.A, axis=1)
            w = scale[scale > 0.0] / scale.max()  # document units, level by its largest row
            if deadline is not None and time.perf_counter() > deadline:
                return LexReference(False, None, tuple(norms), TIME_LIMIT_MESSAGE)
            x = _solve_level(A * w[:, None], lb * w, ub * w, C, clo, chi, xp, Z, x, deadline)
            if x is None:
                late = deadline is not None and time.perf_counter() > deadline
                why = TIME_LIMIT_MESSAGE if late else f"level {k}: no convergence"
                return LexReference(False, None, tuple(norms), why)
        norms.append(float(np.linalg.norm(residuals(lv.rows, x))))
        # keep this level: rows at a residual become equalities, the others inequalities
        vu = residuals(Rows(A, lb, ub), x)
        met = np.abs(vu) <= HQP_REF_MET * (1.0 + np.abs(x).max())
        target = np.where(vu > 0, ub + vu, lb + vu)
        new_eq = ~met | (lb == ub)
        E = np.vstack([E, A[new_eq]])
        e = np.concatenate([e, np.where(met, lb, target)[new_eq]])
        C = np.vstack([C, A[~new_eq]])
        clo, chi = np.concatenate([clo, lb[~new_eq]]), np.concatenate([chi, ub[~new_eq]])
        xp, Z, gap = _affine(E, e, n)
        x = xp + Z @ (Z.T @ (x - xp))  # the same point, on the new affine set
    return LexReference(True, x, tuple(norms))


def _significant(rows: Rows) -> Rows:
    """The level's rows without those numerically zero at its scale (norm ≤ ``HQP_REF_RANK`` ×
    the largest): their residual is below the level's rounding, so they neither move its
    optimum nor bind the levels below (kept as equalities they pinned x along their direction,
    e.g. a row of norm 2e-9 beside rows of 1e5)."""
    nr = np.linalg.norm(rows.A, axis=1)
    keep = nr > HQP_REF_RANK * nr.max(initial=0.0)
    return rows if keep.all() else Rows(rows.A[keep], rows.lb[keep], rows.ub[keep])


def _unit(A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rows divided by their norms (zero rows dropped): scale-free rank and activity tests."""
    nr = np.linalg.norm(A, axis=1)
    keep = nr > 0.0
    s = 1.0 / nr[keep]
    return A[keep] * s[:, None], lb[keep] * s, ub[keep] * s


def _affine(E: np.ndarray, e: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """``x_p`` (min-norm least squares of ``E x = e``), an orthonormal null basis ``Z`` and the
    residual ``‖E x_p − e‖∞`` (consistency)."""
    if E.shape[0] == 0:
        return np.zeros(n), np.eye(n), 0.0
    U, s, Vt = np.linalg.svd(E, full_matrices=True)
    r = int(np.count_nonzero(s > HQP_REF_RANK * s[0]))
    xp = Vt[:r].T @ ((U[:, :r].T @ e) / s[:r])
    return xp, Vt[r:].T, float(np.abs(E @ xp - e).max())


def _null(W: np.ndarray, dim: int) -> np.ndarray:
    """Orthonormal basis of ``{p : W p = 0}`` (rank relative to the largest singular value)."""
    if W.shape[0] == 0:
        return np.eye(dim)
    _, s, Vt = np.linalg.svd(W, full_matrices=True)
    return Vt[int(np.count_nonzero(s > HQP_REF_RANK * s[0])) :].T


def _one_sided(M: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``lo ≤ M z ≤ hi`` as ``G z ≥ h`` (finite sides only)."""
    fl, fh = np.isfinite(lo), np.isfinite(hi)
    return np.vstack([M[fl], -M[fh]]), np.concatenate([lo[fl], -hi[fh]])


def _active_set_ls(
    G: np.ndarray,
    h: np.ndarray,
    z: np.ndarray,
    ny: int,
    target: np.ndarray | None = None,
    deadline: float | None = None,
) -> np.ndarray | None:
    """``min ½‖z[ny:] − target‖²`` subject to ``G z ≥ h``, from a feasible ``z`` (target 0).

    A primal active-set method (Nocedal & Wright, Alg. 16.3). The objective is a least-squares
    one, so the step on a working set is its minimum-norm least-squares minimiser (defined
    where the reduced Hessian is singular); the working set stays independent (a blocking row
    has ``g·p < 0`` while ``G_W p = 0``). None when the iteration cap is reached.
    """
    dim = z.size
    t = np.zeros(dim - ny) if target is None else target
    tol = HQP_REF_ACTIVE * (1.0 + np.abs(h).max(initial=0.0))
    W: list[int] = []
    for i in np.flatnonzero(G @ z - h <= tol):
        if deadline is not None and time.perf_counter() > deadline:
            return None
        trial = G[[*W, int(i)]]
        if np.linalg.matrix_rank(trial, tol=HQP_REF_RANK * np.linalg.norm(trial, 2)) > len(W):
            W.append(int(i))
    for _ in range(HQP_REF_MAX_ITER):
        if deadline is not None and time.perf_counter() > deadline:
            return None
        N = _null(G[W], dim)
        r = z[ny:] - t
        q = np.linalg.lstsq(N[ny:], -r, rcond=None)[0] if N.shape[1] else np.zeros(0)
        p = N @ q
        if np.abs(p).max(initial=0.0) <= 1e-13 * (1.0 + np.abs(z).max()):
            if not W:
                return z
            g = np.concatenate([np.zeros(ny), r])
            lam = np.linalg.lstsq(G[W].T, g, rcond=None)[0]
            j = int(lam.argmin())
            if lam[j] >= -1e-12 * (1.0 + np.abs(g).max()):
                return z
            W.pop(j)
            continue
        gp = G @ p
        cand = np.flatnonzero(gp < -1e-14 * np.abs(p).max())
        cand = cand[~np.isin(cand, W)]
        alpha, block = 1.0, -1
        if cand.size:
            ratios = np.maximum(G[cand] @ z - h[cand], 0.0) / -gp[cand]
            j = int(ratios.argmin())
            if ratios[j] < 1.0:
                alpha, block = float(ratios[j]), int(cand[j])
        z = z + alpha * p
        if block >= 0:
            W.append(block)
    return None


def _hard_point(
    C: np.ndarray,
    clo: np.ndarray,
    chi: np.ndarray,
    xp: np.ndarray,
    Z: np.ndarray,
    deadline: float | None = None,
) -> np.ndarray | None:
    """A point of the hard level (HiGHS LP), then the nearest to ``x_p`` (active set)."""
    ny = Z.shape[1]
    G, h = _one_sided(C @ Z, clo - C @ xp, chi - C @ xp)
    y0 = np.zeros(ny)
    if G.shape[0]:
        from scipy.optimize import linprog  # on first use: a slow import `solve` skips

        res = linprog(np.zeros(ny), A_ub=-G, b_ub=-h, bounds=[(None, None)] * ny, method="highs")
        if res.status != 0:
            return None
        y0 = res.x
    # (y, u) with u = y: min ½‖u‖² s.t. G y ≥ h, y − u = 0 (both ways)
    eye = np.eye(ny)
    Gy = np.vstack([np.hstack([G, np.zeros_like(G)]), np.hstack([eye, -eye]),
                    np.hstack([-eye, eye])])  # fmt: skip
    z = _active_set_ls(Gy, np.concatenate([h, np.zeros(2 * ny)]), np.concatenate([y0, y0]), ny,
                       deadline=deadline)  # fmt: skip
    return None if z is None else xp + Z @ z[:ny]


def _solve_level(
    A: np.ndarray, lb: np.ndarray, ub: np.ndarray, C: np.ndarray, clo: np.ndarray,
    chi: np.ndarray, xp: np.ndarray, Z: np.ndarray, x: np.ndarray,
    deadline: float | None = None,
) -> np.ndarray | None:  # fmt: skip
    """One level on ``x = x_p + Z y`` from the feasible ``x``: ``min ½‖v‖²`` subject to
    ``lb ≤ A x − v ≤ ub`` and ``clo ≤ C x ≤ chi``."""
    ny, m = Z.shape[1], A.shape[0]
    Gc, hc = _one_sided(np.hstack([C @ Z, np.zeros((C.shape[0], m))]), clo - C @ xp, chi - C @ xp)
    Ga, ha = _one_sided(np.hstack([A @ Z, -np.eye(m)]), lb - A @ xp, ub - A @ xp)
    y = Z.T @ (x - xp)
    v = residuals(Rows(A, lb, ub), xp + Z @ y)
    z = _active_set_ls(np.vstack([Gc, Ga]), np.concatenate([hc, ha]), np.concatenate([y, v]), ny,
                       deadline=deadline)  # fmt: skip
    return None if z is None else xp + Z @ z[:ny]
