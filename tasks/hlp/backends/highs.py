"""HiGHS backend: a persistent LP with hot starts.

One ``HighsLP`` keeps one ``highspy.Highs`` object alive. Hot-start rules (measured, see
docs/ARCHITECTURE.md "The compiled LP"):

* ``load`` passes a whole new model in row-wise form (``passModel`` of arrays: the fastest
  build, ~20 µs for the dual-arm LP; ``changeCoeff`` costs ~0.8 µs per entry).
  ``passModel`` discards the basis, so when the dimensions are unchanged the previous basis
  (or one the caller saved) is restored with ``setBasis``.
* ``set_costs`` and ``set_row_bounds`` change the loaded model in place; HiGHS keeps its
  basis, so the next ``run`` starts from the last optimum.
* Presolve is off: it invalidates the basis, and it has declared feasible rank-deficient steps
  infeasible. ``threads = 1``: otherwise every ``run`` re-reads the CPU topology (~20 µs).
  Simplex scaling is chosen per model: off when no coefficient and no finite bound exceeds
  ``LP_UNSCALED_MAX`` (the control-loop LPs: unit-normalised rows, bounds of a few rad/s —
  ``taskstack bench highs`` measures it faster there), HiGHS's own otherwise (the letter's
  random family has a ±1e6 box: unscaled, HiGHS calls bounded levels "Unbounded").
* Every ``solve`` is bounded: a time limit (the caller's budget, else ``LP_TIME_LIMIT``) and
  an iteration limit (``LP_ITERATION_LIMIT``). An overrun is a status, not a hang.
"""

from __future__ import annotations

import os
import sys
import time

import highspy
import numpy as np

from tasks.hlp.model import BackendSolution, BackendStatus, LinearModel, RowwiseLP, to_rowwise
from tasks.tolerances import (
    LP_DUAL_FEASIBILITY,
    LP_ITERATION_LIMIT,
    LP_PRIMAL_FEASIBILITY,
    LP_TIME_LIMIT,
    LP_UNSCALED_MAX,
)

_MS = highspy.HighsModelStatus
_STATUS = {
    _MS.kOptimal: BackendStatus.OPTIMAL,
    _MS.kInfeasible: BackendStatus.INFEASIBLE,
    _MS.kUnboundedOrInfeasible: BackendStatus.INFEASIBLE,
    _MS.kUnbounded: BackendStatus.UNBOUNDED,
    _MS.kIterationLimit: BackendStatus.ITERATION_LIMIT,
    _MS.kTimeLimit: BackendStatus.TIME_LIMIT,
}
_RETRYABLE = (BackendStatus.ERROR,)

Basis = highspy.HighsBasis

#: Options every kept LP gets (name → value); see the module docstring for why.
HIGHS_OPTIONS: dict[str, object] = {
    "output_flag": False,
    "presolve": "off",
    "threads": 1,
    "primal_feasibility_tolerance": LP_PRIMAL_FEASIBILITY,
    "dual_feasibility_tolerance": LP_DUAL_FEASIBILITY,
    "simplex_iteration_limit": LP_ITERATION_LIMIT,
}


def _silence_banner() -> None:
    """HiGHS prints its banner on stdout at the first ``Highs()`` of a process.

    That line would corrupt the CLI's JSON output, so the first object is made
    with file descriptor 1 pointed at /dev/null.
    """
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)


_silence_banner()


class HighsLP:
    """A kept HiGHS LP: load a model, change costs/bounds, solve hot-started.

    Args:
        options: HiGHS options over :data:`HIGHS_OPTIONS` (benchmarks compare settings).
    """

    def __init__(self, *, options: dict[str, object] | None = None) -> None:
        self._h = highspy.Highs()
        for name, value in {**HIGHS_OPTIONS, **(options or {})}.items():
            self._h.setOptionValue(name, value)
        self._auto_scale = options is None or "simplex_scale_strategy" not in options
        self._unscaled: bool | None = None  # the scaling option last set
        self._shape: tuple[int, int] | None = None
        self._rejected = False
        self._ncol = 0
        self._cols = np.zeros(0, dtype=np.int32)
        self._integrality = np.zeros(0, dtype=np.int32)

    @property
    def shape(self) -> tuple[int, int] | None:
        return self._shape

    def load(self, model: RowwiseLP | LinearModel, *, basis: Basis | None = None) -> None:
        """Pass ``model``; keep a hot start if the dimensions did not change.

        Args:
            model: the LP in row-wise form (or a dense/sparse ``LinearModel``, ``H`` unused).
            basis: basis to start from; defaults to the current one when the new
                model has the same shape as the loaded one.

        A model HiGHS rejects (e.g. a coefficient ≥ 1e15) is not an exception: the next
        :meth:`solve` reports it as an ``ERROR`` status.
        """
        lp = model if isinstance(model, RowwiseLP) else to_rowwise(model)
        nrow, ncol = lp.shape
        same = self._shape == (nrow, ncol)
        if basis is None and same:
            basis = self._h.getBasis()
        if self._integrality.size != ncol:
            self._integrality = np.zeros(ncol, dtype=np.int32)  # mandatory, all continuous
            self._cols = np.arange(ncol, dtype=np.int32)
        if self._auto_scale:
            self._choose_scaling(lp)
        status = self._h.passModel(
            ncol, nrow, int(lp.values.size), 2, 1, 0.0,
            lp.c, lp.col_lb, lp.col_ub, lp.row_lb, lp.row_ub,
            lp.starts, lp.index, lp.values, self._integrality,
        )  # fmt: skip
        self._rejected = status == highspy.HighsStatus.kError
        if self._rejected:
            self._shape = None
            return
        self._shape = (nrow, ncol)
        self._ncol = ncol
        if basis is not None and basis.valid and same:
            self._h.setBasis(basis)

    def _choose_scaling(self, lp: RowwiseLP) -> None:
        """Scaling off for a well-ranged model, HiGHS's default otherwise (module docstring)."""
        bounds = np.abs(np.concatenate([lp.col_lb, lp.col_ub, lp.row_lb, lp.row_ub]))
        bounds = bounds[np.isfinite(bounds)]
        big = max(float(np.abs(lp.values).max(initial=0.0)), float(bounds.max(initial=0.0)))
        ok = big <= LP_UNSCALED_MAX
        if ok != self._unscaled:
            self._h.setOptionValue("simplex_scale_strategy", 0 if ok else 1)
            self._unscaled = ok

    def set_costs(self, c: np.ndarray) -> None:
        """Replace the whole cost vector (basis kept)."""
        self._h.changeColsCost(self._ncol, self._cols, c)

    def set_row_bounds(self, rows: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        """Change the bounds of ``rows`` (basis kept)."""
        rows = np.asarray(rows, dtype=np.int32)
        if rows.size:
            self._h.changeRowsBounds(rows.size, rows, np.asarray(lb, float), np.asarray(ub, float))

    def row_duals(self) -> np.ndarray:
        """Row duals of the last optimal solve (HiGHS's sign convention: ∂objective/∂bound)."""
        return np.array(self._h.getSolution().row_dual)

    def basis(self) -> Basis:
        """A copy of the current basis (to restore later with ``set_basis``)."""
        return self._h.getBasis()

    def basic_variables(self) -> np.ndarray | None:
        """The current basis as HiGHS orders it: column ``j`` as ``j``, row ``r`` as ``−1 − r``
        (None when HiGHS has no factored basis)."""
        status, basic = self._h.getBasicVariables()
        return np.asarray(basic) if status == highspy.HighsStatus.kOk else None

    def btran(self, rhs: np.ndarray) -> np.ndarray | None:
        """``y = B⁻ᵀ rhs`` with the current factored basis ``B`` (``rhs`` in basis order, see
        :meth:`basic_variables`): for the basic costs of an objective, its row duals."""
        status, y = self._h.getBasisTransposeSolve(np.ascontiguousarray(rhs, dtype=float))
        return np.asarray(y) if status == highspy.HighsStatus.kOk else None

    def set_basis(self, basis: Basis) -> None:
        if basis.valid:
            self._h.setBasis(basis)

    def solve(self, *, time_limit_s: float | None = None) -> BackendSolution:
        """Run the simplex from the current basis and return the solution.

        Args:
            time_limit_s: budget of this solve (retry included) [s]; ``LP_TIME_LIMIT`` if None.

        A run that ends in an error status (HiGHS "Not Set", "Unknown", "Solve error": seen
        after hot starts from a stale basis and on badly scaled LPs) is retried once from
        scratch with the primal simplex, within what is left of the budget.
        """
        if self._rejected:
            msg = "HiGHS rejected the model (a coefficient or bound out of its range)"
            return BackendSolution(BackendStatus.ERROR, None, float("nan"), 0, 0.0, msg)
        budget = LP_TIME_LIMIT if time_limit_s is None else time_limit_s
        t0 = time.perf_counter()
        sol = self._run(budget)
        if sol.status in _RETRYABLE:
            left = budget - (time.perf_counter() - t0)
            if left <= 0.0:
                return sol._replace(status=BackendStatus.TIME_LIMIT, message="time limit")
            self._h.clearSolver()
            self._h.setOptionValue("simplex_strategy", 4)  # primal
            retry = self._run(left)
            self._h.setOptionValue("simplex_strategy", 1)  # back to dual (HiGHS's choice)
            sol = retry._replace(
                iterations=sol.iterations + retry.iterations,
                solver_time_s=sol.solver_time_s + retry.solver_time_s,
            )
        return sol

    def _run(self, budget: float) -> BackendSolution:
        h = self._h
        if budget <= 0.0:
            return BackendSolution(BackendStatus.TIME_LIMIT, None, float("nan"), 0, 0.0,
                                   "time limit")  # fmt: skip
        # HiGHS's time limit counts from the object's creation: offset by its run time.
        h.setOptionValue("time_limit", h.getRunTime() + budget)
        t0 = time.perf_counter()
        run_status = h.run()
        elapsed = time.perf_counter() - t0
        model_status = h.getModelStatus()
        status = _STATUS.get(model_status, BackendStatus.ERROR)
        # After a run ending in "Not Set" HiGHS's info is invalid (1e9 iterations were read).
        info_status, iters = h.getInfoValue("simplex_iteration_count")
        if info_status != highspy.HighsStatus.kOk or not 0 <= iters <= LP_ITERATION_LIMIT:
            iters = 0
        iters = int(iters)
        if run_status == highspy.HighsStatus.kError:
            status = BackendStatus.ERROR
        if status != BackendStatus.OPTIMAL:
            msg = h.modelStatusToString(model_status)
            return BackendSolution(status, None, float("nan"), iters, elapsed, msg)
        z = np.array(h.getSolution().col_value)
        return BackendSolution(status, z, float(h.getObjectiveValue()), iters, elapsed)


def solve_lp(model: LinearModel | RowwiseLP) -> BackendSolution:
    """One-shot LP solve (a fresh, cold ``HighsLP``)."""
    lp = HighsLP()
    lp.load(model)
    return lp.solve()
