"""The table without pyarrow: CSV, read back with its types; timings told apart."""

from __future__ import annotations

from pathlib import Path

import pytest
from taskstack.server.sweep import table


def test_csv_round_trip_when_pyarrow_is_missing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Rows come back sorted by id with ints, floats, bools and empty cells as written."""
    monkeypatch.setattr(table, "has_parquet", lambda: False)
    rows = [
        {"cell_id": "b", "status": "ok", "seed": 1, "gamma": 2.5, "truncated": False},
        {"cell_id": "a", "status": "timeout", "seed": 0, "message": "cut", "x.y": 1e-9},
    ]
    path = table.write_table(rows, tmp_path)
    assert path.name == "cells.csv"
    assert table.read_table(tmp_path) == sorted(rows, key=lambda r: r["cell_id"])


def test_timings_are_dropped_for_comparison() -> None:
    """Measured times are timings, metrics are not; NaN compares as missing."""
    assert table.is_timing("solve_time_us_p95") and table.is_timing("wall_time_ms")
    assert table.is_timing("cell_wall_s") and not table.is_timing("joints_actuated_mean")
    a = [{"cell_id": "a", "wall_time_s": 1.0, "v": float("nan"), "k": 1}]
    b = [{"cell_id": "a", "wall_time_s": 2.0, "k": 1}]
    assert table.without_timings(a) == table.without_timings(b)
