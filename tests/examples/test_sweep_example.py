"""The sweep example runs as a user runs it (``taskstack sweep``, a fresh process) and its
table says what its comment promises."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from statistics import median

from taskstack.server.sweep.cells import expand
from taskstack.server.sweep.spec import load_spec
from taskstack.server.sweep.table import read_table
from taskstack.tolerances import HARD_LEVEL_APPLIED

from tests.examples.running import EXAMPLES, TIMEOUT

SPEC = EXAMPLES / "10_sweep_methods.yaml"


def test_sweep_example_compares_four_methods_on_the_same_scenes(tmp_path: Path) -> None:
    """16 ok cells, 4 methods × 4 seeds; the LP methods actuate fewer joints than hqp; a rerun
    runs nothing."""
    cmd = [sys.executable, "-m", "taskstack.server.cli", "sweep", str(SPEC), "--workers", "2",
           "--out", "out", "--no-progress"]  # fmt: skip
    for expected in ("16 cells, 0 already done, 16 run", "16 cells, 16 already done, 0 run"):
        done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True,
                              timeout=TIMEOUT, check=False)  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
        assert expected in done.stdout
    rows = read_table(tmp_path / "out")
    assert len(rows) == 16 and all(r["status"] == "ok" for r in rows)
    by = {m: [r for r in rows if r["method"] == m] for m in ("wlp-adaptive", "slp", "dt", "hqp")}
    assert all(sorted(r["seed"] for r in v) == [0, 1, 2, 3] for v in by.values())
    joints = {m: median(r["joints_actuated_mean"] for r in v) for m, v in by.items()}
    assert max(joints["slp"], joints["dt"], joints["wlp-adaptive"]) < joints["hqp"]
    assert all(r["hard_violation_max"] <= HARD_LEVEL_APPLIED for r in rows)
    summary = (tmp_path / "out" / "summary.md").read_text()
    assert "| metric | dt | hqp | slp | wlp-adaptive |" in summary


def test_the_200_cell_spec_pairs_four_methods_over_fifty_start_states() -> None:
    """``10_sweep_dual_arm_200.yaml``: 200 cells, each seed once per method, targets unmoved."""
    spec = load_spec(EXAMPLES / "10_sweep_dual_arm_200.yaml")
    cells = expand(spec)
    assert len(cells) == 200 and spec.perturb.target_sigma == 0.0
    pairs = {(c.axes["method"], c.axes["seed"]) for c in cells}
    assert pairs == {(m, s) for m in ("wlp-adaptive", "slp", "dt", "hqp") for s in range(50)}
