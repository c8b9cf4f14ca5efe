"""Sequential LP (letter eq. 3): the lexicographic reference.

Level ``i`` minimises its ℓ1 violation subject to the hard level and to every
earlier level's slack sum kept at its optimum. All levels live in one elastic LP
(see ``taskstack.hlp.elastic``): moving to the next level changes only costs and
one sum-row bound, so each level starts from the previous level's optimal
basis. Across calls each level also restarts from its own basis of the previous
call (same LP shape), which is the hot start a control loop gets.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.qp import make_qp
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import (
    BasisBank,
    Outcome,
    Tally,
    failed,
    kept_bound,
    level_scales,
)
from taskstack.hlp.methods.l2 import l2_step
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.settings import QPBackend
from taskstack.tolerances import SLP_MAX_WIDEN

# A level LP that is infeasible or ends in a HiGHS error with the earlier optima
# kept exactly is retried with the keep widened (×10 each time).
_RETRY = (BackendStatus.INFEASIBLE, BackendStatus.ERROR)


class SequentialLP:
    """Persistent SLP: one kept HiGHS model, one saved basis per level."""

    def __init__(self, *, qp_backend: str = QPBackend.DAQP, kept_basis: bool = True) -> None:
        self._lp = HighsLP(check_basis=kept_basis, pause_on_any_miss=True)
        self._qp = make_qp(qp_backend)
        self._bank = BasisBank()

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        lp = self._lp
        shape = el.shape
        lp.load(el.rowwise(np.zeros(shape[1])), basis=self._bank.get(0, shape))  # type: ignore[arg-type]
        tally.lp_size = el.lp_size
        kept_ub = np.full(el.p, np.inf)
        sol = None
        active = [k for k, b in enumerate(el.blocks) if b.m > 0]
        if not active:  # only hard rows: any feasible point
            lp.set_costs(np.zeros(shape[1]))
            sol = tally.add(lp.solve(time_limit_s=tally.remaining()))
        optima = np.full(el.p, np.nan)
        scales = level_scales(el)
        for pos, k in enumerate(active):
            lp.set_costs(el.level_costs(k))
            if pos > 0 and (saved := self._bank.get(k, shape)) is not None:
                lp.set_basis(saved)  # type: ignore[arg-type]
            sol = tally.add(lp.solve(time_limit_s=tally.remaining()))
            widen = 0.1
            while sol.status in _RETRY and pos > 0 and widen < SLP_MAX_WIDEN:
                # Exactly kept optima can be a hair too tight for the LP's own tolerances.
                widen *= 10.0
                done = active[:pos]
                kept_ub[done] = [kept_bound(optima[j], widen, scales[j]) for j in done]
                lp.set_row_bounds(el.sum_rows[done], np.full(len(done), -np.inf), kept_ub[done])
                sol = tally.add(lp.solve(time_limit_s=tally.remaining()))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, f"SLP level {el.blocks[k].name!r}")
            self._bank.put(k, lp.basis())
            optima[k] = sol.objective
            kept_ub[k] = kept_bound(sol.objective)
            lp.set_row_bounds([el.blocks[k].sum_row], [-np.inf], [kept_ub[k]])
        assert sol is not None
        if el.Q is None:
            return Outcome(BackendStatus.OPTIMAL, sol.z[: el.n].copy())  # type: ignore[index]
        return l2_step(el, optima, self._qp, tally, x0=sol.z[: el.n])  # type: ignore[index]
