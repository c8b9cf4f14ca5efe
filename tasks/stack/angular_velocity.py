"""Frame angular velocity on a subset of axes: ``S·ω_frame = ω_target``.

E.g. "tool z stays vertical" = angular velocity x and y of the flange = 0 (letter §V-D).
``ω`` in world axes (``reference: world``) or in the frame's axes (``local``, ``Rᵀ·ω``).
Rows [rad/s]::

    S·J_ang·q̇ = ω_target            (world)
    S·Rᵀ·J_ang·q̇ = ω_target         (local)

Error (for the Jacobian tests): the rotation from the anchor ``R₀`` of the context,
``e = S·log(R·R₀ᵀ)`` (world) or ``e = S·log(R₀ᵀ·R)`` (local) [rad]; at ``R = R₀`` its
derivative is the angular velocity above.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pinocchio as pin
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


class FrameAngularVelocityTask(FrameVelocityTask):
    """``S·ω_frame = ω_target`` for the axes ``axes`` of ``reference``."""

    row_units = "rad/s"
    block = slice(3, 6)
    label = "w"

    def compute_error(self, ctx: Context) -> np.ndarray:
        _, R0 = ctx.anchor(self.frame)
        R = ctx.robot.frame_rotation(self.fid)
        rel = R @ R0.T if self.reference == "world" else R0.T @ R
        return pin.log3(rel)[self.rows_sel]


class FrameAngularVelocitySpec(TaskSpec):
    """``type: frame_angular_velocity`` — ``target`` [rad/s], one value per axis (default 0)."""

    type: Literal["frame_angular_velocity"]
    frame: FrameName
    axes: Axes = ("x", "y", "z")
    target: list[float] | None = None  # [rad/s], one per axis; None = zeros
    reference: Reference = "world"

    _check_target_length = field_validator("target")(check_axes_length)

    def make(self, robot: Robot, layout: VariableLayout) -> FrameAngularVelocityTask:
        target = np.zeros(len(self.axes)) if self.target is None else np.array(self.target)
        return FrameAngularVelocityTask(
            self.name, robot, layout, self.frame, self.axes, target, self.reference
        )
