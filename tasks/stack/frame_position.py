"""Frame position error with feedback: ``S·ṗ = −K·S·(p − p_target)``.

For reaching targets (e.g. dragged in the UI). Error ``e = S·(p − p_target)`` [m] (world axes),
Jacobian ``J = S·J_lin``; rows [m/s]: ``J·q̇ = −K·e``. With ``motion`` the target moves with
time and its velocity is fed forward (:mod:`.target_motion`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.drawing import Target
from taskstack.stack.target_motion import TargetMotion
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
        motion: TargetMotion | None = None,
    ) -> None:
        super().__init__(name, robot, layout, frame, axes)
        self.target = np.asarray(target, dtype=float)  # [m]
        self.gain = float(gain)  # [1/s]
        self.motion = motion  # the target moves with t (:mod:`.target_motion`)

    def compute_error(self, ctx: Context) -> np.ndarray:
        target = self.target if self.motion is None else self.motion.at(self.target, ctx.t)[0]
        return (ctx.robot.frame_position(self.fid) - target)[self.rows_sel]

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self.embed(ctx.robot.frame_jacobian(self.fid)[:3])

    def compute_rows(self, ctx: Context) -> Rows:
        b = -self.gain * self.compute_error(ctx)
        if self.motion is not None:  # feed-forward: the target's own velocity
            b += self.motion.at(self.target, ctx.t)[1][self.rows_sel]
        return equality_rows(self.compute_jacobian(ctx), b)


class FramePositionSpec(TaskSpec):
    """``type: frame_position`` — ``target`` [m] (3 values, world), ``gain`` K ≥ 0 [1/s]."""

    type: Literal["frame_position"]
    frame: FrameName
    target: Vec3  # [m]
    gain: Gain = 1.0  # [1/s]
    axes: Axes = ("x", "y", "z")
    motion: TargetMotion | None = None  # None: the target stays put

    def drawables(self) -> tuple[Target, ...]:
        return (Target(self.name, tuple(self.target), self.frame, self.motion),)

    def make(self, robot: Robot, layout: VariableLayout) -> FramePositionTask:
        return FramePositionTask(
            self.name,
            robot,
            layout,
            self.frame,
            np.array(self.target),
            self.gain,
            self.axes,
            self.motion,
        )
