"""Adaptive weighted LP (letter §III-B), made exact.

Each call solves the WLP once, then checks it level by level, top down. A level
``i`` with a violation is checked by one hot-started LP on the same model:

    min  v_i(x)   s.t.  v_k(x) ≤ v_k(x_wlp)  for k < i        (sum rows bounded)

The basis proof, the repair and the persistent γ: :class:`AdaptiveWLP`.
"""

from __future__ import annotations

import math

import numpy as np
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.qp import make_qp
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.basis_proof import basis_proves_level, kept_basis_proves_levels
from taskstack.hlp.methods.common import Outcome, PlanKept, Tally, failed, kept_bound
from taskstack.hlp.methods.highs_basis import HighsBasisFactor, highs_basis_proves_levels
from taskstack.hlp.methods.l2 import l2_step
from taskstack.hlp.methods.slp import SequentialLP
from taskstack.hlp.methods.wlp import level_weights
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import QPBackend
from taskstack.hlp.weights import DEFAULT_ADAPTIVE_GAMMA0
from taskstack.tolerances import (
    ADAPT_GAMMA_FACTOR,
    ADAPT_IMPROVEMENT,
    ADAPT_IMPROVEMENT_REL,
    ADAPT_MAX_ITER,
    ADAPT_MAX_WEIGHT_SPAN,
)


class AdaptiveWLP:
    """Persistent adaptive WLP: kept HiGHS model, γ per level name.

    started from the WLP's optimal basis; when the WLP answer is right this takes few or no pivots
    — and usually no solve at all: the WLP basis itself is tried first as the proof
    (:mod:`taskstack.hlp.methods.basis_proof`, one BTRAN and a sign test of reduced costs). Levels
    above ``i`` were already checked or are unviolated, so a check that finds no better ``v_i``
    proves level ``i`` optimal, and passing all checks proves the WLP answer lexicographically
    optimal (the last level needs no check: with every higher level at its optimum the weighted
    objective makes it optimal). A check that finds a better ``v_i`` is a *hierarchy failure*: γ_i
    is raised (kept for later calls: the failure is likely to recur), and — unlike the letter,
    which only re-solves with the raised γ — levels ``≤ i`` are pinned at their verified optima
    through their sum rows so the re-solve cannot fail there again. ``pin=False`` gives the
    letter's plain γ-raising loop. If the budget runs out, SLP finishes the call (as it does when a
    pinned re-solve fails numerically), so the answer stays exact and the report says so.

    γ persists across calls by level name and only grows (bounded so that the weights span at most
    ``ADAPT_MAX_WEIGHT_SPAN``). Every call is checked: the letter's shortcut — skip the checks
    while the active set is unchanged — is not a proof (the data change under the same basis), and
    it was measured to return answers worse than SLP's (11 of 9000 steps on random mink stacks). In
    a control loop the checks start from the WLP's basis and usually need no pivot. With ℓ2
    regularisation the verified LP levels are followed by one QP ``min ½ xᵀQx`` over their optimum
    set (the letter's single weighted QP is ``wlp`` with ``l2``).
    """

    def __init__(
        self,
        *,
        gamma0: float = DEFAULT_ADAPTIVE_GAMMA0,
        factor: float = ADAPT_GAMMA_FACTOR,
        max_iter: int = ADAPT_MAX_ITER,
        pin: bool = True,
        qp_backend: str = QPBackend.DAQP,
        kept_basis: bool = True,
    ) -> None:
        self.gamma0 = gamma0
        self.factor = factor
        self.max_iter = max_iter
        self.pin = pin
        self.gammas: dict[str, float] = {}
        self._lp = HighsLP(check_basis=kept_basis)
        self._qp = make_qp(qp_backend)
        self._qp_backend = qp_backend
        self._kept_basis = kept_basis
        self._fallback: SequentialLP | None = None
        self._raised = 0  # γ raises so far (the γ cache's key)
        self._gammas_kept = PlanKept()
        self._highs_factor = HighsBasisFactor()
        self.basis_proofs = 0  # level checks proved by the WLP's basis (no LP solved)
        self.check_solves = 0  # level checks that solved their check LP

    def reset(self) -> None:
        """Forget the γ state."""
        self.gammas.clear()
        self._gammas_kept.clear()

    @property
    def lp(self) -> HighsLP:
        """The kept HiGHS LP (the solver's fused kept-basis step loads it too)."""
        return self._lp

    def level_gammas(self, el: ElasticLP) -> np.ndarray:
        """γ per level of ``el`` (read-only), as the next :meth:`solve` weights them."""
        return self._gammas(el)

    def _gammas(self, el: ElasticLP) -> np.ndarray:
        """γ per level of ``el`` (read-only), kept per plan and problem object while the γ
        state holds."""

        def make() -> np.ndarray:
            return np.array(
                [self.gammas.get(b.name, b.gamma if b.gamma is not None else self.gamma0)
                 for b in el.blocks],
                dtype=float,
            )  # fmt: skip

        return self._gammas_kept.get(el, (self.gamma0, self._raised), make)

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        lp = self._lp
        gam = self._gammas(el)
        eps = level_weights(el, gam)
        lp.load(el.rowwise(el.weighted_costs(eps)))
        tally.lp_size = el.lp_size
        pinned: np.ndarray | None = None  # sum-row bounds once a failure pinned levels
        verification = Verification.VERIFIED
        for _ in range(self.max_iter):
            sol = tally.add(lp.solve(time_limit_s=tally.remaining()))
            if sol.status == BackendStatus.TIME_LIMIT:
                return failed(sol, "adaptive WLP")
            if sol.status != BackendStatus.OPTIMAL:
                # Weights spanning too many decades (or a pinned LP) can defeat HiGHS where
                # the level-by-level LPs do not: SLP answers (infeasibility is its to report).
                break
            z = sol.z
            assert z is not None
            v = el.level_values(z)
            failure = self._check(el, z, v, eps, pinned, tally)
            if failure is None:
                out = Outcome(sol.status, z[: el.n].copy(), weights=eps, gammas=gam,
                              verification=verification)  # fmt: skip
                if el.Q is not None:  # ℓ2: one QP over the verified optimum set
                    l2 = l2_step(el, v, self._qp, tally, x0=z[: el.n])
                    out = l2._replace(weights=eps, gammas=gam, verification=verification)
                return out
            i, better = failure
            verification = Verification.CORRECTED
            gam, eps = self._raise(el, gam, eps, i)
            if self.pin:
                if pinned is None:
                    pinned = np.full(el.p, np.inf)
                pinned[:i] = np.minimum(pinned[:i], [kept_bound(x) for x in v[:i]])
                pinned[i] = kept_bound(better)
                lp.set_row_bounds(el.sum_rows, np.full(el.p, -np.inf), pinned)
            lp.set_costs(el.weighted_costs(eps))
        # Budget exhausted, or a weighted LP failed: finish exactly with SLP rather than
        # return a doubtful x.
        self._fallback = self._fallback or SequentialLP(
            qp_backend=self._qp_backend, kept_basis=self._kept_basis
        )
        out = self._fallback.solve(el, tally)
        return out._replace(weights=eps, gammas=gam, verification=Verification.SLP_FALLBACK)

    def _check(
        self,
        el: ElasticLP,
        z: np.ndarray,
        v: np.ndarray,
        eps: np.ndarray,
        pinned: np.ndarray | None,
        tally: Tally,
    ) -> tuple[int, float] | None:
        """First level whose violation a hot-started test LP can lower, or None.

        Before a level's test LP, the WLP's own basis is tried as a proof
        (:mod:`taskstack.hlp.methods.basis_proof`); only unpinned LPs (``pinned`` None: sum rows
        unbounded) qualify.
        """
        lp = self._lp
        weighted: np.ndarray | None = None
        unpinned = pinned is None
        kept = lp.kept_duals() if unpinned else None
        # The common case in one compiled call: every check proved by the kept basis (else
        # the levels above ``first`` were).
        fast = None if kept is None else kept_basis_proves_levels(el, kept, v, eps)
        first = 0
        if fast is not None:
            first, proved = fast
            self.basis_proofs += proved
            if first < 0:
                return None
        # Tolerances in normalised units, as the LP's: a level's Σ‖a‖ converts them. Plain
        # floats: a handful of levels, every control step.
        vs = v.tolist()
        ms = [ADAPT_IMPROVEMENT * max(b.norm_sum, 1e-300) + ADAPT_IMPROVEMENT_REL * abs(x)
              for b, x in zip(el.blocks, vs, strict=True)]  # fmt: skip
        # The last level needs no check (module docstring); a pinned one is kept already.
        todo = [k for k in range(first, len(vs) - 1) if vs[k] > ms[k]]
        if not unpinned:
            pins = pinned.tolist()
            todo = [k for k in todo if pins[k] == math.inf]
        if not todo:
            return None
        basic = None  # HiGHS's basis (its order, its factor) when HiGHS answered
        if unpinned and kept is None:
            basic = lp.basic_variables()
            # Refactored as a kept basis: the same compiled proofs as after one (else HiGHS's
            # factor and the numpy proofs).
            done = None if basic is None else \
                highs_basis_proves_levels(self._highs_factor, el, basic, z, v, eps)  # fmt: skip
            if done is not None:
                basic = None
                kept, fast = done
                if fast is not None:
                    first, proved = fast
                    self.basis_proofs += proved
                    if first < 0:
                        return None
                    todo = [k for k in todo if k >= first]
        provable = kept is not None or basic is not None
        for i in todo:
            if provable and basis_proves_level(el, basic, lp.btran, z, i, vs, ms,
                                               kept=kept, weights=eps):  # fmt: skip
                self.basis_proofs += 1
                continue
            self.check_solves += 1
            margin = ms[i]
            if weighted is None:
                weighted = el.weighted_costs(eps)
            start = lp.basis()
            rows = el.sum_rows[:i]
            lp.set_costs(el.level_costs(i))
            lp.set_row_bounds(rows, np.full(i, -np.inf), [kept_bound(x) for x in v[:i]])
            test = tally.add(lp.solve(time_limit_s=tally.remaining()))
            lp.set_row_bounds(rows, np.full(i, -np.inf),
                              np.full(i, np.inf) if pinned is None else pinned[:i])  # fmt: skip
            lp.set_costs(weighted)
            if test.status == BackendStatus.OPTIMAL and test.objective < v[i] - margin:
                return i, test.objective  # keep the test basis: feasible for the pinned LP
            lp.set_basis(start)
        return None

    def _raise(
        self, el: ElasticLP, gam: np.ndarray, eps: np.ndarray, i: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """γ_i ← factor·γ_i unless the weights would span more than the cap."""
        trial = gam.copy()
        trial[i] *= self.factor
        trial_eps = level_weights(el, trial)
        if trial_eps.max() / max(trial_eps.min(), 1e-300) > ADAPT_MAX_WEIGHT_SPAN:
            return gam, eps
        self.gammas[el.blocks[i].name] = float(trial[i])
        self._raised += 1
        return trial, trial_eps
