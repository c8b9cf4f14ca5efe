"""Infeasible hard levels are reported with their rows; rate bounds are hard."""

from __future__ import annotations

import numpy as np
import pytest

from tasks.hlp.problem import HierarchicalProblem, Level, Rows
from tasks.hlp.settings import RateBounds
from tasks.hlp.solver import solve

METHODS = ["slp", "wlp", "wlp-adaptive", "dt", "hqp"]
SOFT = (Level("soft", Rows(np.array([[1.0, 1.0]]), np.array([3.0]), np.array([3.0]))),)


@pytest.mark.parametrize("method", METHODS)
def test_contradictory_hard_rows_are_named(method: str) -> None:
    hard = Rows(np.array([[1.0, 1.0], [1.0, 1.0], [1.0, -1.0]]),
                np.array([1.0, -np.inf, -5.0]), np.array([np.inf, 0.0, 5.0]))  # fmt: skip
    r = solve(HierarchicalProblem(2, SOFT, hard), method=method)
    assert r.status.value == "infeasible_hard"
    assert r.x is None
    assert {"hard[0]", "hard[1]"} & set(r.infeasible_rows)
    assert "hard[2]" not in r.infeasible_rows


@pytest.mark.parametrize("method", METHODS)
def test_crossing_bounds_are_named(method: str) -> None:
    hard = Rows(np.array([[2.0, 0.0]]), np.array([4.0]), np.array([np.inf]))  # x0 ≥ 2
    p = HierarchicalProblem(2, SOFT, hard, x_lb=np.array([-1.0, -1]), x_ub=np.array([1.0, 1]))
    r = solve(p, method=method)
    assert r.status.value == "infeasible_hard" and r.x is None
    assert set(r.infeasible_rows) == {"hard[0]", "bounds[0]"}


def test_zero_hard_row_that_excludes_zero() -> None:
    hard = Rows(np.zeros((1, 2)), np.array([1.0]), np.array([2.0]))
    r = solve(HierarchicalProblem(2, SOFT, hard))
    assert r.status.value == "infeasible_hard" and r.infeasible_rows == ("hard[0]",)


@pytest.mark.parametrize("method", METHODS)
def test_rate_bounds_limit_the_step(method: str) -> None:
    rb = RateBounds(np.array([0.0, 0.0]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]), 0.5)
    r = solve(HierarchicalProblem(2, SOFT, Rows.empty(2)), method=method, rate_bounds=rb)
    assert r.ok, r.message
    assert np.all(np.abs(r.x) <= 0.5 + 1e-7)
    assert r.violations[0] == pytest.approx(2.0, abs=1e-6)  # x0 + x1 ≤ 1 instead of 3


def test_rate_bounds_against_hard_rows_are_named() -> None:
    hard = Rows(np.array([[1.0, 0.0]]), np.array([1.0]), np.array([np.inf]))  # x0 ≥ 1
    rb = RateBounds(np.zeros(2), -np.ones(2), np.ones(2), 0.1)  # |x| ≤ 0.1
    r = solve(HierarchicalProblem(2, SOFT, hard), rate_bounds=rb)
    assert r.status.value == "infeasible_hard"
    assert set(r.infeasible_rows) == {"hard[0]", "rate_bounds[0]"}


def test_zero_soft_row_has_a_constant_violation() -> None:
    lv = Level("zero", Rows(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([1.0, 0.0]),
                             np.array([1.0, 0.0])))  # fmt: skip
    for method in METHODS:
        r = solve(HierarchicalProblem(2, (lv,), Rows.empty(2)), method=method)
        assert r.ok and r.violations[0] == pytest.approx(1.0, abs=1e-6), method


@pytest.mark.parametrize("method", METHODS)
def test_problem_without_levels(method: str) -> None:
    hard = Rows(np.array([[1.0, 1.0]]), np.array([1.0]), np.array([1.0]))
    r = solve(HierarchicalProblem(2, (), hard), method=method, regularization="l2")
    assert r.ok, r.message
    np.testing.assert_allclose(r.x, [0.5, 0.5], atol=1e-6)
