"""``taskstack sweep``: a bad spec exits 2 naming the field; a good one writes the results."""

from __future__ import annotations

from pathlib import Path

import pytest
from taskstack.server.cli import main

from tests.server.sweep.specs import SMALL, write_spec

BAD = [
    ({**SMALL, "axes": {"method": ["wlp", "fast"]}}, "axes.method.1"),
    ({**SMALL, "axes": {"gamma": {"uniform": [1, 10]}}}, "axes.gamma"),
    ({**SMALL, "axes": {"ts": [0.005, 2.0]}}, "axes.ts.1"),
    ({**SMALL, "axes": {"colour": ["red"]}}, "axes.colour"),
    ({**SMALL, "targets": ["no_such_preset"]}, "targets.0"),
    ({**SMALL, "targets": []}, "targets"),
    ({**SMALL, "seeds": 0}, "seeds"),
    ({**SMALL, "perturb": {"start_q_sigma": -1}}, "perturb.start_q_sigma"),
    ({"kind": "problems", "family": {"levels": [1]}}, "family.levels.0"),
    ({"kind": "problems", "family": {"levels": [3]}, "axes": {"ts": [0.01]}}, "axes.ts"),
]


@pytest.mark.parametrize(("data", "field"), BAD, ids=[f for _, f in BAD])
def test_bad_spec_exits_2_naming_the_field(
    tmp_path: Path, data: dict, field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """The message on stderr starts a line with the offending field; nothing is written."""
    spec = write_spec(tmp_path, data)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert f"  {field}: " in err, err
    assert not (tmp_path / "out").exists()


def test_unreadable_and_invalid_yaml_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A missing file and a file that is not YAML are refused with exit 2."""
    assert main(["sweep", str(tmp_path / "none.yaml"), "--out", str(tmp_path)]) == 2
    assert "cannot read" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("axes: [unclosed", encoding="utf-8")
    assert main(["sweep", str(bad), "--out", str(tmp_path)]) == 2
    assert "not valid YAML" in capsys.readouterr().err


def test_sweep_writes_table_summary_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two cells: the summary has a column per method and a box plot per metric."""
    data = {**SMALL, "axes": {"method": ["slp", "dt"], "duration": 0.2}, "seeds": 1}
    spec = write_spec(tmp_path, data)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--no-progress"]) == 0
    assert "2 cells, 0 already done, 2 run" in capsys.readouterr().out
    summary = (out / "summary.md").read_text()
    assert "| metric | dt | slp |" in summary and "| cells ok | 1 | 1 |" in summary
    assert (out / "plots" / "joints_actuated_mean.png").read_bytes()[:4] == b"\x89PNG"
