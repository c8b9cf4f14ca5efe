"""``taskstack.benchmarks.reproduce`` end to end on a very short run (machinery, not numbers)."""

from __future__ import annotations

import json

from taskstack.benchmarks.reproduce import main


def test_reproduce_writes_report_plots_and_metrics(tmp_path):
    rc = main(["--out", str(tmp_path), "--only", "didactical", "--duration", "0.1",
               "--budget", "30"])  # fmt: skip
    assert rc == 0
    report = (tmp_path / "REPORT.md").read_text()
    assert "## Didactical example" in report and "WLP-ℓ1" in report and "HQP" in report
    assert (tmp_path / "didactical_fig2.png").stat().st_size > 0
    m = json.loads((tmp_path / "didactical_wlp_l1.json").read_text())
    assert m["steps"] == 20 and m["method"] == "wlp" and not m["truncated"]
