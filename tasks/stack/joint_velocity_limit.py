"""Joint velocity limits: ``−v_max ≤ q̇ ≤ v_max``.

Rows (one per joint, in [rad/s]): ``−v_max ≤ q̇_j ≤ v_max``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from tasks.hlp.problem import Rows
from tasks.robot.robot import Robot
from tasks.stack.context import Context, VariableLayout
from tasks.stack.limit import JointTask, JointTaskSpec, per_joint

NonNegative = Annotated[float, Field(ge=0.0)]


class JointVelocityLimitTask(JointTask):
    """``|q̇_j| ≤ v_max,j`` on the selected joints."""

    row_units = "rad/s"

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        joints: Sequence[str],
        limit: np.ndarray,
    ) -> None:
        super().__init__(name, robot, layout, joints)
        self.limit = np.asarray(limit, dtype=float)  # [rad/s]
        self._bounds = (-self.limit, self.limit.copy())

    def compute_rows(self, ctx: Context) -> Rows:
        return Rows(self._S, -self.limit, self.limit.copy())

    def compute_bounds(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        return self._bounds


class JointVelocityLimitSpec(JointTaskSpec):
    """``type: joint_velocity_limit``; ``limit`` [rad/s] defaults to the robot's ``v_max``."""

    type: Literal["joint_velocity_limit"]
    limit: NonNegative | list[NonNegative] | None = None  # [rad/s]

    def make(self, robot: Robot, layout: VariableLayout) -> JointVelocityLimitTask:
        joints = self.joint_list(robot)
        iv = np.array([robot.joint_velocity_index(j) for j in joints], dtype=int)
        return JointVelocityLimitTask(
            self.name, robot, layout, joints, per_joint(self.limit, robot.v_max, iv)
        )
