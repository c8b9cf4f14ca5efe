"""Infeasible hard levels are reported with their rows; rate bounds are hard."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.rows import Block, RowRef
from taskstack.hlp.settings import RateBounds
from taskstack.hlp.solver import solve

METHODS = ["slp", "wlp", "wlp-adaptive", "dt", "hqp"]
SOFT = (Level("soft", Rows(np.array([[1.0, 1.0]]), np.array([3.0]), np.array([3.0]))),)


@pytest.mark.parametrize("method", METHODS)
def test_contradictory_hard_rows_are_named(method: str) -> None:
    hard = Rows(np.array([[1.0, 1.0], [1.0, 1.0], [1.0, -1.0]]),
                np.array([1.0, -np.inf, -5.0]), np.array([np.inf, 0.0, 5.0]))  # fmt: skip
    r = solve(HierarchicalProblem(2, SOFT, hard), method=method)
    assert r.status.value == "infeasible_hard"
    assert r.x is None
    assert {str(row) for row in r.infeasible_rows} == {"hard[0]", "hard[1]"}  # irreducible


@pytest.mark.parametrize("method", METHODS)
def test_crossing_bounds_are_named(method: str) -> None:
    hard = Rows(np.array([[2.0, 0.0]]), np.array([4.0]), np.array([np.inf]))  # x0 ≥ 2
    p = HierarchicalProblem(2, SOFT, hard, x_lb=np.array([-1.0, -1]), x_ub=np.array([1.0, 1]))
    r = solve(p, method=method)
    assert r.status.value == "infeasible_hard" and r.x is None
    assert {str(row) for row in r.infeasible_rows} == {"hard[0]", "bounds[0]"}


def test_zero_hard_row_that_excludes_zero() -> None:
    hard = Rows(np.zeros((1, 2)), np.array([1.0]), np.array([2.0]))
    r = solve(HierarchicalProblem(2, SOFT, hard))
    assert r.status.value == "infeasible_hard" and r.infeasible_rows == (RowRef(Block.HARD, 0),)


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
    assert {str(row) for row in r.infeasible_rows} == {"hard[0]", "rate_bounds[0]"}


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


@pytest.mark.parametrize("seed", range(12))
def test_the_conflict_is_irreducible_among_consistent_rows(seed: int) -> None:
    """Two contradictory rows (a·x ≤ 0, a·x ≥ 1) among eight consistent ones: both named.

    The eight rows hold on each side of the contradiction (at ``x0 ∓ a/‖a‖²``), so the only
    irreducible conflict is the pair. A least-violation point breaks only one of the two.
    """
    rng = np.random.default_rng(seed)
    n = 5
    a = rng.standard_normal(n)
    x0 = rng.uniform(-0.5, 0.5, n)
    x0 += (0.5 - a @ x0) * a / (a @ a)  # a·x0 = 0.5
    good = rng.standard_normal((8, n))
    A = np.vstack([good, a, a])
    reach = np.abs(good @ a) / (a @ a)  # how far each good row moves between the two sides
    lb = np.concatenate([good @ x0 - reach - 0.1, [-np.inf, 1.0]])
    ub = np.concatenate([good @ x0 + reach + 0.1, [0.0, np.inf]])
    order = rng.permutation(10)
    p = HierarchicalProblem(n, SOFT_N(n), Rows(A[order], lb[order], ub[order]))
    r = solve(p, method="wlp")
    bad = {int(np.flatnonzero(order == 8)[0]), int(np.flatnonzero(order == 9)[0])}
    assert r.status.value == "infeasible_hard"
    assert {row.index for row in r.infeasible_rows} == bad
    assert all(row.block == Block.HARD for row in r.infeasible_rows)


def SOFT_N(n: int) -> tuple[Level, ...]:
    return (Level("soft", Rows(np.ones((1, n)), np.array([3.0]), np.array([3.0]))),)
