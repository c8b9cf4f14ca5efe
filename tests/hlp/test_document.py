"""The problem document: valid input round-trips, invalid input names the field."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from taskstack.hlp.document import DocumentError, parse_documents, problem_to_document
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.solver import solve

GOOD = {
    "n": 2,
    "bounds": {"lb": [-1, None], "ub": [1, 2]},
    "hard": {"A": [[1, 1]], "ub": [1.5]},
    "levels": [
        {"name": "eq", "A": [[1, 0]], "lb": [0.5], "ub": [0.5], "gamma": 3},
        {"A": [[0, 1], [1, -1]], "lb": [None, -1], "ub": [0, None]},
    ],
}


def test_valid_document_builds_the_problem() -> None:
    (doc,), batch = parse_documents(GOOD)
    assert not batch
    p = doc.to_problem()
    assert p.n == 2 and p.level_names == ["eq", "L2"]
    assert p.x_lb[1] == -math.inf and p.x_ub[1] == 2
    assert p.hard.lb[0] == -math.inf and p.hard.ub[0] == 1.5
    assert p.levels[0].gamma == 3
    assert p.levels[1].rows.lb[0] == -math.inf and p.levels[1].rows.ub[1] == math.inf


def test_document_round_trip_keeps_the_optimum() -> None:
    p = random_problem(4, seed=1)
    text = json.dumps(problem_to_document(p))
    (doc,), _ = parse_documents(json.loads(text))
    a, b = solve(p, method="slp"), solve(doc.to_problem(), method="slp")
    np.testing.assert_allclose(a.violations, b.violations, atol=1e-12)


def test_batch_is_a_list() -> None:
    docs, batch = parse_documents([GOOD, GOOD])
    assert batch and len(docs) == 2


@pytest.mark.parametrize(
    ("patch", "field"),
    [
        ({"n": 0}, "n"),
        ({"n": -3}, "n"),
        ({"levels": [{"A": [[1, 2, 3]], "lb": [0]}]}, "levels[0].A[0]"),
        ({"levels": [{"A": [[1, 2]], "lb": [0, 1]}]}, "levels[0].lb"),
        ({"levels": [{"A": []}]}, "levels[0].A"),
        ({"levels": [{"A": [[1, math.nan]]}]}, "levels[0].A[0][1]"),
        ({"levels": [{"A": [[1, math.inf]]}]}, "levels[0].A[0][1]"),
        ({"levels": [{"A": [[1, 1]], "lb": [2], "ub": [1]}]}, "levels[0]: lb[0] = 2.0 > ub[0]"),
        ({"bounds": {"lb": [0, 0, 0]}}, "bounds.lb"),
        ({"bounds": {"lb": [1, 0], "ub": [0, 0]}}, "bounds: lb[0]"),
        ({"hard": {"A": [[1]]}}, "hard.A[0]"),
        ({"levels": [{"A": [[1, 1]], "gamma": -1}]}, "levels[0].gamma"),
        ({"levels": [{"A": [[1, 1]], "name": "x"}, {"A": [[1, 1]], "name": "x"}]}, "unique"),
        ({"levels": [{"A": [[1, 1]], "weight": 2}]}, "levels[0].weight"),
        (
            {"rate_bounds": {"x_prev": [0, 0], "rate_lb": [1, 0], "rate_ub": [0, 0], "ts": 0.1}},
            "rate_bounds: rate_lb[0]",
        ),
        (
            {"rate_bounds": {"x_prev": [0, 0], "rate_lb": [0, 0], "rate_ub": [0, 0], "ts": 0}},
            "rate_bounds.ts",
        ),
    ],
)
def test_invalid_documents_name_the_field(patch: dict, field: str) -> None:
    with pytest.raises(DocumentError) as err:
        parse_documents({**GOOD, **patch})
    assert field in str(err.value), str(err.value)


def test_batch_errors_carry_the_index() -> None:
    with pytest.raises(DocumentError, match=r"\[1\]\.n"):
        parse_documents([GOOD, {**GOOD, "n": 0}])


@pytest.mark.parametrize("data", ["text", 3, None, []])
def test_non_documents_are_refused(data: object) -> None:
    with pytest.raises(DocumentError):
        parse_documents(data)
