"""A second lexicographic least-squares route (HiGHS QP) and the dominating-point judge.

:func:`highs_cascade` solves each level as one HiGHS QP (its own QP solver: neither DAQP, nor
ProxSuite, nor the SVD/active-set code of :mod:`taskstack.hlp.lexls_reference`), every higher
level's residual vector kept within a thin slab. :func:`judge` compares an answer with such
competitor points by plain residual evaluation: an answer is *wrong* only when a competitor
that meets the hard level keeps every higher level's norm and improves a level (an explicit
dominating point); it is *correct* when no competitor dominates it. So an answer a cascade
corrected is still judged against a route that did not produce it.
"""

from __future__ import annotations

from collections.abc import Sequence

import highspy
import numpy as np
from scipy.sparse import csc_matrix
from taskstack.hlp.lexls_reference import LexReference, residuals
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.tolerances import HQP_JUDGE_HARD, HQP_JUDGE_KEEP, HQP_MATCH_ABS, HQP_MATCH_REL


def highs_cascade(problem: HierarchicalProblem) -> LexReference:
    """Level by level ``min ½‖v_k‖²`` on HiGHS's QP solver (module docstring).

    Each level is divided by its largest row norm; a solved level's rows are kept as
    ``lb + v* − τ ≤ a·x ≤ ub + v* + τ`` (``τ = HQP_JUDGE_KEEP`` per scaled row).
    """
    n = problem.n
    Ah, lbh, ubh = problem.hard
    kept_A, kept_lb, kept_ub = [Ah], [lbh], [ubh]
    x = None
    for k, lv in enumerate(problem.levels):
        A, lb, ub = lv.rows
        nu = float(np.linalg.norm(A, axis=1).max(initial=0.0))
        if A.shape[0] == 0 or nu == 0.0:
            continue
        A, lb, ub = A / nu, lb / nu, ub / nu
        z = _level_qp(n, np.vstack(kept_A), np.concatenate(kept_lb), np.concatenate(kept_ub),
                      A, lb, ub, problem.x_lb, problem.x_ub)  # fmt: skip
        if z is None:
            return LexReference(False, x, (), f"level {k}: HiGHS QP failed")
        x = z
        v = residuals(Rows(A, lb, ub), x)
        kept_A.append(A)
        kept_lb.append(np.where(v < 0, lb + v, lb) - HQP_JUDGE_KEEP)
        kept_ub.append(np.where(v > 0, ub + v, ub) + HQP_JUDGE_KEEP)
    if x is None:
        return LexReference(True, None, tuple(0.0 for _ in problem.levels))
    norms = tuple(float(np.linalg.norm(residuals(lv.rows, x))) for lv in problem.levels)
    return LexReference(True, x, norms)


def _level_qp(
    n: int, F: np.ndarray, flo: np.ndarray, fhi: np.ndarray, A: np.ndarray, lb: np.ndarray,
    ub: np.ndarray, x_lb: np.ndarray, x_ub: np.ndarray,
) -> np.ndarray | None:  # fmt: skip
    """``min ½‖v‖²`` over ``(x, v)``: ``flo ≤ F x ≤ fhi``, ``lb ≤ A x − v ≤ ub``, the box."""
    m = A.shape[0]
    inf = highspy.kHighsInf
    M = csc_matrix(np.block([[F, np.zeros((F.shape[0], m))], [A, -np.eye(m)]]))
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n + m, M.shape[0]
    lp.col_cost_ = np.zeros(n + m)
    lp.col_lower_ = np.concatenate([np.maximum(x_lb, -inf), np.full(m, -inf)])
    lp.col_upper_ = np.concatenate([np.minimum(x_ub, inf), np.full(m, inf)])
    lp.row_lower_ = np.maximum(np.concatenate([flo, lb]), -inf)
    lp.row_upper_ = np.minimum(np.concatenate([fhi, ub]), inf)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_ = M.indptr, M.indices
    lp.a_matrix_.value_ = M.data
    hess = highspy.HighsHessian()
    hess.dim_, hess.format_ = n + m, highspy.HessianFormat.kTriangular
    hess.start_ = np.concatenate([np.zeros(n, int), np.arange(m + 1)])
    hess.index_, hess.value_ = n + np.arange(m), np.ones(m)
    model = highspy.HighsModel()
    model.lp_, model.hessian_ = lp, hess
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    for opt in ("primal_feasibility_tolerance", "dual_feasibility_tolerance"):
        h.setOptionValue(opt, 1e-10)
    h.passModel(model)
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    return np.asarray(h.getSolution().col_value[:n], dtype=float)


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

    ``other`` must meet the hard level to ``HQP_JUDGE_HARD``; norms are equal within
    ``HQP_MATCH_*`` (relative, plus a distance in x units times the level's row norm).
    """
    if hard_violation(problem, other) > HQP_JUDGE_HARD:
        return None
    sx = 1.0 + float(np.abs(x).max(initial=0.0))
    for k, lv in enumerate(problem.levels):
        g = float(np.linalg.norm(residuals(lv.rows, x)))
        b = float(np.linalg.norm(residuals(lv.rows, other)))
        nu = float(np.linalg.norm(lv.rows.A, axis=1).max(initial=0.0))
        tol = HQP_MATCH_REL * max(g, b) + HQP_MATCH_ABS * nu * sx
        if b < g - tol:
            return k
        if g < b - tol:
            return None  # x is the better one here: other does not dominate it
    return None


def judge(problem: HierarchicalProblem, x: np.ndarray, others: Sequence[np.ndarray | None]) -> str:
    """``"wrong"`` when a competitor in ``others`` dominates ``x``, else ``"correct"``;
    ``"unjudged"`` when no competitor is given (all None)."""
    pts = [o for o in others if o is not None]
    if not pts:
        return "unjudged"
    return "wrong" if any(dominated_at(problem, x, o) is not None for o in pts) else "correct"
