"""``taskstack bench sweep``: every measure is a row of the table and the CSV (times never
asserted)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from taskstack.server.cli import main

MEASURES = ["start-up", "headless run (own loop time)", "cell (sweep wall / cells)",
            "per-cell overhead / run", "throughput", "empty cell round trip", "start-up",
            "throughput", "empty cells dispatched", "throughput 2 workers / 1"]  # fmt: skip


def test_bench_sweep_writes_a_row_per_measure(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A tiny run of the local engine: the ten measures, their units and verdicts, in order."""
    argv = ["bench", "sweep", "--cells", "2", "--overhead-cells", "1", "--duration", "0.1",
            "--noop", "5", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "per-cell overhead / run" in text and "≥ 1.8" in text
    with (tmp_path / "sweep.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["measure"] for r in rows] == MEASURES
    assert [r["workers"] for r in rows] == ["1"] * 6 + ["2"] * 4
    assert {r["met"] for r in rows if r["target"]} <= {"met", "missed"}
    assert all(float(r["value"]) > 0 for r in rows)


def test_bench_sweep_refuses_empty_sizes(capsys: pytest.CaptureFixture[str]) -> None:
    """``--cells 0`` exits 2 with the reason."""
    assert main(["bench", "sweep", "--cells", "0"]) == 2
    assert "≥ 1" in capsys.readouterr().err
