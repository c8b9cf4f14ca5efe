"""The recording file: a run written and read back is the same run, with the same figures."""

from __future__ import annotations

import json

import numpy as np
import pytest
from taskstack.presets import load_preset
from taskstack.server.sim.headless import HeadlessRun, run_preset
from taskstack.server.sim.recording import (
    FORMAT,
    Recording,
    RecordingError,
    dumps,
    from_records,
    loads,
)

DURATION = 0.5  # [s]


def recording_of(run: HeadlessRun, preset_name: str) -> Recording:
    """The recording of a headless run of ``preset_name``."""
    preset = load_preset(preset_name)
    experiment = preset.model_dump(mode="json", exclude={"task_sets"}, exclude_none=True)
    return from_records(
        run.records, experiment=experiment, ts=run.metrics.ts, joints=run.joint_names,
        method=run.metrics.method, regularization=run.metrics.regularization,
        wall_time_s=run.metrics.wall_time_s,
        stacks=[{"version": 1, "step": 0, "document": experiment["stack"]}],
    )  # fmt: skip


@pytest.fixture(scope="module")
def run() -> HeadlessRun:
    return run_preset(load_preset("dual_arm_assembly"), duration=DURATION)


@pytest.mark.parametrize("compress", [False, True])
def test_round_trip_keeps_every_record_and_figure(run, compress):
    """Written (JSON or gzip) and read back, every record and the metrics are the run's own."""
    rec = recording_of(run, "dual_arm_assembly")
    raw = dumps(rec, compress=compress)
    assert raw[:2] == (b"\x1f\x8b" if compress else b'{"')
    back = loads(raw)
    assert len(back.records) == len(run.records) == run.metrics.steps
    for a, b in zip(run.records, back.records, strict=True):
        assert json.dumps(a.to_json()) == json.dumps(b.to_json())
        np.testing.assert_array_equal(a.q, b.q)
    assert back.metrics().to_json() == run.metrics.to_json()
    assert json.loads(dumps(rec))["metrics"] == run.metrics.to_json()
    assert back.joints == run.joint_names and back.stacks == rec.stacks


def test_non_finite_figures_survive_as_null(run):
    """A failed step's NaN violations are null in the file and NaN again when read."""
    rec = recording_of(run, "dual_arm_assembly")
    data = json.loads(dumps(rec))
    data["records"][0]["violations"] = [None] * len(data["records"][0]["violations"])
    back = loads(json.dumps(data).encode())
    assert all(np.isnan(v) for v in back.records[0].violations)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d.update(format="other"), "format"),
        (lambda d: d.update(version=99), "version"),
        (lambda d: d.pop("ts"), "ts"),
        (lambda d: d["records"][1].pop("q"), "records.1.q"),
        (lambda d: d["records"][2].update(t="soon"), "records.2.t"),
        (lambda d: d["records"][0].update(q=[0.0]), "records.0.q"),
        (lambda d: d["records"][0].update(violations=[]), "records.0.violations"),
    ],
)
def test_a_bad_file_names_its_field(run, change, field):
    """Each kind of damage is refused with the field it is in."""
    data = json.loads(dumps(recording_of(run, "dual_arm_assembly")))
    change(data)
    with pytest.raises(RecordingError) as err:
        loads(json.dumps(data).encode())
    assert err.value.field == field


def test_not_json_is_refused():
    """Bytes that are not JSON (nor gzip) are refused as such."""
    with pytest.raises(RecordingError, match="not valid JSON"):
        loads(b"\x00garbage")
    with pytest.raises(RecordingError, match=FORMAT):
        loads(b'{"format": "x"}')
