"""A scene cell is the headless run with the cell's settings, flattened into one row."""

from __future__ import annotations

import gc

import pytest
from taskstack.server.sweep.cells import expand
from taskstack.server.sweep.scene_cell import run_scene_cell
from taskstack.server.sweep.spec import parse_spec
from taskstack.server.sweep.worker import DEFAULT_CELL_FUNCTION, execute

from tests.server.sweep.specs import SMALL


def _cell(**changes: object) -> dict:
    return expand(parse_spec({**SMALL, **changes}))[0].payload()


def test_row_has_the_runs_settings_and_per_level_figures(monkeypatch: pytest.MonkeyPatch) -> None:
    """Method, period and rate bound reach the run; the row names each level's violations; the
    heap is settled."""
    axes = {"method": "dt", "regularization": "l1", "ts": 0.01, "rate_bound": 1.0,
            "duration": 0.2}  # fmt: skip
    row = run_scene_cell(_cell(axes=axes, seeds=1))
    assert (row["method"], row["regularization"], row["steps"]) == ("dt", "l1", 20)
    assert gc.get_freeze_count() > 0
    assert row["acceleration_command_max"] <= 1.0 + 1e-6  # the preset alone allows 2.618
    for level in ("vertical_tools_and_collision", "paths", "left_progress", "right_progress"):
        assert row[f"violation_mean.{level}"] <= row[f"violation_p95.{level}"] + 1e-12
        assert row[f"violation_p95.{level}"] <= row[f"violation_max.{level}"] + 1e-12
    assert {"progress.s_left", "progress.s_right", "solve_time_us_p95"} <= set(row)
    assert "status" not in row  # a completed run: the worker marks it ok


def test_a_cell_past_its_budget_is_a_timeout_with_the_steps_done() -> None:
    """A budget far below the run: cut between steps and recorded as timeout."""
    row = run_scene_cell(_cell(axes={"method": "slp", "duration": 5.0}, seeds=1,
                               timeout_s=0.01))  # fmt: skip
    assert row["status"] == "timeout" and 0 < row["steps"] < 1000
    assert "/1000 steps" in row["message"]


def test_a_cell_that_cannot_run_is_an_error_row_naming_why() -> None:
    """A robot without a scene: the worker's row says ``error`` with the session's reason."""
    row = execute(DEFAULT_CELL_FUNCTION, _cell(axes={"robot": "no_such_robot"}, seeds=1))
    assert row["status"] == "error" and "no_such_robot" in row["message"]
    assert row["cell_wall_s"] >= 0.0
