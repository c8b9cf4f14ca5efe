"""Which hard constraints contradict each other: an irreducible infeasible subset (IIS).

Solved only after a method reported infeasibility. The hard level's constraints — every hard
row, each variable's box, each variable's rate box — are the candidates. Two stages:

1. *Elastic filter*: the phase-1 LP ``min Σ (p + q)`` over ``lb ≤ a·x + p − q ≤ ub`` of every
   candidate. A positive minimum proves infeasibility, and the rows with a non-zero dual carry
   that proof (a Farkas certificate): they alone are infeasible. A zero minimum means the hard
   level is feasible and the method failed numerically.
2. *Deletion filter* over that subset: drop one constraint at a time (its bounds opened in a
   kept HiGHS model) and keep it dropped if the rest stays infeasible; each kept one is then
   dropped once more, which must make the rest feasible: every member is needed. A candidate
   whose own bounds cross is the conflict alone. Bounded by ``IIS_MAX_SOLVES`` (past it the
   still infeasible, maybe not minimal, subset is returned and says so).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.model import BackendStatus, LinearModel
from taskstack.hlp.problem import HierarchicalProblem, row_norms
from taskstack.hlp.rows import Block, RowRef
from taskstack.hlp.settings import RateBounds
from taskstack.tolerances import IIS_DUAL_TOL, IIS_MAX_SOLVES, LP_PRIMAL_FEASIBILITY


class Conflict(NamedTuple):
    """An infeasible subset of the hard level; ``irreducible`` when the filter completed."""

    rows: tuple[RowRef, ...]
    irreducible: bool


def _candidates(
    problem: HierarchicalProblem, rate_bounds: RateBounds | None
) -> tuple[list[RowRef], np.ndarray, np.ndarray, np.ndarray]:
    """Every hard constraint as a unit-norm row ``lb ≤ a·x ≤ ub``, with its reference."""
    n = problem.n
    A, lb, ub = problem.hard
    norms = row_norms(A)
    keep = np.flatnonzero(norms > 0.0)  # all-zero rows are decided before any LP
    refs = [RowRef(Block.HARD, int(r)) for r in keep]
    rows = [A[keep] / norms[keep, None]]
    lbs, ubs = [lb[keep] / norms[keep]], [ub[keep] / norms[keep]]
    eye = np.eye(n)
    boxes = [(Block.BOUNDS, problem.x_lb, problem.x_ub)]
    if rate_bounds is not None:
        boxes.append((Block.RATE_BOUNDS, *rate_bounds.box()))
    for block, lo, hi in boxes:
        has = np.flatnonzero(np.isfinite(lo) | np.isfinite(hi))
        refs += [RowRef(block, int(i)) for i in has]
        rows.append(eye[has])
        lbs.append(np.asarray(lo, float)[has])
        ubs.append(np.asarray(hi, float)[has])
    return refs, np.vstack(rows).reshape(-1, n), np.concatenate(lbs), np.concatenate(ubs)


def conflicting_set(
    problem: HierarchicalProblem,
    rate_bounds: RateBounds | None = None,
    *,
    max_solves: int = IIS_MAX_SOLVES,
) -> Conflict | None:
    """An irreducible infeasible subset of the hard level (see the module docstring).

    Returns:
        The conflict; ``Conflict((), True)`` when the hard level is feasible; None when the
        LPs could not decide.
    """
    refs, A, lb, ub = _candidates(problem, rate_bounds)
    m, n = A.shape
    if m == 0:
        return Conflict((), True)
    empty = np.flatnonzero(lb > ub)
    if empty.size:  # a row or box with crossed bounds contradicts itself
        return Conflict((refs[int(empty[0])],), True)
    # Stage 1: elastic filter. Columns [x | p | q].
    M = np.hstack([A, np.eye(m), -np.eye(m)])
    c = np.concatenate([np.zeros(n), np.ones(2 * m)])
    col_lb = np.concatenate([np.full(n, -np.inf), np.zeros(2 * m)])
    elastic = HighsLP()
    elastic.load(LinearModel(c, M, lb, ub, col_lb, np.full(n + 2 * m, np.inf)))
    sol = elastic.solve()
    if sol.status != BackendStatus.OPTIMAL:
        return None
    if sol.objective <= 10 * LP_PRIMAL_FEASIBILITY:
        return Conflict((), True)
    support = list(np.flatnonzero(np.abs(elastic.row_duals()) > IIS_DUAL_TOL))
    # Stage 2: deletion filter, one kept model with rows opened/closed; HiGHS decides every
    # test (no kept-basis shortcut: a verdict here is a feasibility proof, not a hot start).
    lp = _Feasibility(A, lb, ub, support)
    if not lp.infeasible():  # the support alone must be infeasible
        support = list(range(m))
        lp.close(support)
    kept = lp.delete(support, max_solves)
    if kept is None:
        return Conflict(tuple(refs[i] for i in sorted(lp.closed)), False)
    return Conflict(tuple(refs[i] for i in sorted(kept)), True)


class _Feasibility:
    """``lb ≤ A x ≤ ub`` over the *closed* rows (the others opened to ±∞), kept in HiGHS."""

    def __init__(self, A: np.ndarray, lb: np.ndarray, ub: np.ndarray, closed: list[int]):
        m, n = A.shape
        self.lb, self.ub = lb, ub
        self.closed = set(closed)
        cur_lb, cur_ub = np.full(m, -np.inf), np.full(m, np.inf)
        cur_lb[closed], cur_ub[closed] = lb[closed], ub[closed]
        self.lp = HighsLP(check_basis=False)
        self.lp.load(LinearModel(np.zeros(n), A, cur_lb, cur_ub, np.full(n, -np.inf),
                                 np.full(n, np.inf)))  # fmt: skip
        self.solves = 0

    def infeasible(self) -> bool:
        self.solves += 1
        return self.lp.solve().status == BackendStatus.INFEASIBLE

    def open(self, j: int) -> None:
        self.lp.set_row_bounds([j], [-np.inf], [np.inf])
        self.closed.discard(j)

    def close(self, rows: list[int]) -> None:
        self.lp.set_row_bounds(np.asarray(rows), self.lb[rows], self.ub[rows])
        self.closed.update(rows)

    def delete(self, members: list[int], max_solves: int) -> list[int] | None:
        """The deletion filter over ``members`` (all closed, infeasible together), then every
        kept member tested once more against the final set; None past ``max_solves``."""
        for j in members:
            if self.solves >= max_solves:
                return None
            self.open(j)
            if not self.infeasible():
                self.close([j])  # needed: the rest is feasible without it
        changed = True
        while changed:  # each member's removal must leave the *final* set feasible
            changed = False
            for j in sorted(self.closed):
                if self.solves >= max_solves:
                    return None
                self.open(j)
                if self.infeasible():
                    changed = True  # not needed after all: leave it open
                else:
                    self.close([j])
        return sorted(self.closed)
