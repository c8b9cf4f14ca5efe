"""The weighted LP's step when its kept basis answers, in one compiled call.

Most control steps of a WLP (ℓ1 or no regularisation) leave the last optimal basis optimal.
Then the call is: the soft rows refreshed, eq. 8's weights, the cost vector, the check of the
kept basis (:mod:`taskstack.hlp.backends.kept_basis`), adaptive WLP's level proofs and the
result's violations — which :class:`KeptWLPStep` does in one kernel
(:mod:`taskstack.hlp.kernels._wlp`). Its numbers are the unfused path's but for the soft rows'
norms, which it sums in a loop (``KERNEL_MATCH_RELATIVE``; tests/hlp/test_wlp_fused.py). When
the basis is refused, the pivots from it answer (``HighsLP.adopt_refused``); when they do not
(or the step does not fit the compiled LP) the call goes the unfused way from where it stopped.
"""

from __future__ import annotations

import time

import numpy as np
from taskstack.hlp.backends.highs import HIGHS_LARGE_MATRIX, HighsLP
from taskstack.hlp.backends.kept_basis import CheckedBasis
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.basis_proof import kept_basis_proves_levels
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.settings import RateBounds
from taskstack.tolerances import (
    ADAPT_BASIS_DUAL_TOL,
    ADAPT_IMPROVEMENT,
    ADAPT_IMPROVEMENT_REL,
    KEPT_BASIS_RESIDUAL_REL,
    LP_DUAL_FEASIBILITY,
    LP_PRIMAL_FEASIBILITY,
    WLP_MAX_WEIGHT,
    ZERO_ROW_NORM,
)

_HUGE = 1e20  # HiGHS's infinite bound and cost (as the check has it)
_NO_RATE = np.zeros(0)
UNTOUCHED, REFRESHED, ANSWERED = 0, 1, 2  # what KeptWLPStep.solve did
_TOLS = (ZERO_ROW_NORM, WLP_MAX_WEIGHT, LP_PRIMAL_FEASIBILITY, LP_DUAL_FEASIBILITY, _HUGE,
         HIGHS_LARGE_MATRIX, KEPT_BASIS_RESIDUAL_REL)  # fmt: skip


class KeptWLPStep:
    """The fused step's buffers for one compiled LP (``el``) and its kept HiGHS LP (``lp``):
    what the kernel writes the factor, duals, weights and violations into. ``proofs``
    (adaptive WLP): an answer also needs every violated level's check proved by its basis.

    The factor of an answered step (``HighsLP``'s, until its next load) lives in these
    buffers: the next step overwrites it, as HiGHS's own next load discards its factor.
    After an answered :meth:`solve`: ``x``, ``violations``, ``hard_violation``, ``weights``
    ``solver_time_s`` (the kernel's call: refresh, check and report included, and the pivots)
    [s] and ``iterations`` (pivots); ``answered`` counts those steps.
    """

    def __init__(self, el: ElasticLP, lp: HighsLP, *, proofs: bool = False) -> None:
        self.el, self.lp, self.proofs = el, lp, proofs
        nrow, ncol = el.shape
        p = el.p
        self._u = np.zeros(nrow + ncol)
        self._y = np.zeros(nrow)
        self._lu = np.zeros(nrow * nrow)
        self._piv = np.zeros(nrow, dtype=np.int32)
        self._open = np.zeros(nrow + ncol)
        self._eps = np.zeros(p)
        self._viol = np.zeros(p)
        self._mins = np.zeros(p)
        self._nrm = np.zeros(el.soft_norms.size)
        self._seg_sum = np.zeros(el.fused_segments)
        out = (self._u, self._y, self._lu, self._piv, self._open, self._eps, self._viol,
               self._mins, self._nrm, self._seg_sum)  # fmt: skip
        proof = (proofs, ADAPT_IMPROVEMENT, ADAPT_IMPROVEMENT_REL, ADAPT_BASIS_DUAL_TOL)
        self._tail = (*el.fused_static(), *out, *_TOLS, *proof)
        self._z = self._u[:ncol]
        self._factors: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # k → (lu, piv) views
        self.x: np.ndarray | None = None
        self.violations: list[float] = []
        self.hard_violation = float("nan")
        self.weights: tuple[float, ...] = ()
        self.solver_time_s = 0.0
        self.answered = 0  # steps answered so far
        self.iterations = 0  # pivots of the last answered step (0: the kept basis held)
        self.proved = 0  # adaptive WLP's level checks proved by the last answered step

    @property
    def eps(self) -> np.ndarray:
        """The weights of the last answered step (a buffer: read before the next step)."""
        return self._eps

    def _factor(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        hit = self._factors.get(k)
        if hit is None:
            hit = self._factors[k] = (self._lu[: k * k].reshape(k, k), self._piv[:k])
        return hit

    def solve(
        self,
        gammas: np.ndarray,
        problem: HierarchicalProblem,
        rate_bounds: RateBounds | None,
        deadline: float | None = None,
    ) -> int:
        """The fixed-γ WLP step of ``problem`` answered by the kept basis, if it holds, or by
        the pivots from it (``HighsLP.adopt_refused``); with ``proofs``, only when that basis
        also proves every violated level's check.

        Args:
            gammas: γ per LP level.
            problem: this step (the object ``el`` was last refreshed for).
            rate_bounds: this step's rate box.
            deadline: the call's ``perf_counter`` instant the pivots must end by (None: the
                default limit).

        Returns:
            :data:`ANSWERED` (the answer is in this object's fields), :data:`REFRESHED`
            (``el`` holds the step: solve it the usual way) or :data:`UNTOUCHED` (nothing
            written: refresh as usual).
        """
        from taskstack.hlp.kernels import _wlp  # loaded with the kernels (the caller checked)

        el, lp = self.el, self.lp
        if el.Q is not None:
            return UNTOUCHED
        target = lp.kept_check_target(el.shape, el.csr())
        if target is None:
            return UNTOUCHED
        if not el.fused_ready(problem):
            return UNTOUCHED
        kept, c, lbub = target
        soft, (A_h, lb_h, ub_h) = problem.stacked, problem.hard
        rate = (False, _NO_RATE, _NO_RATE) if rate_bounds is None else (True, *rate_bounds.box())
        t0 = time.perf_counter()
        if deadline is not None and t0 >= deadline:
            return UNTOUCHED  # no time left for a solve: the unfused path reports the limit
        code, k, obj, worst, x, proved = _wlp.wlp_kept_step(
            soft.A, soft.lb, soft.ub, A_h, lb_h, ub_h, problem.x_lb, problem.x_ub,
            *rate, gammas, c, lbub, *kept.check_arrays(), *self._tail,
        )  # fmt: skip
        spent = time.perf_counter() - t0
        if code == _wlp.MISFIT:
            return UNTOUCHED
        el.fused_done(soft, self._nrm, self._seg_sum, self._mins[: self._seg_sum.size])
        if code == _wlp.REJECTED:
            return self._pivoted(deadline, spent)
        if code != _wlp.ANSWERED:
            return REFRESHED
        lu, piv = self._factor(k)
        lp.adopt_checked(CheckedBasis(self._z, self._y, obj, lu, piv, self._open))
        self.x, self.hard_violation, self.solver_time_s, self.proved = x, worst, spent, proved
        self.iterations = 0
        self.violations = self._viol.tolist()
        self.weights = tuple(self._eps.tolist())
        self.answered += 1
        return ANSWERED

    def _pivoted(self, deadline: float | None, spent: float) -> int:
        """After the kernel refused the kept basis: the pivots from it, the answer reported
        here (``REFRESHED`` when they do not end at an optimal basis)."""
        sol = self.lp.adopt_refused(deadline)
        if sol is None or sol.z is None:
            return REFRESHED
        el = self.el
        proved = 0
        if self.proofs:  # adaptive WLP: its level checks proved from the pivoted basis
            kept = self.lp.kept_duals()
            fast = None if kept is None else kept_basis_proves_levels(
                el, kept, el.level_values(kept.factor.z), self._eps
            )  # fmt: skip
            if fast is None or fast[0] >= 0:
                return REFRESHED
            proved = fast[1]
        x = sol.z[: el.n].copy()
        report = el.report_values(x, True)
        if report is None or not report[0]:
            return REFRESHED  # (not finite: the unfused path reports it)
        self.x, self.violations, self.hard_violation = x, report[1].tolist(), report[2]
        self.solver_time_s, self.iterations = spent + sol.solver_time_s, sol.iterations
        self.proved = proved
        self.weights = tuple(self._eps.tolist())
        self.answered += 1
        return ANSWERED
