"""Row normalisation: unit ℓ2 rows, the scale recovers physical violations, zero rows kept."""

from __future__ import annotations

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows, row_violation
from taskstack.stack.normalize import normalize_problem, normalize_rows


def test_rows_get_unit_norm_and_scale_recovers_violation() -> None:
    rng = np.random.default_rng(0)
    A = rng.standard_normal((5, 4)) * np.array([[1e-3], [1.0], [10.0], [0.5], [2.0]])
    A[3] = 0.0  # an all-zero row (constant violation)
    lb = np.array([-1.0, -np.inf, 0.5, 0.1, -2.0])
    ub = np.array([1.0, 0.3, 0.5, np.inf, 2.0])
    rows = Rows(A, lb, ub)
    out = normalize_rows(rows)
    norms = np.linalg.norm(out.rows.A, axis=1)
    np.testing.assert_allclose(norms[[0, 1, 2, 4]], 1.0)
    assert norms[3] == 0.0 and out.scale[3] == 1.0
    assert out.rows.lb[1] == -np.inf and out.rows.ub[3] == np.inf
    for _ in range(10):
        x = rng.standard_normal(4) * 5
        np.testing.assert_allclose(
            row_violation(out.rows, x) * out.scale, row_violation(rows, x), atol=1e-12
        )


def test_problem_normalisation_keeps_names_and_gammas() -> None:
    rows = Rows(np.array([[3.0, 4.0]]), np.array([0.0]), np.array([5.0]))
    p = HierarchicalProblem(n=2, levels=(Level("a", rows, 7.0),), hard=rows)
    out = normalize_problem(p)
    assert out.problem.level_names == ["a"] and out.problem.levels[0].gamma == 7.0
    np.testing.assert_allclose(out.problem.levels[0].rows.A, [[0.6, 0.8]])
    np.testing.assert_allclose(out.problem.hard.ub, [1.0])
    np.testing.assert_allclose(out.level_scales[0], [5.0])
