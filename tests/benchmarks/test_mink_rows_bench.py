"""The row-building benchmark of the mink adapter, small: outputs only (never timing)."""

from __future__ import annotations

import csv
from pathlib import Path

from taskstack.benchmarks import mink_rows


def test_writes_one_row_per_scene(tmp_path: Path) -> None:
    """A short run writes each scene's three medians and their ratio to mink_rows.csv."""
    assert mink_rows.main(["--steps", "3", "--out", str(tmp_path)]) == 0
    with (tmp_path / "mink_rows.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [r["scene"] for r in rows] == list(mink_rows.SCENES)
    for r in rows:
        assert float(r["compiled_us"]) > 0.0 and float(r["mink_path_us"]) > 0.0


def test_refuses_no_steps(tmp_path: Path) -> None:
    """--steps 0 is refused with exit code 2."""
    assert mink_rows.main(["--steps", "0", "--out", str(tmp_path)]) == 2
