"""`taskstack bench step --ts`: the closed loop at another period, its table and its targets."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest
from taskstack.benchmarks import step_rate
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.presets import load_preset

WLP = SolverSettings(Method.WLP, Regularization.L1, QPBackend.DAQP)


def test_one_millisecond_is_the_1khz_preset_and_other_periods_the_base_preset() -> None:
    """At 1 ms the preset is dual_arm_assembly_1khz; at 2 ms the base preset at that period."""
    assert step_rate.preset_at(0.001).name == "dual_arm_assembly_1khz"
    two = step_rate.preset_at(0.002)
    base = load_preset("dual_arm_assembly")
    assert two.stack.solver.ts == 0.002
    assert two.stack.levels == base.stack.levels and two.initial_state == base.initial_state


def test_an_out_of_range_period_is_refused_by_the_document() -> None:
    """A period the stack document refuses is a validation error naming the field."""
    with pytest.raises(ValueError, match="ts"):
        step_rate.preset_at(-0.001)


def test_headless_runs_are_deterministic_and_report_every_step() -> None:
    """Two unbudgeted runs (the reference of the live-budget run) apply the same commands,
    step by step, and the run reports one row of times over all its steps."""
    preset = step_rate.preset_at(0.001)
    first = step_rate.closed_loop(preset, WLP, 60, budget=False)
    again = step_rate.closed_loop(preset, WLP, 60, budget=False)
    assert first.commands.shape == (60, 17) and np.any(first.commands != 0.0)
    np.testing.assert_array_equal(first.commands, again.commands)
    row = first.row()
    assert row["steps"] == 60 and row["config"] == "wlp-l1" and row["failures"] == 0
    assert row["cpu_max_us"] >= row["cpu_median_us"] > 0.0


def test_run_prints_and_writes_its_table_and_targets(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``run`` prints a row and two targets per configuration and writes both CSV files."""
    args = argparse.Namespace(ts=0.001, steps=20, out=str(tmp_path))
    assert step_rate.run(args) == 0
    text = capsys.readouterr().out
    for label in ("wlp-l1", "wlp-adaptive-l1", "hqp-l2 (daqp)"):
        assert f"{label}: no step's CPU time over Ts (1000 µs)" in text, label
        assert f"{label}: commands equal to the headless run's" in text, label
    assert (tmp_path / "step_rate.csv").read_text().count("\n") == 4  # header + 3 rows
    assert (tmp_path / "step_rate_targets.csv").read_text().count("\n") == 7
