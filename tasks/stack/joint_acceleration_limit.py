"""Acceleration (rate) bounds: ``|q̇ − q̇_prev| ≤ q̈_max·Ts``.

The letter's continuity constraint on the control action. Rows (one per joint, [rad/s])::

    q̇_prev − q̈_max·Ts  ≤  q̇  ≤  q̇_prev + q̈_max·Ts
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context
from taskstack.stack.limit import SymmetricJointLimitSpec, SymmetricJointLimitTask


class JointAccelerationLimitTask(SymmetricJointLimitTask):
    """``|q̇_j − q̇_prev,j| ≤ q̈_max,j·Ts`` on the selected joints (``limit`` [rad/s²])."""

    def center(self, ctx: Context) -> np.ndarray:
        return ctx.qdot_prev[self.iv]

    def half_width(self, ctx: Context) -> np.ndarray:
        return self.limit * ctx.ts  # [rad/s]

    def write_bounds_compiled(self, ctx: Context, lo: np.ndarray, hi: np.ndarray) -> None:
        kernels.symmetric_bounds(ctx.qdot_prev, self.iv, self.limit, ctx.ts, lo, hi)

    def rate_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self.iv, self.limit


_Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]


class JointAccelerationLimitSpec(SymmetricJointLimitSpec):
    """``type: joint_acceleration_limit``; ``limit`` [rad/s²] defaults to the robot's ``a_max``."""

    type: Literal["joint_acceleration_limit"]
    # [rad/s²] > 0: a zero rate holds every joint at its last velocity for good
    limit: _Positive | list[_Positive] | None = None
    task_class = JointAccelerationLimitTask

    def robot_default(self, robot: Robot) -> np.ndarray:
        return robot.a_max
