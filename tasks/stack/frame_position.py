"""Frame position error with feedback: ``S·ṗ = −K·S·(p − p_target)``.

For reaching targets (e.g. dragged in the UI). Error ``e = S·(p − p_target)`` [m] (world axes),
Jacobian ``J = S·J_lin``; rows [m/s]: ``J·q̇ = −K·e``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.drawing import Target
from taskstack.stack.task import Axes, FrameName, FrameTask, Gain, TaskSpec, Vec3, equality_rows


class FramePositionTask(FrameTask):
    """Drive the frame origin to ``target`` on the axes ``axes`` with gain ``K`` [1/s]."""

    row_units = "m/s"

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        frame: str,
        target: np.ndarray,
        gain: float,
        axes: tuple[str, ...] = ("x", "y", "z"),
    ) -> None:
        super().__init__(name, robot, layout, frame, axes)
        self.target = np.asarray(target, dtype=float)  # [m]
        self.gain = float(gain)  # [1/s]

    def compute_error(self, ctx: Context) -> np.ndarray:
        return (ctx.robot.frame_position(self.fid) - self.target)[self.rows_sel]

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self.embed(ctx.robot.frame_jacobian(self.fid)[:3])

    def compute_rows(self, ctx: Context) -> Rows:
        return equality_rows(self.compute_jacobian(ctx), -self.gain * self.compute_error(ctx))


class FramePositionSpec(TaskSpec):
    """``type: frame_position`` — ``target`` [m] (3 values, world), ``gain`` K ≥ 0 [1/s]."""

    type: Literal["frame_position"]
    frame: FrameName
    target: Vec3  # [m]
    gain: Gain = 1.0  # [1/s]
    axes: Axes = ("x", "y", "z")

    def drawables(self) -> tuple[Target, ...]:
        return (Target(self.name, tuple(self.target), self.frame),)

    def make(self, robot: Robot, layout: VariableLayout) -> FramePositionTask:
        return FramePositionTask(
            self.name, robot, layout, self.frame, np.array(self.target), self.gain, self.axes
        )
