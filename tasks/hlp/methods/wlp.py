"""Weighted LP (letter eq. 7) with the heuristic weights of eqs. 8–9.

One LP ``min Σ_k ε_k · (level k's ℓ1 violation)`` over the elastic model; with
ℓ2 regularisation one QP (ProxSuite) with ``½ xᵀQx`` added below the last level,
its objective scaled by ``1/max ε`` (ProxSuite stalls on unscaled 1e9 weights).
The HiGHS model is kept and reloaded each call with the previous basis.
"""

from __future__ import annotations

import numpy as np

from tasks.hlp.backends.highs import HighsLP
from tasks.hlp.backends.proxsuite import ProxQP
from tasks.hlp.elastic import ElasticLP
from tasks.hlp.methods.common import Outcome, Tally, failed
from tasks.hlp.model import BackendStatus, LinearModel
from tasks.hlp.weights import DEFAULT_GAMMA, heuristic_weights
from tasks.tolerances import WLP_MAX_WEIGHT


def level_weights(el: ElasticLP, gammas: np.ndarray) -> np.ndarray:
    """Heuristic ε for the levels of ``el`` (ℓ2 term below the last, if any)."""
    below = 0.0
    if el.Q is not None:
        below = float(np.linalg.norm(el.Q, 2)) * el.x_box_radius()
    return heuristic_weights(
        gammas,
        [b.norm_sum for b in el.blocks],
        [b.norm_min for b in el.blocks],
        below_last=below,
    )


def weighted_qp(el: ElasticLP, eps: np.ndarray) -> LinearModel:
    """The weighted QP ``Σ ε_k v_k + ½ xᵀQx``, scaled by ``1/max ε`` for ProxSuite."""
    scale = 1.0 / max(float(eps.max(initial=1.0)), 1.0)
    return el.qp_model(el.weighted_costs(eps) * scale, scale)


def default_gammas(el: ElasticLP, gamma: float) -> np.ndarray:
    """γ per level: the document's where given, else ``gamma``."""
    return np.array([b.gamma if b.gamma is not None else gamma for b in el.blocks], dtype=float)


class WeightedLP:
    """Persistent fixed-γ WLP."""

    def __init__(self, *, gamma: float = DEFAULT_GAMMA) -> None:
        self.gamma = gamma
        self._lp = HighsLP()
        self._qp = ProxQP()

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        gammas = default_gammas(el, self.gamma)
        eps = level_weights(el, gammas)
        if eps.max(initial=1.0) > WLP_MAX_WEIGHT:
            msg = (f"WLP weights reach {eps.max():.1e} > {WLP_MAX_WEIGHT:.0e}: HiGHS would treat "
                   "them as infinite; lower γ or use wlp-adaptive")  # fmt: skip
            return Outcome(BackendStatus.ERROR, None, msg, weights=eps, gammas=gammas)
        tally.lp_size = (*el.shape, el.nnz)
        if el.Q is None:
            self._lp.load(el.rowwise(el.weighted_costs(eps)))
            sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
        else:
            sol = tally.add(self._qp.solve(weighted_qp(el, eps)))
        if sol.status != BackendStatus.OPTIMAL:
            return failed(sol, "WLP")
        return Outcome(BackendStatus.OPTIMAL, sol.z[: el.n].copy(), weights=eps, gammas=gammas)  # type: ignore[index]
