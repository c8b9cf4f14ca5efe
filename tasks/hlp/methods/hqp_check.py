"""hqp's level check: is every level's residual norm the minimum given the higher levels' optima?

First the cheap test (:func:`kkt_holds`): each level's gradient ``A_kᵀv_k`` against the
constraints active at x above it. A level met to rounding passes on its gradient alone (the
usual control-loop step: a few whole-array operations); the others take one least-squares
solve for multipliers with the right signs, bounded least squares where the active rows are
dependent. Passing, the answer is VERIFIED. Otherwise the exact cascade of
:mod:`taskstack.hlp.lexls_reference` (SVD elimination, scale-aware rank, a primal active-set
solve per level) runs from scratch and from x, the lexicographically better kept: norms that
match make the answer VERIFIED (the cascade's point when the backend's is measurably above
it), a level that can do better (a dependent block DAQP left high, a column a tiny entry
locked, a row repeated at two levels) makes the cascade's point the answer, CORRECTED. A
cascade that does not finish leaves the answer unverified: a failure, never an optimum. With
damping (``l1``/``l2``) the last level carries ``½δxᵀQx`` by design and is not judged.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.elastic_fused import kernel_layout
from taskstack.hlp.lexls_reference import TIME_LIMIT_MESSAGE, lexls_reference, residuals
from taskstack.hlp.methods.common import Outcome
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import Regularization
from taskstack.tolerances import (
    HQP_CHECK_FLOOR,
    HQP_CHECK_PIVOT,
    HQP_CHECK_STATIONARITY,
    HQP_JUDGE_KEEP_ABS,
    HQP_JUDGE_KEEP_REL,
    HQP_MATCH_ABS,
    HQP_MATCH_REL,
    HQP_REF_ACTIVE,
    HQP_REF_RANK,
)


def level_norms(problem: HierarchicalProblem, x: np.ndarray) -> np.ndarray:
    """``‖v_k(x)‖₂`` of every relaxable level (document units)."""
    return np.array([np.linalg.norm(residuals(lv.rows, x)) for lv in problem.levels])


def first_mismatch(
    problem: HierarchicalProblem, x: np.ndarray, got: np.ndarray, best: tuple[float, ...]
) -> int | None:
    """The first level whose norm ``got`` differs from ``best`` beyond ``HQP_MATCH_*``."""
    sx = 1.0 + float(np.abs(x).max(initial=0.0))
    for k, (g, b) in enumerate(zip(got.tolist(), best, strict=True)):
        A = problem.levels[k].rows.A
        nu = float(np.linalg.norm(A, axis=1).max(initial=0.0))
        if abs(g - b) > HQP_MATCH_REL * max(g, b) + HQP_MATCH_ABS * nu * sx:
            return k
    return None


def _above(
    problem: HierarchicalProblem, x: np.ndarray, got: np.ndarray, best: tuple[float, ...]
) -> bool:
    """Some level's norm ``got`` is above ``best`` beyond ``HQP_JUDGE_KEEP_*``."""
    sx = 1.0 + float(np.abs(x).max(initial=0.0))
    for k, (g, b) in enumerate(zip(got.tolist(), best, strict=True)):
        nu = float(np.linalg.norm(problem.levels[k].rows.A, axis=1).max(initial=0.0))
        if g > b + HQP_JUDGE_KEEP_REL * b + HQP_JUDGE_KEEP_ABS * nu * sx:
            return True
    return False


def _lex_less(
    problem: HierarchicalProblem, x: np.ndarray, a: tuple[float, ...], b: tuple[float, ...]
) -> bool:
    """Norms ``a`` lexicographically below ``b`` (equal within ``HQP_JUDGE_KEEP_*``)."""
    sx = 1.0 + float(np.abs(x).max(initial=0.0))
    for k, (u, w) in enumerate(zip(a, b, strict=True)):
        nu = float(np.linalg.norm(problem.levels[k].rows.A, axis=1).max(initial=0.0))
        tol = HQP_JUDGE_KEEP_REL * max(u, w) + HQP_JUDGE_KEEP_ABS * nu * sx
        if abs(u - w) > tol:
            return u < w
    return True


def kkt_holds(el: ElasticLP, x: np.ndarray, levels: int) -> bool:
    """The cheap check: each of the first ``levels`` levels is stationary at ``x``.

    Level k's gradient ``g_k = A_kᵀ v_k`` must be ``−Σ λ_c c`` over the constraints active at
    x above it (folded box, hard rows, higher levels' rows: free λ where a row is kept at a
    residual or is an equality, signed where a met inequality is at a bound). A level whose
    gradient is within the floor (met, or met to rounding: the usual case in a control loop)
    passes without a solve; the others take one least-squares solve each, on a prefix of one
    stacked active matrix (the rows are in priority order). With the kernels a compiled
    search for signed multipliers answers first (``_compiled_holds``); only its True is taken.
    False means only "not shown here" (the exact cascade then decides).

    Args:
        el: the compiled problem (its stacked soft rows, unit hard rows, folded box).
        x: the candidate point.
        levels: how many levels, from the first, are judged.
    """
    plan = _level_sums(el.level_sizes, levels)
    if plan is None:
        return True
    m, L, starts = plan
    if _compiled_holds(el, x, m, starts):
        return True
    A, lb, ub = el.soft_rows_shared()
    norms = el.soft_norms
    if A.shape[0] != m:
        A, lb, ub, norms = A[:m], lb[:m], ub[:m], norms[:m]
    # (a few whole-array operations: this runs after every control step)
    ax = A @ x
    v = ax - np.minimum(np.maximum(ax, lb), ub)  # signed distance to [lb, ub]
    G = (L * v) @ A  # row k: level k's gradient A_kᵀ v_k
    g2 = np.add.reduce(G * G, axis=1)
    sx = 1.0 + float(np.maximum.reduce(np.abs(x)))
    # floor: the gradient a residual error of HQP_CHECK_FLOOR (x units) would leave
    floor = (HQP_CHECK_FLOOR * sx) * (L @ (norms * norms))
    if (g2 <= floor * floor).all():
        return True
    need = np.flatnonzero(g2 > floor * floor)
    return _active_stationary(el, x, ax, v, norms, starts, G, np.sqrt(g2), floor, need, sx)


def _compiled_holds(el: ElasticLP, x: np.ndarray, m: int, starts: np.ndarray) -> bool:
    """The check compiled (``_hqp_check.hqp_stationary``) where the kernels are on and the arrays
    in their layout: True is its verdict (explicit multipliers, the same slack), False
    leaves the verdict to the numpy check below. Without it the bounded least squares of
    dependent active rows (scipy's, ~100 µs a level) cost a tracking mink step ~230 µs."""
    if kernels.compiled() is None:
        return False
    soft, hard = el.soft_rows_shared(), el.hard_rows_shared()
    if not (kernel_layout(soft) and kernel_layout(hard) and x.flags.c_contiguous
            and x.dtype == np.float64):  # fmt: skip
        return False
    from taskstack.hlp.kernels import _hqp_check

    return bool(_hqp_check.hqp_stationary(x, el.x_lb, el.x_ub, hard.A, hard.lb, hard.ub, soft.A,
                                    soft.lb, soft.ub, el.soft_norms, starts, m,
                                    HQP_CHECK_FLOOR, HQP_REF_ACTIVE, HQP_REF_RANK,
                                    HQP_CHECK_STATIONARITY, HQP_CHECK_PIVOT))  # fmt: skip


def judged_levels(el: ElasticLP) -> int:
    """How many levels, from the first, the check judges: all but a damped last one."""
    return len(el.level_sizes) - (0 if el.regularization is Regularization.NONE else 1)


def level_rows(el: ElasticLP) -> tuple[int, np.ndarray] | None:
    """The judged levels' row count and each one's first row (:func:`judged_levels`; None
    without rows; shared: do not write)."""
    plan = _level_sums(el.level_sizes, judged_levels(el))
    return None if plan is None else (plan[0], plan[2])


@lru_cache(maxsize=64)
def _level_sums(sizes: tuple[int, ...], levels: int) -> tuple[int, np.ndarray, np.ndarray] | None:
    """For the first ``levels`` levels of ``sizes``: their row count, the 0/1 matrix summing
    rows per level, each level's first row; None without rows (shared: do not write)."""
    sizes = sizes[:levels]
    m = int(sum(sizes))
    if not m:
        return None
    starts = np.cumsum([0, *sizes[:-1]])
    L = np.zeros((len(sizes), m))
    for k, (s0, mk) in enumerate(zip(starts.tolist(), sizes, strict=True)):
        L[k, s0 : s0 + mk] = 1.0
    return m, L, starts


def _active_stationary(
    el: ElasticLP, x: np.ndarray, ax: np.ndarray, v: np.ndarray, norms: np.ndarray,
    starts: np.ndarray, G: np.ndarray, gn: np.ndarray, floor: np.ndarray, need: np.ndarray,
    sx: float,
) -> bool:  # fmt: skip
    """:func:`kkt_holds` for the levels ``need`` (gradients above the floor)."""
    n, m = el.n, ax.size
    A, lb, ub = (a[:m] for a in el.soft_rows_shared())
    tol = HQP_REF_ACTIVE * sx
    # the active constraints in priority order: box, hard rows, then soft rows by level
    b_lo, b_hi = np.abs(x - el.x_lb) <= tol, np.abs(x - el.x_ub) <= tol
    b_fr = el.x_lb == el.x_ub
    Ah, lbh, ubh = el.hard_rows_shared()  # unit rows
    hx = Ah @ x
    h_lo, h_hi, h_fr = np.abs(hx - lbh) <= tol, np.abs(hx - ubh) <= tol, lbh == ubh
    sizes = np.diff([*starts.tolist(), m])
    filled = sizes > 0
    level_max = np.repeat(np.maximum.reduceat(norms, starts[filled]), sizes[filled])
    ok = norms > HQP_REF_RANK * level_max  # rows numerically zero at their level bind nothing
    inv = 1.0 / np.where(ok, norms, 1.0)  # (rows not ok are masked out below)
    ux, ul, uu = ax * inv, lb * inv, ub * inv
    kept = np.abs(v) * inv > tol
    s_fr = ok & (kept | (lb == ub))
    s_lo = ok & ~kept & (np.abs(ux - ul) <= tol)
    s_hi = ok & ~kept & (np.abs(ux - uu) <= tol)
    lo = np.concatenate([b_lo, h_lo, s_lo])
    hi = np.concatenate([b_hi, h_hi, s_hi])
    fr = np.concatenate([b_fr, h_fr, s_fr])
    act = np.flatnonzero(lo | hi | fr)
    nb, nh = n, Ah.shape[0]
    rows = np.concatenate([np.eye(n), Ah, A * inv[:, None]])[act]
    lo, hi, fr = lo[act], hi[act], fr[act]
    prefix = np.searchsorted(act, nb + nh + starts[need])  # active rows above each level
    for k, c in zip(need.tolist(), prefix.tolist(), strict=True):
        g = G[k]
        if not c:
            return False  # a gradient above the floor and nothing active to balance it
        M = rows[:c]
        slack = HQP_CHECK_STATIONARITY * gn[k] + floor[k]
        lam = _multipliers(M, g)
        if lam is None or np.linalg.norm(g + M.T @ lam) > slack:
            lam = np.linalg.lstsq(M.T, -g, rcond=None)[0]  # (M's rows dependent or ill-posed)
            if np.linalg.norm(g + M.T @ lam) > slack:
                return False
        # a ≤ ub active: λ ≥ 0 (g = −λ a pushes up); a ≥ lb active: λ ≤ 0
        f, u, d = fr[:c] | (lo[:c] & hi[:c]), hi[:c], lo[:c]
        if np.all(f | (u & (lam >= -slack)) | (d & (lam <= slack))):
            continue
        # dependent active rows (more than n, or a rank-deficient set): the minimum-norm λ
        # need not have the signs some other λ has; bounded least squares decides
        lower, upper = np.where(u & ~f, 0.0, -np.inf), np.where(d & ~f, 0.0, np.inf)
        from scipy.optimize import lsq_linear  # on first use: a slow import `solve` skips

        bounded = lsq_linear(M.T, -g, bounds=(lower, upper), method="bvls")
        if np.linalg.norm(g + M.T @ bounded.x) > slack:
            return False
    return True


def _multipliers(M: np.ndarray, g: np.ndarray) -> np.ndarray | None:
    """``λ`` with ``Mᵀλ ≈ −g`` from the normal equations (a third of lstsq's cost; any λ the
    caller accepts is checked on ``g + Mᵀλ`` itself), None when ``MMᵀ`` is singular."""
    if M.shape[0] > M.shape[1]:
        return None
    try:
        return np.linalg.solve(M @ M.T, -(M @ g))
    except np.linalg.LinAlgError:
        return None


def folded_problem(el: ElasticLP) -> HierarchicalProblem:
    """``el``'s problem with the folded column bounds (box ∩ rate box ∩ singleton hard rows)."""
    p = el.problem
    return HierarchicalProblem(p.n, p.levels, p.hard, el.x_lb.copy(), el.x_ub.copy())


def check_or_repair(
    el: ElasticLP,
    out: Outcome,
    *,
    from_scratch: bool = False,
    check: bool = True,
    deadline: float | None = None,
) -> Outcome:
    """``out`` verified level by level (module docstring), corrected, or a failure.

    Args:
        el: the compiled problem.
        out: the backend's answer (OPTIMAL with x), or a failed one to repair.
        from_scratch: ``out`` carries no x: solve by the cascade alone (CORRECTED when it does).
        check: False when :func:`kkt_holds` has already failed on ``out.x``: the repair
            starts at once.
        deadline: ``time.perf_counter()`` of the call's end: a repair still running then is a
            ``TIME_LIMIT`` failure (no x), never an unverified answer.
    """
    n_levels = len(el.level_sizes)
    if not n_levels:
        return out._replace(verification=Verification.VERIFIED)
    judged = judged_levels(el)
    if check and not from_scratch and out.x is not None and kkt_holds(el, out.x, judged):
        return out._replace(verification=Verification.VERIFIED)
    problem = folded_problem(el)
    ref = lexls_reference(problem, deadline=deadline)
    if ref.message == TIME_LIMIT_MESSAGE:
        return Outcome(BackendStatus.TIME_LIMIT, None, "HQP: the level check's repair ran out "
                       "of time")  # fmt: skip
    if not from_scratch:  # started at x too (an active set started at a near-optimal point
        # can stop a hair above the optimum; one started apart need not): the better one
        warm = lexls_reference(problem, start=out.x, deadline=deadline)
        if not ref.ok or (warm.ok and _lex_less(problem, out.x, warm.norms, ref.norms)):
            ref = warm
    if not ref.ok or ref.x is None:
        if from_scratch:
            return out
        return Outcome(BackendStatus.ERROR, None, f"HQP: the answer could not be verified "
                       f"({ref.message})")  # fmt: skip
    if from_scratch:
        return Outcome(BackendStatus.OPTIMAL, ref.x, verification=Verification.CORRECTED,
                       message=f"{out.message}; solved by the exact cascade")  # fmt: skip
    assert out.x is not None
    got = level_norms(problem, out.x)
    bad = first_mismatch(problem, out.x, got[:judged], ref.norms[:judged])
    if bad is None:
        # within the match tolerance; a point measurably above the cascade's at some level
        # (ProxSuite's, ~1e-7) takes the cascade's instead, the backend's min-norm point else
        if _above(problem, out.x, got[:judged], ref.norms[:judged]):
            return out._replace(x=ref.x, verification=Verification.VERIFIED)
        return out._replace(verification=Verification.VERIFIED)
    msg = f"level {problem.levels[bad].name!r} corrected ({got[bad]:.6g} → {ref.norms[bad]:.6g})"
    return Outcome(BackendStatus.OPTIMAL, ref.x, msg, verification=Verification.CORRECTED)
