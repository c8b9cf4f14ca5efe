"""Shared base of the frame velocity tasks: ``S·(J_block·q̇) = target`` on chosen axes.

The linear (``J[:3]``) and angular (``J[3:]``) versions differ only in the Jacobian block,
their error and their units; everything else lives here.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np

from tasks.hlp.problem import Rows
from tasks.robot.robot import Robot
from tasks.stack.context import Context, VariableLayout
from tasks.stack.task import Task, axis_indices, equality_rows

Reference = Literal["world", "local"]


class FrameVelocityTask(Task):
    """``S·v = target`` with ``v = J_block·q̇`` in world axes, or ``Rᵀ·v`` (``local``)."""

    block: ClassVar[slice]  # rows of the 6-D frame Jacobian: [:3] linear, [3:] angular
    label: ClassVar[str]  # row label prefix ("v" or "w")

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
        super().__init__(name, len(axes))
        self.frame = frame
        self.fid = robot.frame_id(frame)
        self.axes = tuple(axes)
        self.rows_sel = axis_indices(self.axes)
        self.target = np.asarray(target, dtype=float)  # [row_units]
        self.reference = reference
        self.layout = layout

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        J = ctx.robot.frame_jacobian(self.fid)[self.block]
        if self.reference == "local":
            J = ctx.robot.frame_rotation(self.fid).T @ J
        out = np.zeros((self.m, self.layout.n))
        out[:, : self.layout.nv] = J[self.rows_sel]
        return out

    def compute_rows(self, ctx: Context) -> Rows:
        return equality_rows(self.compute_jacobian(ctx), self.target)

    def frames(self) -> tuple[str, ...]:
        return (self.frame,)

    def row_labels(self) -> list[str]:
        return [f"{self.name}[{self.label}{a}]" for a in self.axes]
