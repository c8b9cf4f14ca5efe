"""Progress bounds one step ahead: ``lower ≤ s + ṡ·Ts ≤ upper`` (default [0, 1]; hard).

Error ``e = s`` [–], Jacobian ``e_s``; one row [–]: ``lower − s ≤ Ts·ṡ ≤ upper − s``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import model_validator
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.progress import ProgressTask
from taskstack.stack.task import TaskSpec


class ProgressLimitTask(ProgressTask):
    """``lower ≤ s + ṡ·Ts ≤ upper`` for one progress variable."""

    row_units = "1"

    def __init__(
        self, name: str, layout: VariableLayout, progress: str, lower: float, upper: float
    ) -> None:
        super().__init__(name, layout, progress)
        self.lower = float(lower)
        self.upper = float(upper)
        self.bound_columns = np.array([self.col])

    def compute_rows(self, ctx: Context) -> Rows:
        s = ctx.progress(self.progress)
        return Rows(ctx.ts * self._J, np.array([self.lower - s]), np.array([self.upper - s]))

    def write_bounds_compiled(self, ctx: Context, lo: np.ndarray, hi: np.ndarray) -> None:
        s = float(ctx.s[self.col - ctx.layout.nv])
        lo[0] = (self.lower - s) / ctx.ts
        hi[0] = (self.upper - s) / ctx.ts

    def compute_bounds(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        s = ctx.progress(self.progress)
        return np.array([(self.lower - s) / ctx.ts]), np.array([(self.upper - s) / ctx.ts])


class ProgressLimitSpec(TaskSpec):
    """``type: progress_limit`` — bounds of ``progress`` [–] (default 0 and 1)."""

    type: Literal["progress_limit"]
    progress: str
    lower: float = 0.0
    upper: float = 1.0

    @model_validator(mode="after")
    def _ordered(self) -> ProgressLimitSpec:
        if self.lower > self.upper:
            raise ValueError(f"lower ({self.lower}) must not exceed upper ({self.upper})")
        return self

    def progress_variables(self) -> tuple[str, ...]:
        return (self.progress,)

    def make(self, robot: Robot, layout: VariableLayout) -> ProgressLimitTask:
        return ProgressLimitTask(self.name, layout, self.progress, self.lower, self.upper)
