"""Frame linear velocity on a subset of axes: ``S·v_frame = v_target``.

``v_frame`` is the velocity of the frame origin, in world axes (``reference: world``) or in the
frame's own axes (``reference: local``, ``v = Rᵀ·J_lin·q̇``). Rows [m/s]::

    S·J_lin·q̇ = v_target            (world)
    S·Rᵀ·J_lin·q̇ = v_target         (local)

Error (for the Jacobian tests): the displacement of the origin from the anchor pose
``(p₀, R₀)`` of the context, ``e = S·(p − p₀)`` (world) or ``e = S·R₀ᵀ(p − p₀)`` (local) [m];
at ``q`` with ``R = R₀`` its time derivative is the velocity above.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import field_validator
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.frame_velocity import FrameVelocityTask, Reference
from taskstack.stack.task import (
    Axes,
    FrameName,
    TaskSpec,
    check_axes_length,
)


class FrameLinearVelocityTask(FrameVelocityTask):
    """``S·v_frame = v_target`` for the axes ``axes`` of ``reference``."""

    row_units = "m/s"
    block = slice(0, 3)
    label = "v"

    def compute_error(self, ctx: Context) -> np.ndarray:
        p0, R0 = ctx.anchor(self.frame)
        d = ctx.robot.frame_position(self.fid) - p0
        if self.reference == "local":
            d = R0.T @ d
        return d[self.rows_sel]


class FrameLinearVelocitySpec(TaskSpec):
    """``type: frame_linear_velocity`` — ``target`` [m/s] has one value per axis."""

    type: Literal["frame_linear_velocity"]
    frame: FrameName
    axes: Axes = ("x", "y", "z")
    target: list[float]  # [m/s], one per axis
    reference: Reference = "world"

    _check_target_length = field_validator("target")(check_axes_length)

    def make(self, robot: Robot, layout: VariableLayout) -> FrameLinearVelocityTask:
        return FrameLinearVelocityTask(
            self.name, robot, layout, self.frame, self.axes, np.array(self.target), self.reference
        )
