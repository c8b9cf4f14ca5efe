"""Shared base of the tasks on one progress variable ``s`` (its rate or its bounds)."""

from __future__ import annotations

import numpy as np
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.task import Task


class ProgressTask(Task):
    """A one-row task on the progress variable ``progress``: error ``e = s`` [–] and Jacobian
    ``e_s`` (the unit row of its column), so ``ė = ṡ``."""

    def __init__(self, name: str, layout: VariableLayout, progress: str) -> None:
        super().__init__(name, 1)
        self.progress = progress
        self.col = layout.index(progress)
        J = np.zeros((1, layout.n))
        J[0, self.col] = 1.0
        J.setflags(write=False)
        self._J = J

    def compute_error(self, ctx: Context) -> np.ndarray:
        return np.array([ctx.progress(self.progress)])

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        return self._J.copy()
