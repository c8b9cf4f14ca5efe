"""Frame orientation error with feedback: ``ė = −K·e``, ``e = log(R_targetᵀ·R)``.

The error is the rotation vector from the target to the frame, in target axes [rad]. With
``Ṙ = R·[ω_local]×`` and ``ω_local = Rᵀ·ω``, ``ė = Jlog3(R_tᵀR)·Rᵀ·J_ang·q̇`` (Jlog3: inverse of
the right Jacobian of SO(3)). Rows [rad/s]: ``S·J·q̇ = −K·S·e``.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
import pinocchio as pin
from pydantic import AfterValidator
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.task import Axes, FrameName, FrameTask, Gain, TaskSpec, equality_rows


def _unit_quaternion(q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise ValueError("target: quaternion (w, x, y, z) must be non-zero")
    return tuple(float(v) / norm for v in q)  # type: ignore[return-value]


Quaternion = Annotated[tuple[float, float, float, float], AfterValidator(_unit_quaternion)]


def quaternion_to_matrix(wxyz: tuple[float, float, float, float]) -> np.ndarray:
    """Rotation matrix of a unit quaternion given as (w, x, y, z) (MuJoCo's order)."""
    w, x, y, z = wxyz
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


class FrameOrientationTask(FrameTask):
    """Drive the frame's orientation to ``target`` (rotation matrix) with gain ``K`` [1/s]."""

    row_units = "rad/s"
    label = "r"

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
        self.target = np.asarray(target, dtype=float)  # world ← target
        self.gain = float(gain)  # [1/s]

    def compute_error(self, ctx: Context) -> np.ndarray:
        R = ctx.robot.frame_rotation(self.fid)
        return pin.log3(self.target.T @ R)[self.rows_sel]

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        R = ctx.robot.frame_rotation(self.fid)
        Jw = ctx.robot.frame_jacobian(self.fid)[3:]
        return self.embed(pin.Jlog3(self.target.T @ R) @ R.T @ Jw)

    def compute_rows(self, ctx: Context) -> Rows:
        return equality_rows(self.compute_jacobian(ctx), -self.gain * self.compute_error(ctx))


class FrameOrientationSpec(TaskSpec):
    """``type: frame_orientation`` — ``target`` quaternion (w, x, y, z), ``gain`` K ≥ 0 [1/s]."""

    type: Literal["frame_orientation"]
    frame: FrameName
    target: Quaternion  # (w, x, y, z), normalised on load
    gain: Gain = 1.0  # [1/s]
    axes: Axes = ("x", "y", "z")

    def make(self, robot: Robot, layout: VariableLayout) -> FrameOrientationTask:
        return FrameOrientationTask(
            self.name,
            robot,
            layout,
            self.frame,
            quaternion_to_matrix(self.target),
            self.gain,
            self.axes,
        )
