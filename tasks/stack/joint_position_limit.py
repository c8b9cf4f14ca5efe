"""Joint position limits one step ahead: ``q_min ≤ q + q̇·Ts ≤ q_max``.

Rows (one per joint, in [rad], exactly the letter's form)::

    q_min − q  ≤  Ts · q̇  ≤  q_max − q
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from tasks.hlp.problem import Rows
from tasks.robot.robot import Robot
from tasks.stack.context import Context, VariableLayout
from tasks.stack.limit import JointTask, JointTaskSpec, per_joint


class JointPositionLimitTask(JointTask):
    """``q_min ≤ q + q̇·Ts ≤ q_max`` on the selected joints."""

    row_units = "rad"

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        joints: Sequence[str],
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> None:
        super().__init__(name, robot, layout, joints)
        self.lower = np.asarray(lower, dtype=float)  # [rad]
        self.upper = np.asarray(upper, dtype=float)  # [rad]

    def compute_rows(self, ctx: Context) -> Rows:
        q = ctx.q[self.iq]
        return Rows(ctx.dt * self._S, self.lower - q, self.upper - q)


class JointPositionLimitSpec(JointTaskSpec):
    """``type: joint_position_limit``; ``lower``/``upper`` default to the robot's limits [rad]."""

    type: Literal["joint_position_limit"]
    lower: float | list[float] | None = None  # [rad]
    upper: float | list[float] | None = None  # [rad]

    def make(self, robot: Robot, layout: VariableLayout) -> JointPositionLimitTask:
        joints = self.joint_list(robot)
        iv = np.array([robot.joint_velocity_index(j) for j in joints], dtype=int)
        return JointPositionLimitTask(
            self.name,
            robot,
            layout,
            joints,
            per_joint(self.lower, robot.q_min, iv),
            per_joint(self.upper, robot.q_max, iv),
        )
