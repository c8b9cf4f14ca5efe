"""One entry point for every method: ``Solver`` (persistent) and ``solve`` (one-shot).

What persists in a ``Solver`` between calls (the hot start of a control loop):

* the compiled elastic LP (:class:`taskstack.hlp.elastic.ElasticLP`), refreshed in place while
  the problem keeps its structure, compiled anew otherwise (``plan_builds``);
* ``wlp``, ``wlp-adaptive``, ``dt``: one HiGHS model reloaded with the last optimal basis
  (adaptive WLP also keeps γ per level name); ``slp``: one basis per level;
* ``hqp`` and every ℓ2 step: QPs warm-started from their last result.

Methods are built from :data:`METHODS` (method → builder) unless one is given. Every call is
bounded: ``time_limit_s`` is shared by all the solves of the call; an overrun ends it with
``Status.TIME_LIMIT`` and no ``x``. A new method or regularisation needs a new ``Solver``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.diagnose import conflicting_set
from taskstack.hlp.elastic import REGULARIZATION_LEVEL, ElasticLP
from taskstack.hlp.hard import HardInfeasible
from taskstack.hlp.methods.adaptive import AdaptiveWLP
from taskstack.hlp.methods.common import Outcome, Tally
from taskstack.hlp.methods.dt import DualityTrickLP
from taskstack.hlp.methods.hqp import LexLeastSquares
from taskstack.hlp.methods.slp import SequentialLP
from taskstack.hlp.methods.wlp import WeightedLP
from taskstack.hlp.methods.wlp_fused import ANSWERED, REFRESHED, UNTOUCHED, KeptWLPStep
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.result import SolveResult, Status, Verification
from taskstack.hlp.rows import RowRef
from taskstack.hlp.settings import Method, QPBackend, RateBounds, Regularization, SolverSettings
from taskstack.hlp.weights import DEFAULT_ADAPTIVE_GAMMA0, DEFAULT_GAMMA

_STATUS = {
    BackendStatus.OPTIMAL: Status.OPTIMAL,
    BackendStatus.INFEASIBLE: Status.INFEASIBLE_HARD,
    BackendStatus.UNBOUNDED: Status.UNBOUNDED,
    BackendStatus.ITERATION_LIMIT: Status.ITERATION_LIMIT,
    BackendStatus.TIME_LIMIT: Status.TIME_LIMIT,
    BackendStatus.ERROR: Status.SOLVER_ERROR,
}


MethodImpl = WeightedLP | AdaptiveWLP | SequentialLP | DualityTrickLP | LexLeastSquares


class MethodImplementation(Protocol):
    """What a ``Solver`` runs each call: a kept method object solving the compiled LP."""

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        """The answer for ``el`` this call; every backend solve is added to ``tally``."""
        ...


def _wlp(s: SolverSettings, pin: bool, kept_basis: bool) -> MethodImpl:
    gamma = DEFAULT_GAMMA if s.gamma is None else s.gamma
    return WeightedLP(gamma=gamma, qp_backend=s.qp_backend, kept_basis=kept_basis)


def _wlp_adaptive(s: SolverSettings, pin: bool, kept_basis: bool) -> MethodImpl:
    g0 = DEFAULT_ADAPTIVE_GAMMA0 if s.gamma is None else s.gamma
    return AdaptiveWLP(gamma0=g0, pin=pin, qp_backend=s.qp_backend, kept_basis=kept_basis)


def _slp(s: SolverSettings, pin: bool, kept_basis: bool) -> MethodImpl:
    return SequentialLP(qp_backend=s.qp_backend, kept_basis=kept_basis)


def _dt(s: SolverSettings, pin: bool, kept_basis: bool) -> MethodImpl:
    return DualityTrickLP(qp_backend=s.qp_backend)


def _hqp(s: SolverSettings, pin: bool, kept_basis: bool) -> MethodImpl:
    return LexLeastSquares(qp_backend=s.qp_backend)


# Method → builder of its kept implementation (settings, adaptive_pin, kept_basis).
METHODS: dict[Method, Callable[[SolverSettings, bool, bool], MethodImpl]] = {
    Method.SLP: _slp,
    Method.WLP: _wlp,
    Method.WLP_ADAPTIVE: _wlp_adaptive,
    Method.DT: _dt,
    Method.HQP: _hqp,
}


class Solver:
    """A persistent hierarchical solver.

    Args:
        method: ``slp``, ``wlp``, ``wlp-adaptive``, ``dt`` or ``hqp``.
        regularization: ``none``, ``l1`` (rows ``x = 0`` last) or ``l2`` (``½ xᵀQx``).
        gamma: γ for levels whose document gives none (fixed WLP: the γ; adaptive: the
            starting γ). Defaults: ``DEFAULT_GAMMA``, ``DEFAULT_ADAPTIVE_GAMMA0``.
        l2_Q: ``Q`` of the ℓ2 term (identity when None).
        qp_backend: the QP solver of ``hqp`` and of the ℓ2 steps (``daqp`` or ``proxsuite``).
        time_limit_s: default budget of one call [s] (None: each solve's own limit).
        adaptive_pin: adaptive WLP pins verified levels after a failure (exact);
            False is the letter's plain γ-raising loop.
        kept_basis: check the last optimal basis before running HiGHS
            (:mod:`taskstack.hlp.backends.kept_basis`); False runs HiGHS for every LP solve
            (benchmarks compare the two; the answers are the same LP optima).
        settings: method, regularisation, QP backend and γ as one
            :class:`~taskstack.hlp.settings.SolverSettings` (then those four keywords must
            be left out); :meth:`from_settings` says the same.
        implementation: the method object to run instead of the one :data:`METHODS` builds
            (a variant to compare, e.g. ``DualityTrickLP(fallback=False)``); ``method``
            still labels the results, ``adaptive_pin`` and ``kept_basis`` are then unused.

    Raises:
        ValueError: an unknown method, regularisation or backend (what exists is listed).
    """

    def __init__(
        self,
        method: Method | str = Method.WLP,
        *,
        regularization: Regularization | str = Regularization.NONE,
        gamma: float | None = None,
        l2_Q: np.ndarray | None = None,
        qp_backend: QPBackend | str = QPBackend.DAQP,
        time_limit_s: float | None = None,
        adaptive_pin: bool = True,
        kept_basis: bool = True,
        settings: SolverSettings | None = None,
        implementation: MethodImplementation | None = None,
    ) -> None:
        if settings is None:
            settings = SolverSettings(method, regularization, qp_backend, gamma)
        elif (method, regularization, qp_backend, gamma) != (
            Method.WLP, Regularization.NONE, QPBackend.DAQP, None
        ):  # fmt: skip
            raise TypeError("give either settings or method/regularization/qp_backend/gamma")
        self.settings = settings
        self.method = settings.method
        self.regularization = settings.regularization
        self.qp_backend = settings.qp_backend
        self._labels = (self.method.value, self.regularization.value)  # (enum .value: ~1 µs)
        self.l2_Q = l2_Q
        self.time_limit_s = time_limit_s
        self.plan_builds = 0  # compilations of the elastic LP (1 when the structure holds)
        self._calls = 0  # calls so far, counted to 2
        self._plan: ElasticLP | None = None
        self._names: tuple[HierarchicalProblem, tuple[str, ...]] | None = None
        build = METHODS.get(self.method)
        if build is None:  # pragma: no cover - every Method has a builder
            raise ValueError(f"method: no solver for {self.method!r}; methods: "
                             f"{', '.join(m.value for m in METHODS)}")  # fmt: skip
        self._impl: MethodImplementation = (
            build(settings, adaptive_pin, kept_basis) if implementation is None else implementation
        )
        self._fused: KeptWLPStep | None = None
        # A fixed-γ WLP without ℓ2 takes the fused kept-basis step when it applies; so does
        # adaptive WLP, when that basis also proves every level check.
        self._fusable = (
            isinstance(self._impl, (WeightedLP, AdaptiveWLP))
            and self.l2_Q is None
            and (self.regularization != Regularization.L2)
        )

    @classmethod
    def from_settings(cls, settings: SolverSettings, **options: Any) -> Solver:
        """A solver for ``settings``; ``options`` are the other keywords of the constructor
        (``l2_Q``, ``time_limit_s``, ``adaptive_pin``, ``kept_basis``, ``implementation``)."""
        return cls(settings=settings, **options)

    @property
    def compiled_lp(self) -> ElasticLP | None:
        """The elastic LP of the last call (None before the first, or after a failed build)."""
        return self._plan

    @property
    def implementation(self) -> MethodImplementation:
        """The method object this solver runs (built from :data:`METHODS`, or the one given)."""
        return self._impl

    @property
    def highs_lp(self) -> HighsLP | None:
        """The kept HiGHS LP of an LP method (None for ``hqp``): read-only access for
        benchmarks and diagnostics; the solver owns it."""
        lp = getattr(self._impl, "_lp", None)
        return lp if isinstance(lp, HighsLP) else None

    def solve(
        self,
        problem: HierarchicalProblem,
        *,
        rate_bounds: RateBounds | None = None,
        time_limit_s: float | None = None,
    ) -> SolveResult:
        """Solve ``problem``; see ``SolveResult`` for what comes back.

        Args:
            problem: the hierarchy of this call.
            rate_bounds: a rate box on x for this call.
            time_limit_s: budget of this call [s] (default: the Solver's).
        """
        t0 = time.perf_counter()
        if self._calls < 2:  # a solver called again: worth the kernels (one-shot: numpy)
            self._calls += 1
            if self._calls == 2:
                kernels.want()
        budget = self.time_limit_s if time_limit_s is None else time_limit_s
        names = self._level_names(problem)
        el = None
        if self._fusable and (budget is None or budget > 0.0) and kernels.compiled() is not None:
            deadline = None if budget is None else t0 + budget
            done = self._kept_step(problem, rate_bounds, deadline)
            if done == ANSWERED:
                return self._kept_report(names, t0)
            if done == REFRESHED:
                el = self._plan
        tally = Tally(deadline=None if budget is None else t0 + budget)
        try:
            if el is None:
                el = self._refresh(problem, rate_bounds)
        except HardInfeasible as err:
            out = Outcome(BackendStatus.INFEASIBLE, None, str(err))
            return self._report(problem, names, out, tally, t0, rows=err.rows)
        except (ValueError, FloatingPointError) as err:  # numbers the LP cannot hold
            self._plan = None
            out = Outcome(BackendStatus.ERROR, None, f"cannot build the LP: {err}")
            return self._report(problem, names, out, tally, t0, rows=[])
        try:
            out = self._impl.solve(el, tally)
        except Exception as err:  # a solver library raising is a failed solve, not a crash
            out = Outcome(BackendStatus.ERROR, None, f"{type(err).__name__}: {err}")
        rows: list[RowRef] = []
        if out.status in (BackendStatus.INFEASIBLE, BackendStatus.ITERATION_LIMIT):
            # QP solvers may only run out of iterations on an infeasible hard level.
            found = conflicting_set(problem, rate_bounds)
            if found is not None and found.rows:
                rows = list(found.rows)
                msg = f"hard level infeasible; conflicting: {', '.join(map(str, rows))}"
                out = out._replace(status=BackendStatus.INFEASIBLE, message=msg)
            elif found is not None and out.status == BackendStatus.INFEASIBLE:
                note = "the hard level is feasible: numerical failure"
                out = out._replace(status=BackendStatus.ERROR, message=f"{out.message} ({note})")
        return self._report(problem, names, out, tally, t0, rows=rows, el=el)

    def _kept_step(
        self, problem: HierarchicalProblem, rate_bounds: RateBounds | None, deadline: float | None
    ) -> int:
        """The fused kept-basis step of a fixed-γ WLP (:mod:`.methods.wlp_fused`): what it did."""
        plan, impl = self._plan, self._impl
        if plan is None or not isinstance(impl, (WeightedLP, AdaptiveWLP)):
            return UNTOUCHED
        fused = self._fused
        if fused is None or fused.el is not plan:
            fused = self._fused = KeptWLPStep(plan, impl.lp,
                                              proofs=isinstance(impl, AdaptiveWLP))  # fmt: skip
        try:
            done = fused.solve(impl.level_gammas(plan), problem, rate_bounds, deadline)
        except Exception:  # (HardInfeasible, a kernel raising): the unfused path reports it
            return UNTOUCHED
        if done == ANSWERED and isinstance(impl, AdaptiveWLP):  # its checks proved there
            impl.basis_proofs += fused.proved
        return done

    def _kept_report(self, names: tuple[str, ...], t0: float) -> SolveResult:
        """:meth:`_report` of a step the fused kernel answered (its figures computed there)."""
        plan, impl, fused = self._plan, self._impl, self._fused
        assert plan is not None and isinstance(impl, (WeightedLP, AdaptiveWLP))
        assert fused is not None
        verified = Verification.VERIFIED if isinstance(impl, AdaptiveWLP) else None
        return SolveResult._kept_basis_answer(
            self._labels, fused.x, names, tuple(fused.violations), fused.hard_violation,
            fused.solver_time_s, time.perf_counter() - t0, fused.weights,
            tuple(impl.level_gammas(plan).tolist()), plan.lp_size, verified, fused.iterations,
        )  # fmt: skip

    def _level_names(self, problem: HierarchicalProblem) -> tuple[str, ...]:
        """The result's level names (regularisation last), kept for the last problem object
        (frozen: a control loop refills one every step)."""
        kept = self._names
        if kept is None or kept[0] is not problem:
            names = [lv.name for lv in problem.levels]
            if self.regularization != Regularization.NONE:
                names.append(REGULARIZATION_LEVEL)
            kept = self._names = (problem, tuple(names))
        return kept[1]

    def _refresh(self, problem: HierarchicalProblem, rate_bounds: RateBounds | None) -> ElasticLP:
        """The compiled LP refreshed for ``problem`` (compiled anew when it does not fit)."""
        plan = self._plan
        if plan is not None and plan.refresh(problem, rate_bounds):
            return plan
        self._plan = None  # a failed refresh leaves it half-written
        plan = ElasticLP(problem, regularization=self.regularization, rate_bounds=rate_bounds,
                         l2_Q=self.l2_Q, grow_from=plan,
                         lp_values=self.method != Method.HQP)  # fmt: skip
        self._plan = plan
        self.plan_builds += 1
        return plan

    def _report(
        self,
        problem: HierarchicalProblem,
        names: tuple[str, ...],
        out: Outcome,
        tally: Tally,
        t0: float,
        *,
        rows: list[RowRef],
        el: ElasticLP | None = None,
    ) -> SolveResult:
        x = out.x if out.status == BackendStatus.OPTIMAL else None
        if (x is not None and out.violations is not None and out.hard_violation is not None
                and out.weights is None and out.gammas is None):  # fmt: skip
            # the method measured the report at its (finite) x already (hqp's kernel)
            return SolveResult._measured_answer(
                self._labels, x, names, out.violations, out.hard_violation, tally.solves,
                tally.iterations, tally.solver_time_s, time.perf_counter() - t0,
                out.verification, tally.lp_size, out.message, tally.kept_basis,
            )  # fmt: skip
        # The elastic LP holds every level's rows already: one pass (one compiled call).
        kept = None if x is None or el is None else el.report_values(x, out.hard_violation is None)
        if x is not None and (
            not kept[0] if kept is not None else np.count_nonzero(np.isfinite(x)) < x.size
        ):
            x, out = None, out._replace(status=BackendStatus.ERROR, message="non-finite x")
        if x is None or el is None:
            viol = tuple(float("nan") for _ in names)
            hard = float("nan")
        elif kept is not None:
            v = kept[1].tolist()
            if self.regularization == Regularization.L2:
                v.append(el.l2_value(x))
            viol = tuple(v)
            hard = kept[2] if out.hard_violation is None else out.hard_violation
        else:
            v = el.violations_at(x).tolist()
            if self.regularization == Regularization.L2:
                v.append(el.l2_value(x))
            viol = tuple(v)
            hard = out.hard_violation
            if hard is None:
                hard = el.hard_violation_at(x)
        return SolveResult._of(
            status=_STATUS[out.status],
            method=self._labels[0],
            regularization=self._labels[1],
            x=x,
            level_names=names,
            violations=viol,
            hard_violation=hard,
            solves=tally.solves,
            iterations=tally.iterations,
            solver_time_s=tally.solver_time_s,
            wall_time_s=time.perf_counter() - t0,
            weights=None if out.weights is None else tuple(out.weights.tolist()),
            gammas=None if out.gammas is None else tuple(out.gammas.tolist()),
            verification=out.verification,
            infeasible_rows=tuple(rows),
            lp_size=tally.lp_size,
            message=out.message,
            kept_basis_solves=tally.kept_basis,
        )


def solve(
    problem: HierarchicalProblem,
    *,
    method: Method | str = Method.WLP,
    regularization: Regularization | str = Regularization.NONE,
    gamma: float | None = None,
    rate_bounds: RateBounds | None = None,
    l2_Q: np.ndarray | None = None,
    time_limit_s: float | None = None,
    settings: SolverSettings | None = None,
) -> SolveResult:
    """Solve once with a fresh (cold) solver. Use ``Solver`` in a loop."""
    if settings is None:
        settings = SolverSettings(method, regularization, gamma=gamma)
    return Solver(settings=settings, l2_Q=l2_Q).solve(
        problem, rate_bounds=rate_bounds, time_limit_s=time_limit_s
    )
