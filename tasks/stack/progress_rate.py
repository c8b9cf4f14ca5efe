"""Progress-rate task: ``ṡ = v`` (letter §V-D, levels 3 and 4).

Error ``e = s`` [–], Jacobian ``e_s`` (the unit row of the progress column); one equality row
[1/s]: ``ṡ = rate``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from tasks.hlp.problem import Rows
from tasks.robot.robot import Robot
from tasks.stack.context import Context, VariableLayout
from tasks.stack.task import Task, TaskSpec, equality_rows


class ProgressRateTask(Task):
    """``ṡ = rate`` for one progress variable."""

    row_units = "1/s"

    def __init__(self, name: str, layout: VariableLayout, progress: str, rate: float) -> None:
        super().__init__(name, 1)
        self.progress = progress
        self.rate = float(rate)  # [1/s]
        J = np.zeros((1, layout.n))
        J[0, layout.index(progress)] = 1.0
        J.setflags(write=False)
        self._J = J
        self._rows = equality_rows(J, np.array([self.rate]))  # constant: shared, read-only
        for a in self._rows:
            a.setflags(write=False)

    def compute_error(self, ctx: Context) -> np.ndarray:
        return np.array([ctx.progress(self.progress)])

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self._J.copy()

    def compute_rows(self, ctx: Context) -> Rows:
        return self._rows


class ProgressRateSpec(TaskSpec):
    """``type: progress_rate`` — ``rate`` [1/s] of the variable ``progress``."""

    type: Literal["progress_rate"]
    progress: str
    rate: float  # [1/s]

    def progress_variables(self) -> tuple[str, ...]:
        return (self.progress,)

    def make(self, robot: Robot, layout: VariableLayout) -> ProgressRateTask:
        return ProgressRateTask(self.name, layout, self.progress, self.rate)
