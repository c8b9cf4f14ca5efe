"""Regularisation rows ``x = 0`` (the letter's ℓ1 regularisation as a level of its own).

``variables``: ``all`` (every column), ``joints`` (q̇ only) or ``progress`` (ṡ only). Error: the
corresponding positions ``(q_j, s_i)`` [rad, –] — their derivative is ``x`` itself, so ``J`` is
a selection. Rows (one per column, [rad/s] or [1/s]): ``x_i = 0``.

The solver's ``regularization`` setting (``none``/``l1``/``l2``) is separate: the core adds
that term itself; use this task only for an explicit ``x = 0`` level.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.task import Task, TaskSpec

Selection = Literal["all", "joints", "progress"]


class RegularizationTask(Task):
    """``x_i = 0`` for the selected columns."""

    row_units = "rad/s | 1/s"

    def __init__(
        self, name: str, robot: Robot, layout: VariableLayout, variables: Selection = "all"
    ) -> None:
        if variables == "all":
            cols = np.arange(layout.n)
        elif variables == "joints":
            cols = np.arange(layout.nv)
        else:
            cols = np.arange(layout.nv, layout.n)
        super().__init__(name, len(cols))
        self.cols = cols
        self.layout = layout
        iq = np.full(layout.nv, -1)
        for jname in robot.joint_names:
            iq[robot.joint_velocity_index(jname)] = robot.joint_position_index(jname)
        self._iq = iq  # configuration index of each velocity column (−1: not a 1-DoF joint)
        S = np.zeros((self.m, layout.n))
        S[np.arange(self.m), cols] = 1.0
        S.setflags(write=False)
        self._S = S

    def compute_error(self, ctx: Context) -> np.ndarray:
        out = np.empty(self.m)
        for r, c in enumerate(self.cols):
            if c < self.layout.nv:
                if self._iq[c] < 0:
                    raise NotImplementedError("error of a multi-DoF joint column")
                out[r] = ctx.q[self._iq[c]]
            else:
                out[r] = ctx.s[c - self.layout.nv]
        return out

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self._S.copy()

    def compute_rows(self, ctx: Context) -> Rows:
        return Rows(self._S.copy(), np.zeros(self.m), np.zeros(self.m))


class RegularizationSpec(TaskSpec):
    """``type: regularization`` — ``variables``: ``all`` | ``joints`` | ``progress``."""

    type: Literal["regularization"]
    variables: Selection = "all"

    def make(self, robot: Robot, layout: VariableLayout) -> RegularizationTask:
        return RegularizationTask(self.name, robot, layout, self.variables)
