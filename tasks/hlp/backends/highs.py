"""HiGHS backend: a persistent LP with hot starts.

One ``HighsLP`` keeps one ``highspy.Highs`` object alive. Hot-start rules
(measured in ../shared/reference/toolnotes.md):

* ``load`` passes a whole new model (dense row-wise arrays, the fastest build).
  ``passModel`` discards the basis, so when the dimensions are unchanged the
  previous basis (or one the caller saved) is restored with ``setBasis``.
* ``set_costs`` and ``set_row_bounds`` change the loaded model in place; HiGHS
  keeps its basis, so the next ``run`` starts from the last optimum.
* Presolve is off: it invalidates the basis, and it has declared feasible
  rank-deficient steps infeasible.
"""

from __future__ import annotations

import os
import sys
import time

import highspy
import numpy as np
import scipy.sparse as sp

from tasks.hlp.model import BackendSolution, BackendStatus, LinearModel
from tasks.tolerances import LP_DUAL_FEASIBILITY, LP_PRIMAL_FEASIBILITY

_STATUS = {
    highspy.HighsModelStatus.kOptimal: BackendStatus.OPTIMAL,
    highspy.HighsModelStatus.kInfeasible: BackendStatus.INFEASIBLE,
    highspy.HighsModelStatus.kUnboundedOrInfeasible: BackendStatus.INFEASIBLE,
    highspy.HighsModelStatus.kUnbounded: BackendStatus.UNBOUNDED,
    highspy.HighsModelStatus.kIterationLimit: BackendStatus.ITERATION_LIMIT,
    highspy.HighsModelStatus.kTimeLimit: BackendStatus.ITERATION_LIMIT,
}

Basis = highspy.HighsBasis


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
    """A kept HiGHS LP: load a model, change costs/bounds, solve hot-started."""

    def __init__(self, *, time_limit_s: float = 10.0) -> None:
        self._h = highspy.Highs()
        self._h.setOptionValue("output_flag", False)
        self._h.setOptionValue("presolve", "off")
        self._h.setOptionValue("primal_feasibility_tolerance", LP_PRIMAL_FEASIBILITY)
        self._h.setOptionValue("dual_feasibility_tolerance", LP_DUAL_FEASIBILITY)
        self._time_limit_s = time_limit_s
        self._shape: tuple[int, int] | None = None
        self._ncol = 0
        self._integrality = np.zeros(0, dtype=np.int32)

    @property
    def shape(self) -> tuple[int, int] | None:
        return self._shape

    def load(self, model: LinearModel, *, basis: Basis | None = None) -> None:
        """Pass ``model``; keep a hot start if the dimensions did not change.

        Args:
            model: the LP (``model.H`` must be None).
            basis: basis to start from; defaults to the current one when the new
                model has the same shape as the loaded one.
        """
        nrow, ncol = model.shape
        if basis is None and self._shape == (nrow, ncol):
            basis = self._h.getBasis()
        if sp.issparse(model.A):
            csr = sp.csr_matrix(model.A)
            starts = csr.indptr[:-1].astype(np.int32)
            index = csr.indices.astype(np.int32)
            values = csr.data.astype(float)
        else:
            mask = model.A != 0.0
            starts = np.zeros(nrow, dtype=np.int32)
            if nrow > 1:
                np.cumsum(mask.sum(axis=1)[:-1], out=starts[1:])
            index = np.nonzero(mask)[1].astype(np.int32)
            values = model.A[mask]
        if self._integrality.size != ncol:
            self._integrality = np.zeros(ncol, dtype=np.int32)  # mandatory, all continuous
        status = self._h.passModel(
            ncol, nrow, int(values.size), 2, 1, 0.0,
            model.c, model.col_lb, model.col_ub, model.row_lb, model.row_ub,
            starts, index, values, self._integrality,
        )  # fmt: skip
        if status == highspy.HighsStatus.kError:
            raise ValueError("HiGHS rejected the model (passModel returned kError)")
        self._shape = (nrow, ncol)
        self._ncol = ncol
        if basis is not None and basis.valid and self._shape == (nrow, ncol):
            self._h.setBasis(basis)

    def set_costs(self, c: np.ndarray) -> None:
        """Replace the whole cost vector (basis kept)."""
        self._h.changeColsCost(self._ncol, np.arange(self._ncol, dtype=np.int32), c)

    def set_row_bounds(self, rows: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        """Change the bounds of ``rows`` (basis kept)."""
        rows = np.asarray(rows, dtype=np.int32)
        if rows.size:
            self._h.changeRowsBounds(rows.size, rows, np.asarray(lb, float), np.asarray(ub, float))

    def basis(self) -> Basis:
        """A copy of the current basis (to restore later with ``set_basis``)."""
        return self._h.getBasis()

    def set_basis(self, basis: Basis) -> None:
        if basis.valid:
            self._h.setBasis(basis)

    def solve(self) -> BackendSolution:
        """Run the simplex from the current basis and return the solution.

        A run that ends in an error status (HiGHS "Not Set", "Unknown", "Solve
        error": seen after hot starts from a stale basis and on badly scaled
        LPs) is retried once from scratch with the primal simplex.
        """
        sol = self._run()
        if sol.status == BackendStatus.ERROR:
            self._h.clearSolver()
            self._h.setOptionValue("simplex_strategy", 4)  # primal
            retry = self._run()
            self._h.setOptionValue("simplex_strategy", 1)  # back to dual (HiGHS's choice)
            sol = retry._replace(
                iterations=sol.iterations + retry.iterations,
                solver_time_s=sol.solver_time_s + retry.solver_time_s,
            )
        return sol

    def _run(self) -> BackendSolution:
        h = self._h
        h.setOptionValue("time_limit", h.getRunTime() + self._time_limit_s)
        t0 = time.perf_counter()
        run_status = h.run()
        elapsed = time.perf_counter() - t0
        model_status = h.getModelStatus()
        status = _STATUS.get(model_status, BackendStatus.ERROR)
        info = h.getInfo()
        iters = int(info.simplex_iteration_count)
        if run_status == highspy.HighsStatus.kError:
            status = BackendStatus.ERROR
        if status != BackendStatus.OPTIMAL:
            msg = h.modelStatusToString(model_status)
            return BackendSolution(status, None, float("nan"), iters, elapsed, msg)
        z = np.asarray(h.getSolution().col_value)
        return BackendSolution(status, z, float(info.objective_function_value), iters, elapsed)


def solve_lp(model: LinearModel) -> BackendSolution:
    """One-shot LP solve (a fresh, cold ``HighsLP``)."""
    lp = HighsLP()
    lp.load(model)
    return lp.solve()
