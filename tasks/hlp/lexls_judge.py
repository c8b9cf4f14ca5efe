"""A second judge of lexicographic least squares: descent LPs and explicit dominating points.

Level k's objective ``½‖v_k(x)‖²`` is convex and differentiable (a squared distance to the
rows' intervals), with gradient ``g = A_kᵀ v_k``. Given every higher level's residual vector
at x, x is optimal for level k exactly when no direction ``d`` that keeps the hard level and
those residuals (the tangent cone of a polyhedron: equalities for rows kept at a residual, one
sign for met rows at a bound) has ``g·d < 0``: :func:`descent_direction` is that LP (HiGHS
simplex: neither DAQP, ProxSuite, the lstsq KKT check nor the SVD/active-set reference). A
descent it finds becomes an explicit point ``x + t·d`` by halving ``t``; :func:`judge` calls an
answer *wrong* only with such a point, or another candidate (e.g. the reference's), that meets
the hard level, keeps every higher level's norm and improves a level; else *correct*. So an
answer a cascade corrected is judged by a route that did not produce it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linprog
from taskstack.hlp.lexls_reference import residuals
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.tolerances import (
    HQP_CHECK_FLOOR,
    HQP_CHECK_STATIONARITY,
    HQP_JUDGE_HARD,
    HQP_JUDGE_KEEP_ABS,
    HQP_JUDGE_KEEP_REL,
    HQP_MATCH_ABS,
    HQP_MATCH_REL,
    HQP_REF_ACTIVE,
    HQP_REF_RANK,
)

_HALVINGS = 60  # step lengths tried along a descent direction: 1, 1/2, ..., 2⁻⁵⁹ (x units)


def descent_direction(problem: HierarchicalProblem, x: np.ndarray, k: int) -> np.ndarray | None:
    """A direction ``d`` (``‖d‖∞ ≤ 1``) keeping the hard level and levels ``< k`` to first
    order along which level ``k`` decreases beyond the check's tolerance, or None."""
    n = problem.n
    lv = problem.levels[k].rows
    v = residuals(lv, x)
    g = lv.A.T @ v
    sx = 1.0 + float(np.abs(x).max(initial=0.0))
    floor = HQP_CHECK_FLOOR * float(np.sum(lv.A * lv.A)) * sx
    gn = float(np.linalg.norm(g))
    if gn <= floor:
        return None
    tol = HQP_REF_ACTIVE * sx
    lo = np.where(x - problem.x_lb <= tol, 0.0, -1.0)
    hi = np.where(problem.x_ub - x <= tol, 0.0, 1.0)
    eq_rows, ge_rows = [], []  # a·d = 0, a·d ≥ 0 (a ≤-side rows enter negated)
    for j, rows in enumerate([problem.hard, *(lv_.rows for lv_ in problem.levels[:k])]):
        nr = np.linalg.norm(rows.A, axis=1)
        # (a level's rows numerically zero at its scale bind nothing: as the reference)
        ok = nr > (HQP_REF_RANK * nr.max(initial=0.0) if j else 0.0)
        A = rows.A[ok] / nr[ok, None]
        ax, lb, ub = A @ x, rows.lb[ok] / nr[ok], rows.ub[ok] / nr[ok]
        at_lo, at_hi = np.abs(ax - lb) <= tol, np.abs(ax - ub) <= tol
        kept = (ax > ub + tol) | (ax < lb - tol) if j else np.zeros(ax.size, bool)
        both = kept | (at_lo & at_hi)
        eq_rows.append(A[both])
        ge_rows += [A[at_lo & ~both], -A[at_hi & ~both]]
    E, Gr = np.vstack([np.zeros((0, n)), *eq_rows]), np.vstack([np.zeros((0, n)), *ge_rows])
    # d = Z y on the kept rows' null space (exact; equality rows, often repeated, made HiGHS's
    # presolve crash), the box as rows: min (g/‖g‖)·Z y, lo ≤ Z y ≤ hi, Gr Z y ≥ 0
    Z = np.eye(n)
    if E.shape[0]:
        _, sv, Vt = np.linalg.svd(E)
        Z = Vt[int(np.count_nonzero(sv > HQP_REF_RANK * sv[0])) :].T
    if not Z.shape[1]:
        return None
    rows = np.vstack([Z, -Z, -Gr @ Z])
    rhs = np.concatenate([hi, -lo, np.zeros(Gr.shape[0])])
    res = linprog(
        (Z.T @ g) / gn, A_ub=rows, b_ub=rhs, bounds=[(None, None)] * Z.shape[1], method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10,
                 "presolve": False},
    )  # fmt: skip
    if res.status != 0:
        return None
    d = Z @ np.asarray(res.x)
    threshold = (HQP_CHECK_STATIONARITY * gn + floor) * np.sqrt(n)
    return d if float(g @ d) < -threshold else None


def dominating_point(problem: HierarchicalProblem, x: np.ndarray) -> np.ndarray | None:
    """An explicit point that dominates ``x`` (:func:`dominated_at`), found along a descent
    direction of some level (kept at x's own higher residuals); None when none shows one."""
    for k in range(len(problem.levels)):
        d = descent_direction(problem, x, k)
        if d is None:
            continue
        t = 1.0
        for _ in range(_HALVINGS):
            y = x + t * d
            if dominated_at(problem, x, y) == k:  # (levels < k are kept exactly by d)
                return y
            t *= 0.5
        # a descent too small to show: x stands at this level, within the tolerances
    return None


def hard_violation(problem: HierarchicalProblem, x: np.ndarray) -> float:
    """Largest violation of the box and of the unit-normalised hard rows at ``x``."""
    A, lb, ub = problem.hard
    worst = float(np.maximum(problem.x_lb - x, x - problem.x_ub).max(initial=0.0))
    if A.shape[0]:
        nr = np.maximum(np.linalg.norm(A, axis=1), 1e-300)
        ax = A @ x
        worst = max(worst, float((np.maximum(lb - ax, ax - ub) / nr).max()))
    return max(worst, 0.0)


def dominated_at(problem: HierarchicalProblem, x: np.ndarray, other: np.ndarray) -> int | None:
    """The level ``other`` improves while keeping every higher level, or None.

    ``other`` must meet the hard level to ``HQP_JUDGE_HARD``, keep each higher level's norm to
    ``HQP_JUDGE_KEEP_*`` and its residual vector to ``HQP_MATCH_*`` (a level's optimal residual
    vector is unique: one of equal norm that moved is worse at second order, which a
    near-singular stack trades 1e-10 of one level for 1e-6 of the next), and improve the level
    beyond ``HQP_MATCH_*`` (relative, plus a distance in x units times its largest row norm).
    """
    if hard_violation(problem, other) > HQP_JUDGE_HARD:
        return None
    sx = 1.0 + float(np.abs(x).max(initial=0.0))
    for k, lv in enumerate(problem.levels):
        g = float(np.linalg.norm(residuals(lv.rows, x)))
        b = float(np.linalg.norm(residuals(lv.rows, other)))
        nu = float(np.linalg.norm(lv.rows.A, axis=1).max(initial=0.0))
        if b < g - (HQP_MATCH_REL * g + HQP_MATCH_ABS * nu * sx):
            return k
        if b > g + HQP_JUDGE_KEEP_REL * g + HQP_JUDGE_KEEP_ABS * nu * sx:
            return None  # other gives up some of this level: it does not dominate x
        dv = float(np.linalg.norm(residuals(lv.rows, other) - residuals(lv.rows, x)))
        if dv > HQP_MATCH_REL * g + HQP_MATCH_ABS * nu * sx:
            return None  # another residual vector of equal norm: worse at second order
    return None


def judge(
    problem: HierarchicalProblem, x: np.ndarray, others: Sequence[np.ndarray | None] = ()
) -> str:
    """``"wrong"`` when a candidate in ``others`` or a descent point dominates ``x``, else
    ``"correct"``."""
    if any(o is not None and dominated_at(problem, x, o) is not None for o in others):
        return "wrong"
    return "wrong" if dominating_point(problem, x) is not None else "correct"
