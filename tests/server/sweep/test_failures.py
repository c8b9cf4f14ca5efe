"""A crashed or hung cell is recorded with its status and retried once; the others run."""

from __future__ import annotations

from pathlib import Path

import pytest
from taskstack.server.sweep.cells import expand
from taskstack.server.sweep.local_pool import LocalPool
from taskstack.server.sweep.runner import run_sweep
from taskstack.server.sweep.spec import parse_spec
from taskstack.server.sweep.table import read_table

from tests.server.sweep.cell_functions import MARKS
from tests.server.sweep.specs import SMALL

FUNCTIONS = "tests.server.sweep.cell_functions"
SPEC = {**SMALL, "axes": {"method": ["slp"], "duration": 0.2}, "seeds": 3, "timeout_s": 30}


def _sweep(tmp_path: Path, function: str, spec_data: dict, **pool: float) -> list[dict]:
    spec = parse_spec(spec_data)
    engine = LocalPool(2, f"{FUNCTIONS}:{function}", spec.timeout_s, **pool)
    try:
        report = run_sweep(spec, expand(spec), engine, tmp_path / "out", progress=False)
    finally:
        engine.close()
    assert report.ran == 3
    return sorted(read_table(tmp_path / "out"), key=lambda r: r["seed"])


def test_a_crash_is_retried_once_and_then_runs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Seed 0 kills its worker on the first attempt: its row is the second attempt's, ok."""
    monkeypatch.setenv(MARKS, str(tmp_path))
    rows = _sweep(tmp_path, "crash_once", SPEC)
    assert [(r["status"], r["attempts"]) for r in rows] == [("ok", 2), ("ok", 1), ("ok", 1)]
    assert len(list(tmp_path.glob("*"))) == 2  # one mark and the out folder: one crash only


def test_a_cell_that_always_crashes_is_recorded_after_two_attempts(tmp_path: Path) -> None:
    """Seed 0 crashes twice: recorded as crashed, attempts 2, the others ok."""
    rows = _sweep(tmp_path, "always_crash", SPEC)
    assert [(r["status"], r["attempts"]) for r in rows] == [("crashed", 2), ("ok", 1), ("ok", 1)]
    assert "exited" in rows[0]["message"] or "died" in rows[0]["message"]


def test_a_hung_cell_is_killed_at_its_deadline_and_recorded(tmp_path: Path) -> None:
    """Seed 0 never returns: killed past its budget twice, recorded as timeout."""
    rows = _sweep(tmp_path, "hang", {**SPEC, "timeout_s": 1.0}, grace_s=0.5)
    assert [(r["status"], r["attempts"]) for r in rows] == [("timeout", 2), ("ok", 1), ("ok", 1)]
