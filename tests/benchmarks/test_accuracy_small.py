"""Small accuracy benchmark: correctness only (never timing)."""

from __future__ import annotations

from typing import Any

import pytest
from taskstack.benchmarks import accuracy
from taskstack.hlp.result import Status

PROBLEMS = 20
SEED = 7

Run = tuple[list[accuracy.Cell], list[dict[str, Any]]]


@pytest.fixture(scope="module")
def run() -> Run:
    raw: list[dict[str, Any]] = []
    cells = accuracy.run_accuracy(problems=PROBLEMS, seed=SEED, show_progress=False, raw=raw)
    return cells, raw


def test_every_method_and_level_count_ran(run: Run) -> None:
    cells, _ = run
    assert {c.levels for c in cells} == set(accuracy.LEVELS)
    assert {c.spec.label for c in cells} == {m.label for m in accuracy.METHODS}
    for c in cells:
        assert c.solved == PROBLEMS, (c.spec.label, c.levels)


def test_slp_reference_solves_everything(run: Run) -> None:
    cells, _ = run
    for c in cells:
        if c.spec.label == "slp":
            assert c.failures == {}, (c.levels, c.failures)


def test_adaptive_matches_slp_on_every_problem(run: Run) -> None:
    cells, _ = run
    for c in cells:
        if c.spec.label == accuracy.ADAPTIVE:
            assert c.correct == PROBLEMS, (c.levels, c.summary())


def test_statuses_are_reported_never_silent(run: Run) -> None:
    """Every solve is optimal or carries a solver status; a failure never counts as correct."""
    _, raw = run
    statuses = {s.value for s in Status}
    assert len(raw) == PROBLEMS * len(accuracy.LEVELS) * len(accuracy.METHODS)
    for row in raw:
        assert row["status"] in statuses, row
        if row["status"] != Status.OPTIMAL.value:
            assert not row["match"], row
            assert row["message"], row  # the reason is reported


def test_summary_has_the_table_columns(run: Run) -> None:
    cells, _ = run
    s = cells[0].summary()
    for key in ("levels", "method", "accuracy", "mean_wall_ms", "median_wall_ms", "mean_solves",
                "corrected", "slp_fallback", "failures", "letter_accuracy"):  # fmt: skip
        assert key in s
