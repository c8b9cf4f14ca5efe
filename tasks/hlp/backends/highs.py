"""HiGHS backend: a persistent LP with hot starts (docs/ARCHITECTURE.md "The compiled LP").

* ``load`` passes a whole new model in row-wise form (``passModel`` of arrays: faster than
  ``changeCoeff`` per entry); it discards the basis, so when the dimensions are unchanged the
  previous basis (or one the caller saved) is restored with ``setBasis``.
* ``set_costs`` and ``set_row_bounds`` change the loaded model in place; HiGHS keeps its basis.
* Presolve is off: it invalidates the basis, and it has declared feasible rank-deficient steps
  infeasible. ``threads = 1``: otherwise every ``run`` re-reads the processor topology.
  Simplex scaling is off when no coefficient and no finite bound exceeds ``LP_UNSCALED_MAX``
  (the control-loop LPs, faster so: ``taskstack bench highs``), HiGHS's own otherwise (the
  letter's ±1e6 box: unscaled, HiGHS calls bounded levels "Unbounded").
* Pricing: HiGHS's default for the small LPs, Devex for DT's folded LP (``LARGE_LP_OPTIONS``).
* Every ``solve`` is bounded by a time limit (the caller's budget, else ``LP_TIME_LIMIT``) and
  an iteration limit (``LP_ITERATION_LIMIT``): an overrun is a status, not a hang.
"""

from __future__ import annotations

import os
import sys
import time

import highspy
import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends import kept_pivots
from taskstack.hlp.backends.check_pause import CheckPause
from taskstack.hlp.backends.highs_fused import FusedLoad
from taskstack.hlp.backends.kept_basis import CheckedBasis, KeptBasis, KeptDuals
from taskstack.hlp.model import BackendSolution, BackendStatus, LinearModel, RowwiseLP, to_rowwise
from taskstack.tolerances import (
    KEPT_BASIS_MAX_ENTRIES,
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
_KEPT_FORMS = 16  # numpy forms of bases remembered (HighsLP._kept_form)

HIGHS_LARGE_MATRIX = 1e15  # HiGHS's large_matrix_value: larger coefficients are rejected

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

#: Over HIGHS_OPTIONS for the large LPs hot-started every call (DT's fold): Devex pricing.
#: HiGHS's default there, dual steepest edge, starts a hot start by computing the given basis'
#: exact edge weights (a BTRAN per row), which used up the live budget before the first
#: iteration on many more of DT's runs than Devex does, medians unchanged (docs/BENCHMARKS.md,
#: `taskstack bench highs`). On the small WLP pricing changed nothing measurable, so the small
#: LPs keep the default.
LARGE_LP_OPTIONS: dict[str, object] = {"simplex_dual_edge_weight_strategy": 1}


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


class HighsLP(FusedLoad):
    """A kept HiGHS LP: load a model, change costs/bounds, solve hot-started.

    Before HiGHS runs, the current basis is checked against the loaded numbers
    (:mod:`taskstack.hlp.backends.kept_basis`): when it is still optimal — in a control loop, most
    steps — its point is the answer and HiGHS is neither given the model nor run. So the
    model is passed to HiGHS lazily, on the first solve the check does not answer.

    Args:
        options: HiGHS options over :data:`HIGHS_OPTIONS` (benchmarks compare settings).
        check_basis: try the kept basis before running HiGHS (False: HiGHS every solve).
        pause_on_any_miss: every solve of a call counts for the pause (SLP: one LP per level,
            all of the same kind); by default only the first does (adaptive WLP's later
            solves are check LPs, off the WLP's basis by design).

    The pause: a call whose (counted) check fails makes the next calls run HiGHS directly
    until ``KEPT_BASIS_RESUME_AFTER`` calls in a row had their counted HiGHS runs take 0
    iterations. On the dual-arm sequence under the live budget the pause roughly halves SLP's
    overruns of 0.4·Ts against no pause, close to running HiGHS every solve at a much lower
    median (docs/BENCHMARKS.md).

    ``first_run_errors`` counts the solves whose first HiGHS run ended in an error status (a
    failed hot start, retried from scratch: :meth:`solve`).
    """

    def __init__(
        self,
        *,
        options: dict[str, object] | None = None,
        check_basis: bool = True,
        pause_on_any_miss: bool = False,
    ) -> None:
        self._h = highspy.Highs()
        for name, value in {**HIGHS_OPTIONS, **(options or {})}.items():
            self._h.setOptionValue(name, value)
        self.check_basis = check_basis
        self._try_check = check_basis  # reset by every load
        self.pause = CheckPause(any_solve=pause_on_any_miss)
        self._auto_scale = options is None or "simplex_scale_strategy" not in options
        self.first_run_errors = 0  # solves whose first HiGHS run ended in an error status
        # how the pivots from a refused kept basis ended, by code (kept_pivots.PIVOT_OUTCOMES)
        self._call_open = False  # FusedLoad.adopt_refused started this call (load goes on)
        self._lazy = False  # the current basis is the pivots' (_kept), its HighsBasis unbuilt
        self.pivot_outcomes = [0] * kept_pivots.PIVOT_OUTCOMES
        self._unscaled: bool | None = None  # the scaling option last set
        self._shape: tuple[int, int] | None = None
        self._rejected = False
        self._ncol = 0
        self._cols = np.zeros(0, dtype=np.int32)
        self._integrality = np.zeros(0, dtype=np.int32)
        self._model: RowwiseLP | None = None  # the loaded LP (costs, row bounds: own copies)
        self._synced = False  # HiGHS holds the loaded LP and the current basis
        self._basis: Basis | None = None  # the current basis (None: HiGHS's own, if any)
        self._kept: KeptBasis | None = None  # its numpy form, made on demand
        self._factor: CheckedBasis | None = None  # set while the last solve was the check's
        self._kept_forms: dict[int, tuple[Basis, KeptBasis]] = {}
        self._A: np.ndarray | None = None  # the loaded LP's matrix, dense (for the check)
        self._bounds = (np.zeros(0), np.zeros(0))  # (lb, ub) of [columns | rows], own copies
        self._lbub = np.zeros(1)  # the buffer they are views of, [lb | ub | 0]
        self._in_range = False
        # (starts, index, flat positions of the entries, the dense buffer)
        self._pattern: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def shape(self) -> tuple[int, int] | None:
        return self._shape

    def set_option(self, name: str, value: object) -> None:
        """Set the HiGHS option ``name`` to ``value`` from the next solve on.

        Setting ``simplex_scale_strategy`` ends the automatic choice of scaling (module
        docstring). Raises ``ValueError`` for a name or value HiGHS does not accept.
        """
        if self._h.setOptionValue(name, value) != highspy.HighsStatus.kOk:
            raise ValueError(f"HiGHS option {name!r}: cannot set it to {value!r}")
        if name == "simplex_scale_strategy":
            self._auto_scale = False

    def load(self, model: RowwiseLP | LinearModel, *, basis: Basis | None = None) -> None:
        """Take ``model``; keep a hot start if the dimensions did not change.

        Args:
            model: the LP in row-wise form (or a dense/sparse ``LinearModel``, ``H`` unused).
                Its arrays are read until the next ``load`` (costs and row bounds are copied:
                :meth:`set_costs` and :meth:`set_row_bounds` change the copies).
            basis: basis to start from; defaults to the current one when the new
                model has the same shape as the loaded one.

        A model HiGHS rejects (e.g. a coefficient ≥ 1e15) is not an exception: the next
        :meth:`solve` reports it as an ``ERROR`` status.
        """
        lp = model if isinstance(model, RowwiseLP) else to_rowwise(model)
        shape = lp.shape
        same = self._shape == shape
        if basis is None and same and not self._lazy:
            basis = self.basis()
        ncol = shape[1]
        own = self._model  # its buffers are refilled while the shape holds
        if own is None or own.c.size != ncol or own.row_lb.size != shape[0]:
            nvar = sum(shape)
            self._lbub = np.zeros(2 * nvar + 1)  # [lb | ub | 0]: what the check reads
            lb, ub = self._lbub[:nvar], self._lbub[nvar : 2 * nvar]
            own = RowwiseLP(np.zeros(ncol), lb[:ncol], ub[:ncol], lb[ncol:], ub[ncol:],
                            lp.starts, lp.index, lp.values)  # fmt: skip
            self._bounds = (lb, ub)
        lb, ub = self._bounds
        # Own copies, refilled in place: set_costs / set_row_bounds change them.
        np.copyto(own.c, lp.c)
        np.concatenate([lp.col_lb, lp.row_lb], out=lb)
        np.concatenate([lp.col_ub, lp.row_ub], out=ub)
        if own.starts is not lp.starts or own.index is not lp.index or own.values is not lp.values:
            own = own._replace(starts=lp.starts, index=lp.index, values=lp.values)
        self._model = own
        # No coefficient HiGHS rejects (≥ 1e15; costs and bounds it reads as infinite, the
        # check itself refuses). One dot product: a NaN fails it too.
        self._in_range = bool(lp.values @ lp.values < HIGHS_LARGE_MATRIX**2)
        self._shape = shape
        self._synced = False
        self._rejected = False
        self._factor = None
        self._A = None
        # A call the fused step opened (its check and pivots failed) goes on straight to HiGHS.
        paused = True if self._call_open else self.pause.new_call()
        self._call_open = False
        self._try_check = (self.check_basis and not paused
                           and shape[0] * shape[1] <= KEPT_BASIS_MAX_ENTRIES)  # fmt: skip
        if basis is not None and basis.valid and same:
            if basis is not self._basis:
                self._basis, self._kept, self._lazy = basis, None, False
        elif not (self._lazy and same):  # (the pivots' basis stays, its HighsBasis unbuilt)
            self._basis, self._kept, self._lazy = None, None, False

    def _sync(self) -> None:
        """Pass the loaded LP (and the current basis) to HiGHS, if it does not hold them."""
        if self._synced or self._model is None:
            return
        lp = self._model
        nrow, ncol = lp.shape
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
        self._synced = True
        self._rejected = status == highspy.HighsStatus.kError
        if self._rejected:
            self._basis, self._kept, self._lazy = None, None, False
            return
        self._ncol = ncol
        if self._basis is not None or self._lazy:
            self._h.setBasis(self.basis())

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
        assert self._model is not None
        np.copyto(self._model.c, c)
        self._factor = None
        if self._synced:
            self._h.changeColsCost(self._ncol, self._cols, self._model.c)

    def set_row_bounds(self, rows: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        """Change the bounds of ``rows`` (basis kept)."""
        assert self._model is not None
        rows = np.asarray(rows, dtype=np.int32)
        if rows.size:
            lb, ub = np.asarray(lb, float), np.asarray(ub, float)
            self._model.row_lb[rows] = lb
            self._model.row_ub[rows] = ub
            self._factor = None
            if self._synced:
                self._h.changeRowsBounds(rows.size, rows, lb, ub)

    def row_duals(self) -> np.ndarray:
        """Row duals of the last optimal solve (HiGHS's sign convention: ∂objective/∂bound)."""
        if self._factor is not None:
            return self._factor.y.copy()
        return np.array(self._h.getSolution().row_dual)

    def basis(self) -> Basis:
        """The current basis (to restore later with ``set_basis``; do not modify it)."""
        if self._basis is None and self._lazy:  # the pivots' basis, as HiGHS takes it
            assert self._kept is not None and self._model is not None
            basis = kept_pivots.highs_basis(self._kept.status, self._model.shape[1])
            if len(self._kept_forms) >= _KEPT_FORMS:
                del self._kept_forms[next(iter(self._kept_forms))]
            self._kept_forms[id(basis)] = (basis, self._kept)
            self._basis, self._lazy = basis, False
        if self._basis is None:
            self._basis = self._h.getBasis()
        return self._basis

    def basic_variables(self) -> np.ndarray | None:
        """The current basis as HiGHS orders it: column ``j`` as ``j``, row ``r`` as ``−1 − r``
        (None when HiGHS has no factored basis)."""
        if self._factor is not None and self._kept is not None:
            return self._kept.basic_variables
        self._sync()
        status, basic = self._h.getBasicVariables()
        return np.asarray(basic) if status == highspy.HighsStatus.kOk else None

    def btran(self, rhs: np.ndarray) -> np.ndarray | None:
        """``y = B⁻ᵀ rhs`` with the current factored basis ``B`` (``rhs`` in basis order, see
        :meth:`basic_variables`): for the basic costs of an objective, its row duals."""
        rhs = np.ascontiguousarray(rhs, dtype=float)
        if self._factor is not None and self._kept is not None and self._model is not None:
            if self._A is None:
                self._A = self._dense_matrix(self._model)
            return self._kept.btran(self._A, self._factor, rhs)
        self._sync()
        status, y = self._h.getBasisTransposeSolve(rhs)
        return np.asarray(y) if status == highspy.HighsStatus.kOk else None

    def kept_duals(self) -> KeptDuals | None:
        """The basis of the last solve in the kept-basis check's form (its statuses and its
        factor's reduced costs), or None when HiGHS answered that solve."""
        lp = self._model
        if self._factor is None or self._kept is None or lp is None:
            return None
        return KeptDuals(self._kept, self._A, self._factor, (lp.starts, lp.index, lp.values))

    def set_basis(self, basis: Basis) -> None:
        if basis.valid and basis is not self._basis:
            self._basis, self._kept, self._factor = basis, None, None
            self._lazy = False
            if self._synced:
                self._h.setBasis(basis)

    def solve(self, *, time_limit_s: float | None = None) -> BackendSolution:
        """The optimum from the current basis: the kept basis if it is still optimal
        (:mod:`taskstack.hlp.backends.kept_basis`), else a HiGHS run from it.

        Args:
            time_limit_s: budget of this solve (retry included) [s]; ``LP_TIME_LIMIT`` if None.

        A run that ends in an error status (HiGHS "Not Set", "Unknown", "Solve error": seen
        after hot starts from a stale basis and on badly scaled LPs), or "unbounded" for an
        objective the column bounds bound below, is retried once from scratch with the
        primal simplex, within what is left of the budget.
        """
        budget = LP_TIME_LIMIT if time_limit_s is None else time_limit_s
        if budget <= 0.0:
            return BackendSolution(BackendStatus.TIME_LIMIT, None, float("nan"), 0, 0.0,
                                   "time limit")  # fmt: skip
        t0 = time.perf_counter()
        counts = self.pause.counts()
        if self._try_check and (self._basis is not None or self._lazy):
            checked = self._check()
            if checked is not None:
                self._factor = checked
                return BackendSolution(BackendStatus.OPTIMAL, checked.z, checked.objective, 0,
                                       time.perf_counter() - t0, kept_basis=True)  # fmt: skip
            pivoted = self._pivot(t0, budget)  # dual simplex pivots from it, checked alike
            if pivoted is not None:
                return pivoted
            # The LP moved off its basis: its next solves (until the next load) are HiGHS's,
            # whose hot start is then one pass of the model away (measured: SLP in transients).
            self._try_check = False
            self.pause.missed(counts)
        self._sync()
        self._factor = None
        if self._rejected:
            msg = "HiGHS rejected the model (a coefficient or bound out of its range)"
            return BackendSolution(BackendStatus.ERROR, None, float("nan"), 0, 0.0, msg)
        sol = self._run(budget - (time.perf_counter() - t0))
        self.first_run_errors += sol.status == BackendStatus.ERROR
        if sol.status in _RETRYABLE or (sol.status == BackendStatus.UNBOUNDED
                                        and self._bounded_below()):  # fmt: skip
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
        self._basis, self._kept = None, None  # HiGHS's, read when asked for
        self._lazy = False
        if counts:
            self.pause.ran(sol.iterations if sol.status == BackendStatus.OPTIMAL else 1)
        return sol

    def _pivot(self, t0: float, budget: float) -> BackendSolution | None:
        """The optimum by dual simplex pivots from the kept basis the check refused
        (:mod:`taskstack.hlp.backends.kept_pivots`), accepted only by the same check, as many
        as ``budget`` [s] affords; None when they do not end there (then HiGHS runs from the
        kept basis, as without them)."""
        kern = kernels.compiled() if kept_pivots.enabled() else None
        lp, kept = self._model, self._kept
        if kern is None or lp is None or kept is None or not kept.usable or not self._in_range:
            return None
        cap = kept_pivots.pivot_cap(lp.shape[0], budget - (time.perf_counter() - t0))
        if cap < 1:
            return None
        code, _, done = kept_pivots.pivot_kept(kern, lp, kept, self._lbub, cap)
        self.pivot_outcomes[code] += 1
        if done is None:
            return None
        # The HighsBasis of its statuses is made when HiGHS or a caller needs it (basis()).
        self._basis, self._kept, self._factor = None, done.kept, done.factor
        self._lazy = True
        return BackendSolution(BackendStatus.OPTIMAL, done.factor.z, done.factor.objective,
                               done.pivots, time.perf_counter() - t0, kept_basis=True,
                               kept_pivots=True)  # fmt: skip

    def _bounded_below(self) -> bool:
        """The loaded objective is bounded below by the column bounds alone (every positive
        cost on a column bounded below, every negative one on a column bounded above): then
        "unbounded" is a numerical failure (seen once in 200 random SLP levels), not an
        answer."""
        lp = self._model
        assert lp is not None
        c, lo, hi = lp.c, lp.col_lb, lp.col_ub
        return not (((c > 0.0) & (lo == -np.inf)) | ((c < 0.0) & (hi == np.inf))).any()

    def _check(self) -> CheckedBasis | None:
        """The kept basis checked against the loaded LP (None: not optimal, or not checked)."""
        lp = self._model
        assert lp is not None and (self._basis is not None or self._lazy)
        if not self._in_range:
            return None  # HiGHS rejects the model
        if self._kept is None:
            self._kept = self._kept_form(self._basis)
        if not self._kept.usable:
            return None
        if self._A is None and not kernels.enabled():  # (the kernel reads the CSR arrays)
            self._A = self._dense_matrix(lp)
        return self._kept.check(self._A, lp.c, *self._bounds, bounds=self._lbub,
                                csr=(lp.starts, lp.index, lp.values))  # fmt: skip

    def _kept_form(self, basis: Basis) -> KeptBasis:
        """The numpy form of ``basis``, remembered for the last few basis objects (SLP keeps
        one per level and sets each again every call)."""
        hit = self._kept_forms.get(id(basis))
        if hit is not None and hit[0] is basis:
            return hit[1]
        kept = KeptBasis(np.array(basis.col_status, dtype=np.int8),
                         np.array(basis.row_status, dtype=np.int8))  # fmt: skip
        if len(self._kept_forms) >= _KEPT_FORMS:
            del self._kept_forms[next(iter(self._kept_forms))]
        self._kept_forms[id(basis)] = (basis, kept)  # the basis held: its id stays unique
        return kept

    def _dense_matrix(self, lp: RowwiseLP) -> np.ndarray:
        """``A`` of the row-wise LP, dense: one buffer per pattern, its entries rewritten (the
        zeros stay; the same memory every step). It holds the last loaded LP's values."""
        pat = self._pattern
        if pat is None or pat[0] is not lp.starts or pat[1] is not lp.index \
                or pat[3].shape != lp.shape:  # fmt: skip
            counts = np.diff(np.append(lp.starts, lp.values.size))
            rows = np.repeat(np.arange(lp.shape[0]), counts)
            flat = rows * lp.shape[1] + lp.index  # the entries' flat positions
            pat = (lp.starts, lp.index, flat, np.zeros(lp.shape))
            self._pattern = pat
        A = pat[3]
        A.put(pat[2], lp.values)
        return A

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
