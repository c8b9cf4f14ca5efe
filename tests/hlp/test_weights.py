"""The heuristic weight formula (letter eqs. 8–9)."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.wlp import level_weights
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.weights import heuristic_weights


def test_eq9_for_unit_rows() -> None:
    # m = (5, 6, 1, 1, 17) as in the dual-arm stack, γ = 150 everywhere.
    m = [5, 6, 1, 1, 17]
    eps = heuristic_weights([150.0] * 5, m, [1.0] * 5)
    expected = [0.0] * 5
    expected[4] = 1.0
    for i in range(3, -1, -1):
        expected[i] = 150.0 * sum(expected[k] * m[k] for k in range(i + 1, 5))
    np.testing.assert_allclose(eps, expected)
    assert 1e9 < eps[0] < 1e11  # the letter's dual-arm weights span ~1e10


def test_eq8_uses_row_norms_and_the_smallest_row_of_the_level() -> None:
    eps = heuristic_weights([2.0, 3.0, 1.0], [4.0, 0.5, 7.0], [0.5, 0.25, 1.0])
    assert eps[2] == 1.0
    assert eps[1] == pytest.approx(3.0 * 7.0 / 0.25)
    assert eps[0] == pytest.approx(2.0 * (eps[1] * 0.5 + 7.0) / 0.5)


def test_l2_term_counts_below_the_last_level() -> None:
    eps = heuristic_weights([10.0, 10.0], [1.0, 1.0], [1.0, 1.0], below_last=3.0)
    assert eps[1] == pytest.approx(30.0)
    assert eps[0] == pytest.approx(10.0 * (30.0 + 3.0))


def test_empty_lower_levels_do_not_zero_a_weight() -> None:
    eps = heuristic_weights([5.0, 5.0], [2.0, 0.0], [1.0, 1.0])
    assert np.all(eps > 0)


def test_elastic_lp_weights_scale_with_document_units() -> None:
    """Scaling a level's rows by 10 keeps its optimum but changes N_k as eq. 8 says."""
    rows = Rows(np.array([[1.0, 0.0], [0.0, 1.0]]), np.zeros(2), np.zeros(2))
    big = Rows(10 * rows.A, rows.lb, rows.ub)
    p1 = HierarchicalProblem(2, (Level("a", rows), Level("b", rows)), Rows.empty(2))
    p2 = HierarchicalProblem(2, (Level("a", rows), Level("b", big)), Rows.empty(2))
    e1 = level_weights(ElasticLP(p1), np.array([1.0, 1.0]))
    e2 = level_weights(ElasticLP(p2), np.array([1.0, 1.0]))
    assert e2[0] == pytest.approx(10 * e1[0])
