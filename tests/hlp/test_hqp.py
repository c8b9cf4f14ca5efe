"""HQP baseline: lexicographic least squares against an independent nullspace cascade."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.solver import solve


def nullspace_cascade(levels: list[tuple[np.ndarray, np.ndarray]], n: int) -> np.ndarray:
    """Siciliano–Slotine: x_k = x_{k-1} + (A_k N)⁺ (b_k − A_k x_{k-1}), N ← N − (A_k N)⁺(A_k N)."""
    x, N = np.zeros(n), np.eye(n)
    for A, b in levels:
        AN = A @ N
        pinv = np.linalg.pinv(AN, rcond=1e-10)
        x = x + pinv @ (b - A @ x)
        N = N - pinv @ AN
    return x  # the minimum-norm point of the last level's set


@pytest.mark.parametrize("seed", range(8))
def test_hqp_equals_the_nullspace_cascade_on_equality_stacks(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 6
    eqs = [(rng.standard_normal((m, n)), rng.standard_normal(m)) for m in (2, 3, 3)]
    levels = tuple(Level(f"L{k}", Rows(A, b, b)) for k, (A, b) in enumerate(eqs))
    r = solve(HierarchicalProblem(n, levels, Rows.empty(n)), method="hqp", regularization="l2")
    assert r.ok, r.message
    np.testing.assert_allclose(r.x, nullspace_cascade(eqs, n), atol=1e-6)


def test_hqp_respects_inequalities_and_is_dense() -> None:
    """ℓ2 spreads the motion over all joints where ℓ1 uses as few as the task needs."""
    n = 5
    A = np.ones((1, n))  # one task row: Σx = 1
    level = Level("sum", Rows(A, np.ones(1), np.ones(1)))
    hard = Rows(np.eye(n)[:1], np.full(1, -np.inf), np.full(1, 0.1))  # x0 ≤ 0.1
    p = HierarchicalProblem(n, (level,), hard)
    hqp = solve(p, method="hqp", regularization="l2")
    wlp = solve(p, method="wlp", regularization="l1")
    assert hqp.ok and wlp.ok
    assert hqp.x[0] <= 0.1 + 1e-7
    np.testing.assert_allclose(hqp.x[1:], 0.225, atol=1e-6)  # (1 − 0.1)/4 each
    assert np.count_nonzero(np.abs(hqp.x) > 1e-6) == n
    assert np.count_nonzero(np.abs(wlp.x) > 1e-6) == 1
