"""The hard level before any LP: contradictions visible from the bounds alone.

Single-variable hard rows (joint limits, rate bounds) become column bounds of ``x`` (see
:mod:`taskstack.hlp.elastic`). When the folded bounds of a variable cross, or an all-zero hard row
excludes 0, no LP is needed to know the hard level is infeasible; :class:`HardInfeasible`
names the constraints involved.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.rows import Block, RowRef
from taskstack.hlp.settings import RateBounds


class HardInfeasible(Exception):
    """The hard level is contradictory before any LP is solved."""

    def __init__(self, rows: list[RowRef], message: str) -> None:
        super().__init__(message)
        self.rows = rows


def zero_row_conflict(r: int) -> HardInfeasible:
    """An all-zero hard row ``r`` whose bounds exclude 0."""
    return HardInfeasible([RowRef(Block.HARD, r)], f"hard row {r} is all zero and excludes 0")


def crossing(
    problem: HierarchicalProblem, rate_bounds: RateBounds | None, lo: np.ndarray, hi: np.ndarray
) -> HardInfeasible:
    """Name the bounds and singleton rows that cross for the first variable with ``lo > hi``."""
    i = int(np.flatnonzero(lo > hi)[0])
    cands: list[tuple[RowRef, float, float]] = []
    if np.isfinite(problem.x_lb[i]) or np.isfinite(problem.x_ub[i]):
        cands.append((RowRef(Block.BOUNDS, i), problem.x_lb[i], problem.x_ub[i]))
    if rate_bounds is not None:
        rlo, rhi = rate_bounds.box()
        cands.append((RowRef(Block.RATE_BOUNDS, i), rlo[i], rhi[i]))
    A = problem.hard.A
    for r in np.flatnonzero((np.count_nonzero(A, axis=1) == 1) & (A[:, i] != 0.0)):
        a = A[r, i]
        b = (problem.hard.lb[r] / a, problem.hard.ub[r] / a)
        cands.append((RowRef(Block.HARD, int(r)), min(b), max(b)))
    # Keep only the sources whose own bound takes part in the crossing.
    tight = [ref for ref, c_lo, c_hi in cands if np.isclose(c_lo, lo[i]) or np.isclose(c_hi, hi[i])]
    rows = tight or [ref for ref, _, _ in cands]
    names = " and ".join(str(r) for r in rows)
    return HardInfeasible(rows, f"x[{i}] must lie in [{lo[i]:.6g}, {hi[i]:.6g}]: {names} conflict")
