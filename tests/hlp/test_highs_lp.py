"""HighsLP's public options and its count of failed first runs (taskstack.hlp.backends.highs)."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.model import BackendStatus, LinearModel


def _model() -> LinearModel:
    rng = np.random.default_rng(0)
    return LinearModel(-np.ones(6), rng.normal(size=(8, 6)), np.full(8, -1.0), np.full(8, 1.0),
                       np.full(6, -5.0), np.full(6, 5.0))  # fmt: skip


def test_set_option_reaches_highs_and_refuses_an_unknown_name() -> None:
    """An iteration limit of 0 set through set_option stops the run; a bad name is a ValueError."""
    lp = HighsLP(check_basis=False)
    lp.set_option("simplex_iteration_limit", 0)
    lp.load(_model())
    assert lp.solve().status == BackendStatus.ITERATION_LIMIT
    with pytest.raises(ValueError, match="HiGHS option 'no_such_option'"):
        lp.set_option("no_such_option", 1)


def test_a_first_run_ending_in_an_error_is_counted_and_retried() -> None:
    """A dual run stopped by an objective bound is an error status: counted, then answered by
    the primal retry with the optimum of the plain LP."""
    plain = HighsLP(check_basis=False)
    plain.load(_model())
    ref = plain.solve()
    lp = HighsLP(check_basis=False)
    lp.set_option("objective_bound", -1e9)
    lp.load(_model())
    got = lp.solve()
    assert plain.first_run_errors == 0 and lp.first_run_errors == 1
    assert got.status == BackendStatus.OPTIMAL and got.objective == pytest.approx(ref.objective)
