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
    """An irreducible conflict for the first variable with ``lo > hi``.

    On one variable every source is an interval ``[c_lo, c_hi]``, so the conflict is exact: a
    source whose own interval is empty alone, else the source of the largest lower bound with
    the source of the smallest upper bound. Dropping either leaves one interval, not empty.
    """
    i = int(np.flatnonzero(lo > hi)[0])
    cands: list[tuple[RowRef, float, float]] = []
    if np.isfinite(problem.x_lb[i]) or np.isfinite(problem.x_ub[i]):
        cands.append((RowRef(Block.BOUNDS, i), float(problem.x_lb[i]), float(problem.x_ub[i])))
    if rate_bounds is not None:
        rlo, rhi = rate_bounds.box()
        cands.append((RowRef(Block.RATE_BOUNDS, i), float(rlo[i]), float(rhi[i])))
    A = problem.hard.A
    for r in np.flatnonzero((np.count_nonzero(A, axis=1) == 1) & (A[:, i] != 0.0)):
        a = A[r, i]
        b_lo, b_hi = problem.hard.lb[r] / a, problem.hard.ub[r] / a
        if a < 0:
            b_lo, b_hi = b_hi, b_lo
        cands.append((RowRef(Block.HARD, int(r)), float(b_lo), float(b_hi)))
    empty = [ref for ref, c_lo, c_hi in cands if c_lo > c_hi]
    if empty:
        rows = empty[:1]
        lo_i, hi_i = next((c_lo, c_hi) for ref, c_lo, c_hi in cands if ref == rows[0])
    else:
        ref_lo, lo_i, _ = max(cands, key=lambda c: c[1])
        ref_hi, _, hi_i = min(cands, key=lambda c: c[2])
        rows = [ref_lo, ref_hi]
    names = " and ".join(str(r) for r in rows)
    return HardInfeasible(rows, f"x[{i}] must lie in [{lo_i:.6g}, {hi_i:.6g}]: {names} conflict")
