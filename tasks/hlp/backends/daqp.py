"""DAQP backend: a dense dual active-set QP solver, and its native hierarchical least squares.

DAQP (Arnström, Bemporad, Axehill, IEEE TAC 2022) solves

    minimise ½ zᵀHz + fᵀz   subject to   col_lb ≤ z ≤ col_ub,   row_lb ≤ A z ≤ row_ub

by a dual active-set method on the least-distance form ``u = R z`` (``H = RᵀR``).
:class:`DaqpQP` is the QP backend of the ℓ2 steps; :func:`solve_hierarchy` runs DAQP's own
lexicographic least squares for ``hqp``. The behaviour of DAQP this module relies on is that of
daqp 0.11 (the version pyproject.toml names), written where it is used; tests/hlp/test_daqp.py
checks the statuses, the budgets and the row normalisation.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import daqp
import numpy as np
from taskstack.hlp.model import BackendSolution, BackendStatus, LinearModel
from taskstack.tolerances import DAQP_ITER_LIMIT, DAQP_PRIMAL_TOL, DAQP_RHO_SOFT, QP_TIME_LIMIT

EQUALITY_SENSE = 5  # sense: active + immutable
_HIERARCHY_FAILED = 3  # a level's solve failed; x is the point from before it

_STATUS = {
    1: BackendStatus.OPTIMAL,
    2: BackendStatus.OPTIMAL,  # "soft optimal": optimal with soft constraints relaxed
    -1: BackendStatus.INFEASIBLE,
    -2: BackendStatus.ERROR,  # cycling
    -3: BackendStatus.UNBOUNDED,
    -4: BackendStatus.ITERATION_LIMIT,
    -5: BackendStatus.ERROR,  # non-convex
    -6: BackendStatus.ERROR,  # initial working set overdetermined
    -7: BackendStatus.TIME_LIMIT,
    -8: BackendStatus.ERROR,  # unsupported problem
}
_MESSAGE = {
    -1: "infeasible",
    -2: "cycling detected",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "non-convex",
    -6: "initial working set overdetermined",
    -7: "time limit",
    -8: "unsupported problem",
}


def _limit(time_limit_s: float | None) -> float:
    """The wall-clock budget [s] of one DAQP solve (DAQP takes 0 as 'none': never pass it)."""
    t = QP_TIME_LIMIT if time_limit_s is None else float(time_limit_s)
    return max(t, 1e-6)


def _bounds(
    col_lb: np.ndarray, col_ub: np.ndarray, row_lb: np.ndarray, row_ub: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """DAQP's ``blower``, ``bupper`` and ``sense`` (equalities where ``lb == ub``).

    DAQP accepts ±inf bounds; they are passed as they are.
    """
    bl = np.concatenate([col_lb, row_lb]).astype(float, copy=False)
    bu = np.concatenate([col_ub, row_ub]).astype(float, copy=False)
    sense = (bl == bu).astype(np.intc)
    sense *= EQUALITY_SENSE
    return bl, bu, sense


class DaqpQP:
    """A kept DAQP QP: one ``solve`` per model, tolerances and budget fixed here.

    DAQP allocates its workspace per solve (the ``Model`` class would keep it, but the ℓ2
    step's models change shape every round, and a cold DAQP solve of these sizes is cheap);
    what this object keeps is its settings. How DAQP is driven:

    * column bounds are DAQP's simple bounds (the first ``ncol`` entries of ``bupper`` /
      ``blower``), rows after them; ``lb == ub`` is an equality (sense 5);
    * DAQP's default primal tolerance 1e-6 is far above what the lexicographic steps need:
      ``DAQP_PRIMAL_TOL`` (1e-9) is used throughout;
    * a solve is bounded by ``iter_limit`` (``DAQP_ITER_LIMIT``) and ``time_limit`` (wall
      clock, checked inside its iterations; DAQP releases the GIL while it solves). An overrun
      is reported as ``ITERATION_LIMIT`` / ``TIME_LIMIT``, never an answer;
    * a singular ``H`` (an LP-like block) switches DAQP to proximal-point iterations, which are
      unreliable on thin feasible sets: the ℓ2 step therefore gives it PD problems in x only.
    """

    exact_active_set = True  # an active-set method: its answer solves the KKT system exactly

    def __init__(
        self, *, primal_tol: float = DAQP_PRIMAL_TOL, iter_limit: int = DAQP_ITER_LIMIT
    ) -> None:
        self.primal_tol = primal_tol
        self.iter_limit = iter_limit

    def solve(self, model: LinearModel, *, time_limit_s: float | None = None) -> BackendSolution:
        """Solve ``model`` (which must carry ``H``).

        Args:
            model: the QP; ``H`` should be positive definite (a singular ``H`` makes DAQP
                iterate proximal points, see the class docstring).
            time_limit_s: wall-clock budget [s] of this solve (``QP_TIME_LIMIT`` if None).

        Returns:
            The solution (``z`` only when OPTIMAL); ``solver_time_s`` is the whole
            ``daqp.solve`` call.
        """
        if model.H is None:
            raise ValueError("DaqpQP needs a Hessian; use the HiGHS backend for LPs")
        bl, bu, sense = _bounds(model.col_lb, model.col_ub, model.row_lb, model.row_ub)
        A = np.ascontiguousarray(model.A, dtype=float)
        if A.shape[0] == 0:
            A = np.zeros((0, model.A.shape[1]))
        H = np.ascontiguousarray(model.H, dtype=float)
        f = np.ascontiguousarray(model.c, dtype=float)
        t0 = time.perf_counter()
        x, fval, flag, info = daqp.solve(
            H, f, A, bu, bl, sense,
            primal_tol=self.primal_tol, iter_limit=self.iter_limit,
            time_limit=_limit(time_limit_s),
        )  # fmt: skip
        elapsed = time.perf_counter() - t0
        status = _STATUS.get(int(flag), BackendStatus.ERROR)
        iters = int(info["iterations"])
        if status != BackendStatus.OPTIMAL:
            msg = f"DAQP exitflag {int(flag)}: {_MESSAGE.get(int(flag), 'unknown')}"
            return BackendSolution(status, None, float("nan"), iters, elapsed, msg)
        return BackendSolution(status, np.array(x), float(fval), iters, elapsed)


@dataclass
class Hierarchy:
    """A hierarchical least-squares problem in DAQP's form.

    Over ``z`` (``ncol = A.shape[1]``): ``lower``/``upper`` hold the column bounds first, then
    the row bounds. The column bounds and the first ``n_hard`` rows are hard; then come the
    soft levels, ``level_rows[i]`` rows each, highest priority first. Level ``i`` minimises
    ``Σ_j (r_j/‖m_j‖)²`` (``r_j`` the violation of row ``j``, ``m_j = a_j R⁻¹``, ``R = I``
    here) subject to every higher level keeping its residuals; what freedom is left at the
    end goes to ``min ½‖z‖²``.
    """

    A: np.ndarray  # (nrow, ncol)
    lower: np.ndarray  # (ncol + nrow,)
    upper: np.ndarray  # (ncol + nrow,)
    n_hard: int
    level_rows: Sequence[int]
    # DAQP's sense and break points, when the caller keeps them (else derived per solve)
    sense: np.ndarray | None = None
    break_points: np.ndarray | None = None


def solve_hierarchy(
    h: Hierarchy,
    *,
    time_limit_s: float | None = None,
    rho_soft: float = DAQP_RHO_SOFT,
    primal_tol: float = DAQP_PRIMAL_TOL,
    iter_limit: int = DAQP_ITER_LIMIT,
) -> BackendSolution:
    """Solve a hierarchy with DAQP's ``break_points`` (see :class:`Hierarchy`).

    With ``break_points`` DAQP minimises, level after level, the squared violation of that
    level's rows, keeping the residuals it reached; the rows before the first break point are
    hard. Quirks: ``f`` must be ``None`` (a zero vector gives exitflag −8), and ``H = None``
    means the identity (``Model.setup(None, …)`` raises, so the one-shot ``daqp.solve`` is
    used). **DAQP normalises every row** ``m = a R⁻¹`` to unit norm: a level's objective is
    ``Σ_j (r_j / ‖m_j‖)²``, not ``Σ_j r_j²``; a caller that wants another row weighting gives
    the level rows of equal norm (see ``taskstack.hlp.methods.hqp``).

    DAQP hides a failed level behind exitflag 3 and the point from before it: that is
    reported as ``ITERATION_LIMIT`` when the iterations reached ``iter_limit``, as
    ``TIME_LIMIT`` when the call used up its budget, otherwise as ``ERROR`` — never as an
    answer. ``objective`` is DAQP's final value (informative only).
    """
    sense, bp = h.sense, h.break_points
    if sense is None or bp is None:
        first = h.A.shape[1] + h.n_hard
        sense = (h.lower == h.upper).astype(np.intc)
        sense *= EQUALITY_SENSE
        sense[first:] = 0  # soft rows: DAQP softens and activates them itself
        bp = np.cumsum([first, *h.level_rows], dtype=np.intc)
    limit = _limit(time_limit_s)
    t0 = time.perf_counter()
    x, fval, flag, info = daqp.solve(
        None, None, h.A, h.upper, h.lower, sense, break_points=bp,
        rho_soft=rho_soft, primal_tol=primal_tol, iter_limit=iter_limit, time_limit=limit,
    )  # fmt: skip
    elapsed = time.perf_counter() - t0
    flag = int(flag)
    iters = int(info["iterations"])
    if flag == _HIERARCHY_FAILED:
        if iters >= iter_limit:
            status, why = BackendStatus.ITERATION_LIMIT, "iteration limit"
        elif elapsed >= limit:
            status, why = BackendStatus.TIME_LIMIT, "time limit"
        else:
            status, why = BackendStatus.ERROR, "a level failed"
        msg = f"DAQP hierarchy exitflag 3 ({why}, {iters} iterations)"
        return BackendSolution(status, None, float("nan"), iters, elapsed, msg)
    status = _STATUS.get(flag, BackendStatus.ERROR)
    if status != BackendStatus.OPTIMAL:
        msg = f"DAQP hierarchy exitflag {flag}: {_MESSAGE.get(flag, 'unknown')}"
        return BackendSolution(status, None, float("nan"), iters, elapsed, msg)
    # (x is this call's own array, over a buffer DAQP allocated for it: no copy)
    return BackendSolution(status, np.asarray(x), float(fval), iters, elapsed)
