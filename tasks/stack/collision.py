"""Collision avoidance between two frame origins (letter §V-D, level 1).

Error (positive = too close) [m]::

    d(q) = d_min − ‖p_a − p_b‖

Jacobian: ``ḋ = −nᵀ(J_a − J_b)·q̇`` with the unit normal ``n = (p_a − p_b)/‖p_a − p_b‖``.
One inequality row [m/s]::

    −nᵀ(J_a − J_b)·q̇ ≤ −K·d          (i.e. ḋ + K·d ≤ 0)

At zero distance: :class:`CollisionAvoidanceTask`.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import AfterValidator, Field
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.drawing import Clearance as DrawnClearance
from taskstack.stack.task import (
    Clearance,
    FrameName,
    Gain,
    Task,
    TaskSpec,
    Vec3,
    embed_joint_jacobian,
)

ZERO_DISTANCE = 1e-9  # [m] below this the two origins coincide and the fallback normal is used
DEFAULT_ZERO_DISTANCE_NORMAL = (1.0, 0.0, 0.0)  # world x


def distance_normal(
    p_a: np.ndarray, p_b: np.ndarray, fallback: np.ndarray
) -> tuple[float, np.ndarray]:
    """``(‖p_a − p_b‖, n)``, ``n`` the unit vector from b to a (``fallback`` at zero distance)."""
    diff = p_a - p_b
    dist = math.sqrt(float(diff @ diff))
    if dist < ZERO_DISTANCE:
        return dist, fallback
    return dist, diff / dist


class CollisionAvoidanceTask(Task):
    """Keep ``‖p_a − p_b‖ ≥ d_min`` with first-order feedback ``ḋ ≤ −K·d``.

    Zero distance: when ``‖p_a − p_b‖ < ZERO_DISTANCE`` the normal is undefined (d is not
    differentiable there); the task then uses the fixed unit vector ``zero_distance_normal``
    (default world x), a valid subgradient direction, so the row stays finite and still pushes the
    frames apart along that direction.
    """

    row_units = "m/s"

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        frame_a: str,
        frame_b: str,
        d_min: float,
        gain: float,
        zero_distance_normal: np.ndarray | None = None,
    ) -> None:
        super().__init__(name, 1)
        self.frame_a, self.frame_b = frame_a, frame_b
        self.fa = robot.frame_id(frame_a)
        self.fb = robot.frame_id(frame_b)
        self.d_min = float(d_min)  # [m]
        self.gain = float(gain)  # [1/s]
        n = np.array(
            DEFAULT_ZERO_DISTANCE_NORMAL if zero_distance_normal is None else zero_distance_normal,
            dtype=float,
        )
        self.zero_distance_normal = n / np.linalg.norm(n)
        self.layout = layout
        self._lb = np.array([-np.inf])

    def frames(self) -> tuple[str, ...]:
        return (self.frame_a, self.frame_b)

    def clearances(self) -> tuple[Clearance, ...]:
        return (Clearance(self.frame_a, self.frame_b, self.d_min),)

    def _dist(self, ctx: Context) -> tuple[float, np.ndarray]:
        return distance_normal(
            ctx.robot.frame_position(self.fa),
            ctx.robot.frame_position(self.fb),
            self.zero_distance_normal,
        )

    def compute_error(self, ctx: Context) -> np.ndarray:
        dist, _ = self._dist(ctx)
        return np.array([self.d_min - dist])

    def _row(self, ctx: Context, n: np.ndarray) -> np.ndarray:
        """``−nᵀ(J_a − J_b)`` over the whole decision vector (1, n)."""
        robot = ctx.robot
        row = n @ robot.frame_jacobian(self.fb)[:3] - n @ robot.frame_jacobian(self.fa)[:3]
        return embed_joint_jacobian(row[None, :], self.layout)

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self._row(ctx, self._dist(ctx)[1])

    def compute_rows(self, ctx: Context) -> Rows:
        dist, n = self._dist(ctx)
        return Rows(self._row(ctx, n), self._lb, np.array([-self.gain * (self.d_min - dist)]))

    def write_rows(self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        dist, n = self._dist(ctx)
        robot, nv = ctx.robot, self.layout.nv
        jb, ja = robot.frame_jacobian(self.fb)[:3], robot.frame_jacobian(self.fa)[:3]
        np.subtract(n @ jb, n @ ja, out=A[0, :nv])  # as compute_rows, to the last bit
        A[0, nv:] = 0.0
        lb[0] = -np.inf
        ub[0] = -self.gain * (self.d_min - dist)

    def write_rows_compiled(
        self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray
    ) -> None:
        robot = ctx.robot
        kernels.collision_row(robot.frame_position(self.fa), robot.frame_position(self.fb),
                              robot.frame_jacobian(self.fa), robot.frame_jacobian(self.fb),
                              self.zero_distance_normal, ZERO_DISTANCE, self.d_min, self.gain,
                              self.layout.nv, A, lb, ub)  # fmt: skip


def _nonzero(v: Vec3) -> Vec3:
    if float(np.linalg.norm(v)) < 1e-9:
        raise ValueError("zero_distance_normal must be a non-zero vector")
    return v


class CollisionAvoidanceSpec(TaskSpec):
    """``type: collision_avoidance`` — ``d_min`` > 0 [m], ``gain`` K ≥ 0 [1/s]."""

    type: Literal["collision_avoidance"]
    frame_a: FrameName
    frame_b: FrameName
    d_min: Annotated[float, Field(gt=0.0)]  # [m]
    gain: Gain = 1.0  # [1/s]
    zero_distance_normal: Annotated[Vec3, AfterValidator(_nonzero)] = (1.0, 0.0, 0.0)

    def drawables(self) -> tuple[DrawnClearance, ...]:
        return (DrawnClearance(self.name, self.frame_a, self.frame_b, self.d_min),)

    def make(self, robot: Robot, layout: VariableLayout) -> CollisionAvoidanceTask:
        return CollisionAvoidanceTask(
            self.name,
            robot,
            layout,
            self.frame_a,
            self.frame_b,
            self.d_min,
            self.gain,
            np.array(self.zero_distance_normal),
        )
