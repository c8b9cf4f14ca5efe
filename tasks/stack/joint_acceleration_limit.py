"""Acceleration (rate) bounds: ``|q̇ − q̇_prev| ≤ q̈_max·Ts``.

The letter's continuity constraint on the control action. Rows (one per joint, [rad/s])::

    q̇_prev − q̈_max·Ts  ≤  q̇  ≤  q̇_prev + q̈_max·Ts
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


class JointAccelerationLimitTask(JointTask):
    """``|q̇_j − q̇_prev,j| ≤ q̈_max,j·Ts`` on the selected joints."""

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
        self.limit = np.asarray(limit, dtype=float)  # [rad/s²]

    def rate_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self.iv, self.limit

    def compute_rows(self, ctx: Context) -> Rows:
        return Rows(self._S, *self.compute_bounds(ctx))

    def compute_bounds(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        prev = ctx.qdot_prev[self.iv]
        step = self.limit * ctx.ts  # [rad/s]
        return prev - step, prev + step


class JointAccelerationLimitSpec(JointTaskSpec):
    """``type: joint_acceleration_limit``; ``limit`` [rad/s²] defaults to the robot's ``a_max``."""

    type: Literal["joint_acceleration_limit"]
    limit: NonNegative | list[NonNegative] | None = None  # [rad/s²]

    def make(self, robot: Robot, layout: VariableLayout) -> JointAccelerationLimitTask:
        joints = self.joint_list(robot)
        iv = np.array([robot.joint_velocity_index(j) for j in joints], dtype=int)
        return JointAccelerationLimitTask(
            self.name, robot, layout, joints, per_joint(self.limit, robot.a_max, iv)
        )
