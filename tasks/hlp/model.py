"""A solver-neutral LP/QP in row-wise dense form.

    minimise   cᵀz + ½ zᵀHz
    subject to row_lb ≤ A z ≤ row_ub,   col_lb ≤ z ≤ col_ub

Every method builds one of these; each backend (HiGHS for LPs, ProxSuite for QPs)
consumes it through a single ``solve`` call.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

import numpy as np


@dataclass
class LinearModel:
    """LP (``H is None``) or convex QP over columns ``z``."""

    c: np.ndarray  # (ncol,)
    A: np.ndarray  # (nrow, ncol), dense
    row_lb: np.ndarray  # (nrow,)
    row_ub: np.ndarray  # (nrow,)
    col_lb: np.ndarray  # (ncol,)
    col_ub: np.ndarray  # (ncol,)
    H: np.ndarray | None = None  # (ncol, ncol), symmetric PSD

    @property
    def shape(self) -> tuple[int, int]:
        return self.A.shape  # type: ignore[return-value]

    @property
    def nnz(self) -> int:
        return int(self.A.nnz) if hasattr(self.A, "nnz") else int(np.count_nonzero(self.A))


class BackendStatus(StrEnum):
    """Outcome of one LP/QP solve, backend-neutral."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    ITERATION_LIMIT = "iteration_limit"
    ERROR = "error"


class BackendSolution(NamedTuple):
    """What a backend returns; ``z`` is None unless ``status`` is OPTIMAL."""

    status: BackendStatus
    z: np.ndarray | None
    objective: float
    iterations: int
    solver_time_s: float  # [s] time inside the solver's run call
    message: str = ""
