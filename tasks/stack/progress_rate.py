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
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.progress import ProgressTask
from taskstack.stack.task import TaskSpec, equality_rows


class ProgressRateTask(ProgressTask):
    """``ṡ = rate`` for one progress variable (back and forth with a ``period``)."""

    row_units = "1/s"

    def __init__(
        self,
        name: str,
        layout: VariableLayout,
        progress: str,
        rate: float,
        period: float | None = None,
    ) -> None:
        super().__init__(name, layout, progress)
        self.rate = float(rate)  # [1/s]
        self.period = period  # [s] None: constant rate
        self._rows = equality_rows(self._J, np.array([self.rate]))  # constant: shared, read-only
        self._back = equality_rows(self._J, np.array([-self.rate]))
        for a in (*self._rows, *self._back):
            a.setflags(write=False)

    def rate_at(self, t: float) -> float:
        """The target ``v(t)`` [1/s]."""
        if self.period is not None and (t % self.period) >= 0.5 * self.period:
            return -self.rate
        return self.rate

    def compute_rows(self, ctx: Context) -> Rows:
        return self._rows if self.rate_at(ctx.t) == self.rate else self._back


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
