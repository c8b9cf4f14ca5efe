"""Duality-trick LP (letter §II-C): the sequential problem as one LP, compiled once.

:class:`DualityTrickLP` solves the folded LP of :mod:`taskstack.hlp.methods.dt_plan` (compiled
per elastic LP and key, its numbers gathered per call into one kept HiGHS model: same shape,
basis kept). With ℓ2 regularisation one QP over the optimum set DT found follows, as in SLP.
A call whose folded LP is over the size limits is refused (``BackendStatus.ERROR``, the message
starting with ``REFUSED`` names the size and the limits). On nearly dependent equalities (the
letter's DT family) HiGHS can end a folded LP "Unknown", "Not Set" or falsely infeasible, and
no HiGHS setting removes that (docs/BENCHMARKS.md, the DT plan benchmark); the likely mechanism:
the multipliers of nearly dependent rows are large and ill-determined, and the weak-duality
rows turn the feasibility tolerance on them into level errors ~1/σ_min larger. So a folded LP
that fails numerically is answered by SLP on the same elastic LP (``fallback``), reported as
``Verification.SLP_FALLBACK`` with DT's status in the message.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp.backends.highs import LARGE_LP_OPTIONS, HighsLP
from taskstack.hlp.backends.qp import make_qp
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Outcome, Tally, failed
from taskstack.hlp.methods.dt_plan import DTPlan, box_classes, folded_size, refusal, row_classes
from taskstack.hlp.methods.l2 import l2_step
from taskstack.hlp.methods.slp import SequentialLP
from taskstack.hlp.model import BackendSolution, BackendStatus
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import QPBackend

__all__ = ["DualityTrickLP"]

# Statuses of the folded LP that are numerical (it is feasible and bounded by construction when
# the hard level is feasible): answered by SLP.
_NUMERICAL = (BackendStatus.ERROR, BackendStatus.INFEASIBLE, BackendStatus.UNBOUNDED,
              BackendStatus.ITERATION_LIMIT)  # fmt: skip


class DualityTrickLP:
    """Persistent DT: the folded LP compiled per elastic LP and key, one HiGHS model kept.

    Args:
        relax_box: leave x bounds with ``|bound| ≥ DT_BOX_RELAX`` out (checked afterwards).
        fallback: answer by SLP when the folded LP fails numerically.
        options: HiGHS options of the folded LP (over the backend's defaults and
            ``LARGE_LP_OPTIONS``: Devex pricing).
    """

    def __init__(
        self,
        *,
        relax_box: bool = True,
        fallback: bool = True,
        options: dict[str, object] | None = None,
        qp_backend: str = QPBackend.DAQP,
    ) -> None:
        self.relax_box, self.fallback = relax_box, fallback
        self._lp = HighsLP(options={**LARGE_LP_OPTIONS, **(options or {})})
        self._qp = make_qp(qp_backend)
        self._slp: SequentialLP | None = None
        self._el: ElasticLP | None = None
        self._key: tuple[object, ...] | None = None
        self._plan: DTPlan | str | None = None  # a str: the refusal of this key
        self._box_needed = False  # a left-out bound was missed on this elastic LP
        self.plan_builds = 0  # folded LPs compiled (a new elastic LP or key)

    def plan(self, el: ElasticLP) -> DTPlan | str | None:
        """The compiled folded LP for ``el`` this call; a str when refused (why); None when
        no level has rows. Rebuilt only for a new ``el`` or key."""
        if el is not self._el:
            self._box_needed = False
        active = [k for k, b in enumerate(el.blocks) if b.m > 0]
        if not active:
            return None
        cls = row_classes(el)
        box = box_classes(el, self.relax_box and not self._box_needed)
        key = (tuple(active), cls.tobytes(), box.tobytes())
        if el is self._el and key == self._key:
            return self._plan
        self._el, self._key = el, key
        size = folded_size(el, active, cls, box)
        if size.over_limit:
            self._plan = refusal(size, len(active))
        else:
            self._plan = DTPlan(el, active, cls, box)
            self.plan_builds += 1
        return self._plan

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        plan = self.plan(el)
        if plan is None:  # no relaxable rows: the hard level alone (ℓ2: its min-norm point)
            if el.Q is not None:
                return l2_step(el, np.full(el.p, np.inf), self._qp, tally)
            self._lp.load(el.rowwise(np.zeros(el.shape[1])))
            sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "DT")
            return Outcome(sol.status, sol.z[: el.n].copy())  # type: ignore[index]
        if isinstance(plan, str):
            return Outcome(BackendStatus.ERROR, None, plan)
        tally.lp_size = (*plan.shape, plan.nnz)
        self._lp.load(plan.gather(el))
        sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
        if sol.status == BackendStatus.OPTIMAL:
            x = sol.z[: el.n]  # type: ignore[index]
            if plan.misses_left_out(el, x):  # solve with every bound (and keep them)
                self._box_needed = True
                return self.solve(el, tally)
            if el.Q is not None:  # ℓ2: one QP over the optimum set DT found (as SLP)
                return l2_step(el, el.level_values_at(x), self._qp, tally, x0=x)
            return Outcome(BackendStatus.OPTIMAL, x.copy())
        # A time limit ends the call, unless it was the solver's own (no budget given).
        no_budget = sol.status == BackendStatus.TIME_LIMIT and tally.deadline is None
        if self.fallback and (sol.status in _NUMERICAL or no_budget):
            return self._by_slp(el, tally, sol)
        return failed(sol, "DT")

    def _by_slp(self, el: ElasticLP, tally: Tally, sol: BackendSolution) -> Outcome:
        """SLP on the same elastic LP after a numerical failure of the folded LP."""
        if self._slp is None:
            self._slp = SequentialLP()
        size = tally.lp_size
        out = self._slp.solve(el, tally)
        tally.lp_size = size  # the folded LP stays the largest
        why = f"DT: {sol.message or sol.status.value}"
        if out.status != BackendStatus.OPTIMAL:
            return out._replace(message=f"{why}; SLP fallback: {out.message}")
        msg = f"{why}; answered by SLP"
        return out._replace(message=msg, verification=Verification.SLP_FALLBACK)
