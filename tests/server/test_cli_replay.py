"""`taskstack replay FILE --metrics`: the recorded run's own figures; a bad file exits 2."""

from __future__ import annotations

import json

import pytest
from taskstack.presets import load_preset
from taskstack.server.cli import main
from taskstack.server.sim.headless import run_preset
from taskstack.server.sim.recording import dumps

from tests.server.sim.test_recording import recording_of

DURATION = 0.5  # [s]


@pytest.fixture(scope="module")
def run():
    return run_preset(load_preset("didactical"), duration=DURATION)


@pytest.mark.parametrize("name", ["rec.json", "rec.json.gz"])
def test_replay_metrics_equal_the_runs(run, tmp_path, name, capsys):
    """The metrics a replay writes are those the run computed, field for field."""
    path = tmp_path / name
    path.write_bytes(dumps(recording_of(run, "didactical"), compress=name.endswith(".gz")))
    out = tmp_path / "m.json"
    assert main(["replay", str(path), "--metrics", str(out)]) == 0
    assert json.loads(out.read_text()) == run.metrics.to_json()
    assert f"{run.metrics.steps} recorded steps" in capsys.readouterr().out


def test_replay_writes_plots(run, tmp_path):
    """--plots writes the headless run's PNGs from the recorded steps."""
    path = tmp_path / "rec.json"
    path.write_bytes(dumps(recording_of(run, "didactical")))
    assert main(["replay", str(path), "--plots", str(tmp_path / "plots")]) == 0
    assert list((tmp_path / "plots").glob("*.png"))


def test_a_bad_file_exits_2_naming_the_field(run, tmp_path, capsys):
    """A record without q is refused with exit 2 and the field's name; no traceback."""
    data = json.loads(dumps(recording_of(run, "didactical")))
    del data["records"][3]["q"]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert "records.3.q: missing" in err and "Traceback" not in err


def test_a_missing_file_exits_2(tmp_path, capsys):
    """An unreadable path exits 2 and says it cannot be read."""
    assert main(["replay", str(tmp_path / "none.json")]) == 2
    assert "cannot read" in capsys.readouterr().err
