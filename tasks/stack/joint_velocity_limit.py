"""Joint velocity limits: ``−v_max ≤ q̇ ≤ v_max``.

Rows (one per joint, in [rad/s]): ``−v_max ≤ q̇_j ≤ v_max``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context
from taskstack.stack.limit import SymmetricJointLimitSpec, SymmetricJointLimitTask


class JointVelocityLimitTask(SymmetricJointLimitTask):
    """``|q̇_j| ≤ v_max,j`` on the selected joints (``limit`` [rad/s])."""

    def center(self, ctx: Context) -> float:
        return 0.0

    def half_width(self, ctx: Context) -> np.ndarray:
        return self.limit


class JointVelocityLimitSpec(SymmetricJointLimitSpec):
    """``type: joint_velocity_limit``; ``limit`` [rad/s] defaults to the robot's ``v_max``."""

    type: Literal["joint_velocity_limit"]
    task_class = JointVelocityLimitTask

    def robot_default(self, robot: Robot) -> np.ndarray:
        return robot.v_max
