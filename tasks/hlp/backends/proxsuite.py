"""ProxSuite backend: a persistent dense QP, started cold each solve.

Rows with ``row_lb == row_ub`` become equalities, the others two-sided
inequalities, and column bounds ProxSuite's box constraints. When the
dimensions repeat, the kept ``QP`` is updated (its memory reused), otherwise rebuilt; every
solve starts from ProxSuite's equality-constrained guess. Warm starts from the previous result
were measured to hurt: one kept object solving the random hqp family in turn failed 21 and 28
of 30 problems (3 and 6 levels, 0.25 s budget) against 3 and 0 started cold, and the dual-arm
ℓ2 QPs change their cuts every step. ``eps_abs`` is tight (``QP_EPS_ABS``): at 1e-6 ProxSuite
drifted to wrong priorities while reporting SOLVED.

The budget (ProxSuite has no clock): :class:`ProxQP`.
"""

from __future__ import annotations

import time

import numpy as np
import proxsuite
from taskstack.hlp.model import BackendSolution, BackendStatus, LinearModel
from taskstack.tolerances import (
    QP_EPS_ABS,
    QP_EPS_PRIMAL_INF,
    QP_EPS_REL,
    QP_MAX_ITER,
    QP_MAX_ITER_IN,
    QP_MIN_ITER_IN,
    QP_PROXSUITE_S_PER_ITER,
    QP_STRICT_RETRY_ITER,
    QP_TIME_LIMIT,
)

_QPOut = proxsuite.proxqp.QPSolverOutput
_GUESS = proxsuite.proxqp.InitialGuess
_STATUS = {
    _QPOut.PROXQP_SOLVED: BackendStatus.OPTIMAL,
    _QPOut.PROXQP_MAX_ITER_REACHED: BackendStatus.ITERATION_LIMIT,
    _QPOut.PROXQP_PRIMAL_INFEASIBLE: BackendStatus.INFEASIBLE,
    _QPOut.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: BackendStatus.INFEASIBLE,
    _QPOut.PROXQP_DUAL_INFEASIBLE: BackendStatus.UNBOUNDED,
}


PROXSUITE_DEFAULT_PRIMAL_INF = 1e-4  # ProxSuite's own default


class ProxQP:
    """A kept ProxSuite dense QP (reused while the shape repeats; budget: module docs).

    **Budget.** ProxSuite has no clock, and a solve that stalls runs to its iteration caps while
    holding the GIL (seconds at the defaults). Every solve is bounded by ``QP_MAX_ITER`` outer ×
    ``QP_MAX_ITER_IN`` inner iterations; a time budget ``time_limit_s`` (less what the QP's update
    or init took) pays for ``N = time_limit_s / s_inner`` inner iterations, at ``s_inner`` seconds
    each — measured by this
    QP (``solve time / inner iterations`` of its last solve, or half the previous estimate if that
    is larger; restarted when the shape changes), and before any measurement
    ``QP_PROXSUITE_S_PER_ITER · (columns + rows)²`` (the cost of one inner iteration grows with
    the square of the size: 217 µs at 60 columns and 200 rows, measured; the prior is 2.5× that).
    The caps split ``N``: inner ``= clamp(√N / 2, QP_MIN_ITER_IN, QP_MAX_ITER_IN)``, outer
    ``= N / inner``, so even a solve that uses every inner iteration of every outer one stops
    within about the budget, while a converging one (ProxSuite takes ~1 inner iteration per outer
    one on the dual arm's ℓ2 step, ~12 outer) is not cut short: with an outer cap that assumed
    all ``QP_MAX_ITER_IN`` inner iterations, every dual-arm ℓ2 step ended at a cap of 1–4 outer
    iterations in the live budget. A solve stopped by caps the budget lowered is reported as
    ``TIME_LIMIT``, otherwise as ``ITERATION_LIMIT``.
    """

    def __init__(self, *, max_iter: int = QP_MAX_ITER, max_iter_in: int = QP_MAX_ITER_IN) -> None:
        self._qp: proxsuite.proxqp.dense.QP | None = None
        self._dims: tuple[int, int, int] | None = None
        self._max_iter = max_iter
        self._max_iter_in = max_iter_in
        self._s_inner: float | None = None  # [s] measured time of one inner iteration

    def solve(self, model: LinearModel, *, time_limit_s: float | None = None) -> BackendSolution:
        """Solve ``model`` (which must carry ``H``), from ProxSuite's cold guess.

        ProxSuite's default infeasibility test calls optimum sets of a single
        point (a lexicographic step often has one) infeasible; such an answer is
        retried once with the strict test ``QP_EPS_PRIMAL_INF``, within what is left of
        the budget.

        Args:
            model: the QP.
            time_limit_s: budget [s] of this call (``QP_TIME_LIMIT`` if None), enforced as
                an outer-iteration cap (module docstring).
        """
        budget = QP_TIME_LIMIT if time_limit_s is None else float(time_limit_s)
        sol = self._solve(model, strict=False, budget=budget)
        if sol.status == BackendStatus.INFEASIBLE:
            # A set that is empty by rounding makes the strict test iterate to its cap: the
            # retry gets QP_STRICT_RETRY_ITER outer iterations, and ending there keeps the
            # first verdict (the caller may widen the set, as the ℓ2 step does).
            retry = self._solve(model, strict=True, budget=budget - sol.solver_time_s,
                                max_outer=QP_STRICT_RETRY_ITER)  # fmt: skip
            spent = sol.solver_time_s + retry.solver_time_s
            if retry.status in (BackendStatus.ITERATION_LIMIT, BackendStatus.TIME_LIMIT):
                msg = f"{sol.message}; the strict test ended at its cap: {retry.message}"
                return sol._replace(solver_time_s=spent, message=msg)
            sol = retry._replace(solver_time_s=spent)
        return sol

    def _caps(self, budget: float, size: int) -> tuple[int, int]:
        """(outer, inner) iteration caps whose product fits ``budget`` (module docstring)."""
        per_inner = self._s_inner
        if per_inner is None:
            per_inner = QP_PROXSUITE_S_PER_ITER * size * size
        total = max(1.0, budget / per_inner)  # inner iterations the budget pays for
        inner = int(min(self._max_iter_in, max(QP_MIN_ITER_IN, np.sqrt(total) / 2)))
        return int(min(self._max_iter, max(1.0, total / inner))), inner

    def _solve(
        self, model: LinearModel, *, strict: bool, budget: float, max_outer: int | None = None
    ) -> BackendSolution:
        if model.H is None:
            raise ValueError("ProxQP needs a Hessian; use the HiGHS backend for LPs")
        eq = model.row_lb == model.row_ub
        A, b = model.A[eq], model.row_lb[eq]
        C, lo, hi = model.A[~eq], model.row_lb[~eq], model.row_ub[~eq]
        ncol = model.A.shape[1]
        dims = (ncol, int(eq.sum()), int((~eq).sum()))
        t_setup = time.perf_counter()
        args = (model.H, model.c, A, b, C, lo, hi, model.col_lb, model.col_ub)
        if self._qp is not None and dims == self._dims:
            self._qp.update(*args)
            self._qp.settings.initial_guess = _GUESS.EQUALITY_CONSTRAINED_INITIAL_GUESS
        else:
            qp = proxsuite.proxqp.dense.QP(*dims, True)
            s = qp.settings
            s.eps_abs, s.eps_rel = QP_EPS_ABS, QP_EPS_REL
            # Both caps: ProxSuite's iterations are outer × inner (defaults would allow
            # 7.5 million: a 90 s solve was seen on the dual arm).
            s.max_iter_in, s.verbose = self._max_iter_in, False
            s.initial_guess = _GUESS.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.init(*args)
            if dims != self._dims:
                self._s_inner = None  # another size: its own rate
            self._qp, self._dims = qp, dims
        # The update (or a new QP's init, after a failure) is paid from the budget too.
        left = budget - (time.perf_counter() - t_setup)
        if left <= 0.0:
            self._qp, self._dims = None, None  # (the next solve starts afresh, as after a failure)
            return BackendSolution(BackendStatus.TIME_LIMIT, None, float("nan"), 0, 0.0,
                                   "time limit (spent in the QP's setup)")  # fmt: skip
        cap, inner = self._caps(left, sum(dims))
        if max_outer is not None:
            cap = min(cap, max_outer)
        self._qp.settings.max_iter, self._qp.settings.max_iter_in = cap, inner
        lowered = max_outer is None and (cap < self._max_iter or inner < self._max_iter_in)
        self._qp.settings.eps_primal_inf = (
            QP_EPS_PRIMAL_INF if strict else PROXSUITE_DEFAULT_PRIMAL_INF
        )
        t0 = time.perf_counter()
        self._qp.solve()
        elapsed = time.perf_counter() - t0
        info = self._qp.results.info
        rate = elapsed / max(int(info.iter), 1)
        self._s_inner = rate if self._s_inner is None else max(0.5 * self._s_inner, rate)
        status = _STATUS.get(info.status, BackendStatus.ERROR)
        if status == BackendStatus.ITERATION_LIMIT and lowered:
            status = BackendStatus.TIME_LIMIT
        if status != BackendStatus.OPTIMAL:
            # A failed solve leaves a useless iterate: restart cold next time.
            self._qp, self._dims = None, None
            msg = f"{info.status} ({int(info.iter_ext)} outer iterations, caps {cap}×{inner})"
            return BackendSolution(status, None, float("nan"), int(info.iter), elapsed, msg)
        z = np.array(self._qp.results.x)
        return BackendSolution(status, z, float(info.objValue), int(info.iter), elapsed)
