"""Conflicts of infeasible hard levels are infeasible and irreducible, checked by scipy."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.diagnose import conflicting_set
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.rows import Block, RowRef
from taskstack.hlp.solver import solve

from tests.hlp.conflict_families import irreducibility, make_case

SEEDS = range(7_310_000, 7_310_075)  # 25 per family, never used to tune the filter


@pytest.mark.parametrize("method", ["slp", "wlp", "hqp"])
def test_every_named_conflict_is_infeasible_and_irreducible(method: str) -> None:
    """Over 75 fresh problems (dependent rows, box and rate-box conflicts) the named set is
    infeasible and dropping any one member makes the rest feasible."""
    wrong = []
    for seed in SEEDS:
        case = make_case(seed)
        r = solve(case.problem, method=method, rate_bounds=case.rate_bounds)
        names = [str(row) for row in r.infeasible_rows]
        if r.status.value != "infeasible_hard" or not names:
            wrong.append((seed, case.family, r.status.value))
            continue
        infeasible, needless = irreducibility(case, names)
        if not infeasible or needless:
            wrong.append((seed, case.family, names, needless))
    assert wrong == []


def test_a_row_with_crossed_bounds_is_the_conflict_alone() -> None:
    """A general row with ``lb > ub`` is named by itself (no LP could hold it)."""
    hard = Rows(np.array([[1.0, 1.0], [1.0, -1.0]]), np.array([0.0, 2.0]), np.array([1.0, 1.0]))
    found = conflicting_set(HierarchicalProblem(2, (), hard))
    assert found is not None and found.irreducible
    assert found.rows == (RowRef(Block.HARD, 1),)


def test_two_copies_of_one_bound_name_one() -> None:
    """``x0 ≥ 2`` twice against ``x0 ≤ 1``: one copy and the box, not both copies."""
    hard = Rows(np.array([[1.0, 0.0], [2.0, 0.0]]), np.array([2.0, 4.0]), np.array([np.inf] * 2))
    p = HierarchicalProblem(2, (), hard, x_lb=np.array([-1.0, -1]), x_ub=np.array([1.0, 1]))
    r = solve(p)
    assert len(r.infeasible_rows) == 2 and RowRef(Block.BOUNDS, 0) in r.infeasible_rows
