"""Joint velocity limits: ``−v_max ≤ q̇ ≤ v_max``.

Rows (one per joint, in [rad/s]): ``−v_max ≤ q̇_j ≤ v_max``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.limit import SymmetricJointLimitSpec, SymmetricJointLimitTask


class JointVelocityLimitTask(SymmetricJointLimitTask):
    """``|q̇_j| ≤ v_max,j`` on the selected joints (``limit`` [rad/s])."""

    def __init__(self, name: str, robot: Robot, layout: VariableLayout, joints: Sequence[str],
                 limit: np.ndarray) -> None:  # fmt: skip
        super().__init__(name, robot, layout, joints, limit)
        self._zeros, self._rows_index = np.zeros(self.m), np.arange(self.m)  # the centre 0

    def center(self, ctx: Context) -> float:
        return 0.0

    def half_width(self, ctx: Context) -> np.ndarray:
        return self.limit

    def write_bounds_compiled(self, ctx: Context, lo: np.ndarray, hi: np.ndarray) -> None:
        kernels.symmetric_bounds(self._zeros, self._rows_index, self.limit, 1.0, lo, hi)


class JointVelocityLimitSpec(SymmetricJointLimitSpec):
    """``type: joint_velocity_limit``; ``limit`` [rad/s] defaults to the robot's ``v_max``."""

    type: Literal["joint_velocity_limit"]
    task_class = JointVelocityLimitTask

    def robot_default(self, robot: Robot) -> np.ndarray:
        return robot.v_max
