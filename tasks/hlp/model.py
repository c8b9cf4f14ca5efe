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


class RowwiseLP(NamedTuple):
    """An LP in HiGHS's row-wise sparse form (what ``passModel`` takes), arrays ready to pass.

    Row ``r`` holds the entries ``values[starts[r]:starts[r + 1]]`` in columns
    ``index[starts[r]:starts[r + 1]]`` (``starts`` has ``nrow`` entries).
    """

    c: np.ndarray  # (ncol,)
    col_lb: np.ndarray  # (ncol,)
    col_ub: np.ndarray  # (ncol,)
    row_lb: np.ndarray  # (nrow,)
    row_ub: np.ndarray  # (nrow,)
    starts: np.ndarray  # (nrow,) int32
    index: np.ndarray  # (nnz,) int32
    values: np.ndarray  # (nnz,)

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.row_lb.size), int(self.c.size)


def to_rowwise(model: LinearModel) -> RowwiseLP:
    """The row-wise form of a dense or scipy-sparse :class:`LinearModel` (its ``H`` is dropped)."""
    A = model.A
    nrow = A.shape[0]
    if hasattr(A, "tocsr"):
        csr = A.tocsr()
        starts = csr.indptr[:-1].astype(np.int32)
        index = csr.indices.astype(np.int32)
        values = csr.data.astype(float)
    else:
        mask = A != 0.0
        starts = np.zeros(nrow, dtype=np.int32)
        if nrow > 1:
            np.cumsum(mask.sum(axis=1)[:-1], out=starts[1:])
        index = np.nonzero(mask)[1].astype(np.int32)
        values = A[mask]
    return RowwiseLP(
        model.c, model.col_lb, model.col_ub, model.row_lb, model.row_ub, starts, index, values
    )


class BackendStatus(StrEnum):
    """Outcome of one LP/QP solve, backend-neutral."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    ITERATION_LIMIT = "iteration_limit"
    TIME_LIMIT = "time_limit"
    ERROR = "error"


class BackendSolution(NamedTuple):
    """What a backend returns; ``z`` is None unless ``status`` is OPTIMAL."""

    status: BackendStatus
    z: np.ndarray | None
    objective: float
    iterations: int
    solver_time_s: float  # [s] time inside the solver's run call (or the kept-basis check)
    message: str = ""
    kept_basis: bool = False  # answered by the last basis, checked optimal (no HiGHS run)
    # answered by dual simplex pivots from the last basis, then checked optimal (no HiGHS run;
    # kept_basis is True too, iterations counts the pivots)
    kept_pivots: bool = False
