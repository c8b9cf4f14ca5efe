"""Path following on a straight segment with a progress variable (letter §V-D, level 2).

Path ``p*(s) = A + s·(B − A)``, ``s ∈ [0, 1]`` (bounded by :mod:`progress_limit` rows). Error
[m] and Jacobian over ``x = (q̇, ṡ)``::

    e = p(q) − A − s·(B − A)
    ė = J_lin·q̇ − (B − A)·ṡ

Three equality rows [m/s]: ``J_lin·q̇ − (B − A)·ṡ = −K·e``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.drawing import Segment
from taskstack.stack.task import FrameName, FrameTask, Gain, TaskSpec, Vec3


class PathFollowingTask(FrameTask):
    """Keep the frame origin on the segment A→B at progress ``s``, with gain ``K`` [1/s]."""

    row_units = "m/s"

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        frame: str,
        start: np.ndarray,
        end: np.ndarray,
        progress: str,
        gain: float,
    ) -> None:
        super().__init__(name, robot, layout, frame)
        self.start = np.asarray(start, dtype=float)  # [m]
        self.end = np.asarray(end, dtype=float)  # [m]
        self.progress = progress
        self.col = layout.index(progress)
        self.gain = float(gain)  # [1/s]
        self._direction = self.end - self.start  # [m] B − A

    def point(self, s: float) -> np.ndarray:
        """``p*(s)`` [m]."""
        return self.start + s * (self.end - self.start)

    def compute_error(self, ctx: Context) -> np.ndarray:
        s = float(ctx.s[self.col - self.layout.nv])
        return ctx.robot.frame_position(self.fid) - self.start - s * self._direction

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        out = self.embed(ctx.robot.frame_jacobian(self.fid)[:3])
        out[:, self.col] = -self._direction
        return out

    def compute_rows(self, ctx: Context) -> Rows:
        b = self.compute_error(ctx)
        b *= -self.gain
        return Rows(self.compute_jacobian(ctx), b, b)

    def write_rows(self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        nv = self.layout.nv
        A[:, :nv] = ctx.robot.frame_jacobian(self.fid)[:3]
        A[:, nv:] = 0.0
        A[:, self.col] = -self._direction
        np.multiply(self.compute_error(ctx), -self.gain, out=lb)
        ub[:] = lb

    def write_rows_compiled(
        self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray
    ) -> None:
        robot = ctx.robot
        s = ctx.s[self.col - self.layout.nv]
        kernels.path_rows(robot.frame_jacobian(self.fid), robot.frame_position(self.fid),
                          self.start, self._direction, s, self.gain, self.col, self.layout.nv,
                          A, lb, ub)  # fmt: skip


class PathFollowingSpec(TaskSpec):
    """``type: path_following`` — ``start``/``end`` [m], ``progress`` variable, ``gain`` [1/s]."""

    type: Literal["path_following"]
    frame: FrameName
    start: Vec3  # [m]
    end: Vec3  # [m]
    progress: str
    gain: Gain = 1.0  # [1/s]

    def progress_variables(self) -> tuple[str, ...]:
        return (self.progress,)

    def drawables(self) -> tuple[Segment, ...]:
        return (Segment(self.name, tuple(self.start), tuple(self.end), self.progress),)

    def make(self, robot: Robot, layout: VariableLayout) -> PathFollowingTask:
        return PathFollowingTask(
            self.name,
            robot,
            layout,
            self.frame,
            np.array(self.start),
            np.array(self.end),
            self.progress,
            self.gain,
        )
