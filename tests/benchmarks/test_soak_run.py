"""``taskstack bench soak`` for a few seconds against a real server: no 5xx, the table written."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

from taskstack.benchmarks import soak


def test_a_short_soak_ends_without_5xx_and_writes_its_table(tmp_path: Path) -> None:
    """12 s of every client (RSS against its first sample, ± 100 %: no minute-1 sample in so
    short a run): no 5xx, a stopped server, one CSV row per target and invariant."""
    parser = argparse.ArgumentParser()
    soak.add_arguments(parser)
    args = parser.parse_args(["--minutes", "0.2", "--preset-every", "4", "--memory-after", "0",
                              "--memory-tolerance", "1.0", "--out", str(tmp_path)])  # fmt: skip
    soak.run(args)
    with (tmp_path / "soak.csv").open(encoding="utf-8") as fh:
        rows = {r["name"]: r for r in csv.DictReader(fh)}
    details = json.loads((tmp_path / "soak.json").read_text())
    assert rows["requests (2xx / 4xx / 5xx, shed)"]["met"] == "met", details["errors_5xx"]
    assert rows["Ctrl-C → exit"]["met"] == "met", rows["Ctrl-C → exit"]
    assert all(f"invariant: {check}" in rows for check in soak.CHECKS)
    assert {"solve", "invalid edit", "GET health"} <= set(details["actions"])
