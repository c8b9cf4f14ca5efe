"""Progress-rate task: ``ṡ = v`` (letter §V-D, levels 3 and 4).

Error ``e = s`` [–], Jacobian ``e_s`` (the unit row of the progress column); one equality row
[1/s]: ``ṡ = v(t)``. With ``period`` T the task runs back and forth — forward for the first
half of every period, backward for the second:

    v(t) = rate    if (t mod T) < T/2,      v(t) = −rate   otherwise,

so a path task driven by it cycles (approach, retreat, again) for as long as the loop runs.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from tasks.hlp.problem import Rows
from tasks.robot.robot import Robot
from tasks.stack.context import Context, VariableLayout
from tasks.stack.task import Task, TaskSpec, equality_rows


class ProgressRateTask(Task):
    """``ṡ = rate`` for one progress variable."""

    row_units = "1/s"

    def __init__(
        self,
        name: str,
        layout: VariableLayout,
        progress: str,
        rate: float,
        period: float | None = None,
    ) -> None:
        super().__init__(name, 1)
        self.progress = progress
        self.rate = float(rate)  # [1/s]
        self.period = period  # [s] None: constant rate
        J = np.zeros((1, layout.n))
        J[0, layout.index(progress)] = 1.0
        J.setflags(write=False)
        self._J = J
        self._rows = equality_rows(J, np.array([self.rate]))  # constant: shared, read-only
        self._back = equality_rows(J, np.array([-self.rate]))
        for a in (*self._rows, *self._back):
            a.setflags(write=False)

    def rate_at(self, t: float) -> float:
        """The target ``v(t)`` [1/s]."""
        if self.period is not None and (t % self.period) >= 0.5 * self.period:
            return -self.rate
        return self.rate

    def compute_error(self, ctx: Context) -> np.ndarray:
        return np.array([ctx.progress(self.progress)])

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self._J.copy()

    def compute_rows(self, ctx: Context) -> Rows:
        if self.period is not None and (ctx.t % self.period) >= 0.5 * self.period:
            return self._back
        return self._rows


class ProgressRateSpec(TaskSpec):
    """``type: progress_rate`` — ``rate`` [1/s] of the variable ``progress``."""

    type: Literal["progress_rate"]
    progress: str
    rate: Annotated[float, Field(allow_inf_nan=False)]  # [1/s]
    period: Annotated[float, Field(gt=0.0, allow_inf_nan=False)] | None = None  # [s] back and forth

    def progress_variables(self) -> tuple[str, ...]:
        return (self.progress,)

    def make(self, robot: Robot, layout: VariableLayout) -> ProgressRateTask:
        return ProgressRateTask(self.name, layout, self.progress, self.rate, self.period)
