"""Weighted LP (letter eq. 7) with the heuristic weights of eqs. 8–9.

One LP ``min Σ_k ε_k · (level k's ℓ1 violation)`` over the elastic model. With ℓ2
regularisation the letter adds ``½ xᵀQx`` below the last level and solves one QP; that QP is
ill-posed for every solver here (weights spanning ~1e11, slacks without curvature: the ℓ2
term sits under the solvers' tolerances and they stop anywhere on the optimal face — measured
up to 1e-3 off in x). So the weighted LP is solved, then the minimum-norm point among those at
least as good on every level (:func:`taskstack.hlp.methods.l2.weighted_l2_step`): the weighted
QP's answer in the limit of exact weights, computed exactly. The HiGHS model is kept and
reloaded each call with the previous basis.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.qp import make_qp
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Outcome, PlanKept, Tally, failed
from taskstack.hlp.methods.l2 import weighted_l2_step
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.settings import QPBackend
from taskstack.hlp.weights import DEFAULT_GAMMA, heuristic_weights
from taskstack.tolerances import WLP_MAX_WEIGHT


def level_weights(el: ElasticLP, gammas: np.ndarray) -> np.ndarray:
    """Heuristic ε for the levels of ``el`` (ℓ2 term below the last, if any)."""
    below = 0.0
    if el.Q is not None:
        below = el.Q_norm * el.x_box_radius()
    st = el.stats
    return heuristic_weights(gammas.tolist(), st.norm_sum, st.norm_min, below_last=below)


def default_gammas(el: ElasticLP, gamma: float) -> np.ndarray:
    """γ per level: the document's where given, else ``gamma``."""
    return np.array([b.gamma if b.gamma is not None else gamma for b in el.blocks], dtype=float)


class WeightedLP:
    """Persistent fixed-γ WLP."""

    def __init__(
        self, *, gamma: float = DEFAULT_GAMMA, qp_backend: str = QPBackend.DAQP,
        kept_basis: bool = True,
    ) -> None:  # fmt: skip
        self.gamma = gamma
        self._lp = HighsLP(check_basis=kept_basis)
        self._qp = make_qp(qp_backend)
        self._c = np.zeros(0)
        self._gammas_kept = PlanKept()

    def _gammas(self, el: ElasticLP) -> np.ndarray:
        """:func:`default_gammas`, kept per plan and problem object."""
        return self._gammas_kept.get(el, self.gamma, lambda: default_gammas(el, self.gamma))

    def level_gammas(self, el: ElasticLP) -> np.ndarray:
        """γ per level of ``el`` (read-only; kept while the plan and its problem are)."""
        return self._gammas(el)

    @property
    def lp(self) -> HighsLP:
        """The kept HiGHS LP (the solver's fused step loads it too)."""
        return self._lp

    def _c_buffer(self, el: ElasticLP) -> np.ndarray:
        """The cost vector's buffer (HighsLP.load copies it)."""
        if self._c.size != el.shape[1]:
            self._c = np.zeros(el.shape[1])
        return self._c

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        gammas = self._gammas(el)
        eps = level_weights(el, gammas)
        if np.maximum.reduce(eps, initial=1.0) > WLP_MAX_WEIGHT:
            msg = (f"WLP weights reach {eps.max():.1e} > {WLP_MAX_WEIGHT:.0e}: HiGHS would treat "
                   "them as infinite; lower γ or use wlp-adaptive")  # fmt: skip
            return Outcome(BackendStatus.ERROR, None, msg, weights=eps, gammas=gammas)
        tally.lp_size = el.lp_size
        self._lp.load(el.rowwise(el.weighted_costs(eps, out=self._c_buffer(el))))
        sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
        if sol.status != BackendStatus.OPTIMAL:
            return failed(sol, "WLP")
        assert sol.z is not None
        if el.Q is not None:  # ℓ2: the minimum-norm point as good as the WLP on every level
            out = weighted_l2_step(el, sol.z, self._qp, tally)
            return out._replace(weights=eps, gammas=gammas)
        return Outcome(BackendStatus.OPTIMAL, sol.z[: el.n].copy(), weights=eps, gammas=gammas)
