"""Joint damping beside a task: rows ``λ·q̇_j = 0`` in the same level as the task they damp.

Rows (one per selected joint) [m/s with λ in m/rad, the units of a frame task's rows]::

    λ · q̇_j = 0

Why: a level's residual is minimised in ℓ1. When its target cannot be reached (out of the
workspace, or blocked by a higher level such as a vertical tool), the residual's reference
``−K·e`` cannot be met at any velocity, and the LP's optimum is a vertex of the velocity box:
every joint whose motion lowers the residual at all, however little, moves at its limit —
the arm swings along its self-motion without settling. With damping rows in the level, a joint
moves only where each rad/s of it lowers the residual by more than λ, so motion that buys
next to nothing stops (q̇ = 0 exactly, a vertex at the origin); where the target is
reachable, the Jacobian's columns (0.1–0.8 m/rad on a 1 m arm) dwarf λ and the task is met
as before.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.limit import JointTask, JointTaskSpec

DEFAULT_DAMPING = 0.02  # [m/rad] what the one-arm presets use


class JointDampingTask(JointTask):
    """``λ·q̇_j = 0`` on the selected joints (a relaxable level's cost ``λ·Σ|q̇_j|``)."""

    row_units = "m/s"

    def __init__(self, name: str, robot: Robot, layout: VariableLayout, joints: list[str],
                 damping: float) -> None:  # fmt: skip
        super().__init__(name, robot, layout, joints)
        self.damping = float(damping)  # [m/rad]
        self.bound_columns = None  # rows, never a box (a damped hard level is rows = 0)
        self._A = self._S * self.damping
        self._A.setflags(write=False)
        self._zeros = np.zeros(self.m)

    def compute_error(self, ctx: Context) -> np.ndarray:
        """``λ·q_j`` [m]: its derivative is the rows' ``λ·q̇_j``."""
        return self.damping * ctx.q[self.iq]

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self._A.copy()

    def compute_rows(self, ctx: Context) -> Rows:
        return Rows(self._A, self._zeros, self._zeros)

    def write_rows(self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        A[...] = self._A
        lb[...] = 0.0
        ub[...] = 0.0


class JointDampingSpec(JointTaskSpec):
    """``type: joint_damping`` — ``damping`` λ ≥ 0 [m/rad] on ``joints`` (None: all): put it
    in the level of the task it damps."""

    type: Literal["joint_damping"]
    damping: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = DEFAULT_DAMPING  # [m/rad]

    def make(self, robot: Robot, layout: VariableLayout) -> JointDampingTask:
        return JointDampingTask(self.name, robot, layout, self.joint_list(robot), self.damping)
