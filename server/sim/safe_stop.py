"""The command of a step whose solve failed: inside the hard level if it can be, else a brake.

A failed step first solves the hard level alone (:class:`HardLevelLP`): the command closest in
ℓ1 to the brake (the last command brought toward zero by at most ``q̈_max·Ts``, progress rates
0) that meets the step's hard rows and column bounds — joint position limits as velocity
bounds, velocity limits, the rate box. Only when that LP fails (the hard level is infeasible
at this state, or the LP itself fails) is the brake applied as it is. :class:`Fallback` names
which of the two acted; a solved step's is ``none``.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Any

import numpy as np
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.model import BackendStatus, LinearModel, to_rowwise
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.result import SolveResult

if TYPE_CHECKING:
    from taskstack.server.sim.plan import Plan


class Fallback(StrEnum):
    """Which command a step applied."""

    NONE = "none"  # the solver's answer
    HARD_LEVEL = "hard_level"  # the failed step's hard level solved alone (closest to the brake)
    BRAKE = "brake"  # the brake: the hard level was infeasible, or its LP failed


def brake(qdot_prev: np.ndarray, rate_limit: np.ndarray, ts: float) -> np.ndarray:
    """``qdot_prev`` [rad/s] brought toward zero by at most ``rate_limit·ts`` per joint."""
    return np.sign(qdot_prev) * np.maximum(np.abs(qdot_prev) - rate_limit * ts, 0.0)


@dataclass(frozen=True)
class HardLevelAnswer:
    """What :meth:`HardLevelLP.solve` found."""

    x: np.ndarray | None  # the command meeting the hard level (None: none found)
    feasible: bool | None  # the hard level at this state: satisfiable, not, unknown (LP failed)
    message: str  # why there is no x ("" with one)
    solver_time_s: float  # [s] inside HiGHS (or the kept-basis check)


class HardLevelLP:
    r"""The hard level of a failed step solved alone, closest in ℓ1 to a target command.

    .. math::  \min_x \|x - b\|_1 \;\;\text{s.t.}\;\; l \le A x \le u,\;\; x_l \le x \le x_u

    with ``d = x − b = d⁺ − d⁻`` as columns ``[d⁺ | d⁻]`` (cost 1 each): the column bounds
    become bounds on ``d⁺, d⁻`` (``d⁺ ∈ [max(L, 0), max(U, 0)]``, ``d⁻ ∈ [max(−U, 0),
    max(−L, 0)]`` for ``d ∈ [L, U] = [x_l − b, x_u − b]``, exactly ``d ∈ [L, U]``), the hard
    rows ``[A, −A]`` with bounds shifted by ``A b``. So the LP has the hard rows and ``2n``
    bounded columns, no row per variable; without hard rows its optimum is ``b`` clipped to
    the box, taken directly. One kept HiGHS model: a step with the same shape starts from the
    last basis (usually still optimal: no HiGHS run, :mod:`taskstack.hlp.backends.kept_basis`).
    """

    def __init__(self) -> None:
        self._lp = HighsLP()
        self.solves = 0  # LPs passed to the backend

    def solve(
        self, problem: HierarchicalProblem, b: np.ndarray, *, time_limit_s: float | None = None
    ) -> HardLevelAnswer:
        """The command of ``problem``'s hard level closest to ``b``.

        Args:
            problem: the failed step's problem (its hard rows and column bounds are read).
            b: the target command (the brake), as x.
            time_limit_s: budget of the LP [s] (None: the backend's own limit).
        """
        lo, hi = problem.x_lb - b, problem.x_ub - b
        crossed = np.flatnonzero(~(lo <= hi))  # NaN counts as crossed
        if crossed.size:
            j = int(crossed[0])
            msg = f"x[{j}] must lie in [{problem.x_lb[j]:.6g}, {problem.x_ub[j]:.6g}]"
            return HardLevelAnswer(None, False, msg, 0.0)
        A, lb, ub = problem.hard
        if A.shape[0] == 0:  # no rows: the box alone
            return HardLevelAnswer(np.clip(b, problem.x_lb, problem.x_ub), True, "", 0.0)
        zero = np.zeros_like(lo)
        ab = A @ b
        model = LinearModel(
            c=np.ones(2 * b.size),
            A=np.hstack([A, -A]),
            row_lb=lb - ab,
            row_ub=ub - ab,
            col_lb=np.concatenate([np.maximum(lo, zero), np.maximum(-hi, zero)]),
            col_ub=np.concatenate([np.maximum(hi, zero), np.maximum(-lo, zero)]),
        )
        self._lp.load(to_rowwise(model))
        self.solves += 1
        sol = self._lp.solve(time_limit_s=time_limit_s)
        if sol.status == BackendStatus.OPTIMAL and sol.z is not None:
            n = b.size
            return HardLevelAnswer(b + sol.z[:n] - sol.z[n:], True, "", sol.solver_time_s)
        feasible = False if sol.status == BackendStatus.INFEASIBLE else None
        return HardLevelAnswer(None, feasible, f"hard-level LP: {sol.status.value} "
                               f"{sol.message}".strip(), sol.solver_time_s)  # fmt: skip


def name_conflict(plan: Plan, res: SolveResult) -> tuple[str, tuple[dict[str, Any], ...]]:
    """The message and the members of ``res``'s infeasible hard level, each ``{task, row,
    joint, message}`` named by task and joint (``plan.conflict_tasks``); the solver's own
    message and row names when the plan module cannot name them."""
    rows = res.infeasible_rows
    try:
        from taskstack.server.sim import plan as plan_module

        members = tuple(m.to_json() for m in plan_module.conflict_tasks(plan, rows))  # type: ignore[attr-defined]
    except Exception:  # not named (or the naming failed): the solver's own words
        named = tuple({"task": str(r), "row": r.index, "joint": None, "message": str(r)}
                      for r in rows)  # fmt: skip
        return res.message, named
    return "hard level infeasible: " + "; ".join(m["message"] for m in members), members


__all__ = ["Fallback", "HardLevelAnswer", "HardLevelLP", "brake", "name_conflict"]
