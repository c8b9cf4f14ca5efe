"""Shared base of the frame velocity tasks: ``S·(J_block·q̇) = target`` on chosen axes.

The linear (``J[:3]``) and angular (``J[3:]``) versions differ only in the Jacobian block,
their error and their units; everything else lives here.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.task import FrameTask, equality_rows

Reference = Literal["world", "local"]


class FrameVelocityTask(FrameTask):
    """``S·v = target`` with ``v = J_block·q̇`` in world axes, or ``Rᵀ·v`` (``local``)."""

    block: ClassVar[slice]  # rows of the 6-D frame Jacobian: [:3] linear, [3:] angular

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        frame: str,
        axes: tuple[str, ...],
        target: np.ndarray,
        reference: Reference = "world",
    ) -> None:
        super().__init__(name, robot, layout, frame, axes)
        self.target = np.asarray(target, dtype=float)  # [row_units]
        self.reference = reference
        self._jrows = self.block.start + self.rows_sel  # the task's rows of the 6×nv Jacobian

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        J = ctx.robot.frame_jacobian(self.fid)[self.block]
        if self.reference == "local":
            J = ctx.robot.frame_rotation(self.fid).T @ J
        return self.embed(J)

    def compute_rows(self, ctx: Context) -> Rows:
        return equality_rows(self.compute_jacobian(ctx), self.target)

    def write_rows(self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        if self.reference == "local":
            super().write_rows(ctx, A, lb, ub)
            return
        nv = self.layout.nv
        ctx.robot.frame_jacobian(self.fid).take(self._jrows, axis=0, out=A[:, :nv])
        A[:, nv:] = 0.0
        lb[:] = self.target
        ub[:] = self.target

    def write_rows_compiled(
        self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray
    ) -> None:
        if self.reference == "local":
            super().write_rows(ctx, A, lb, ub)
            return
        J = ctx.robot.frame_jacobian(self.fid)
        kernels.jacobian_rows(J, self._jrows, self.layout.nv, self.target, A, lb, ub)
