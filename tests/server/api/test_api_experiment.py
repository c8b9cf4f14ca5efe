"""Nothing lost on export: a saved stack or experiment runs headless to the same result."""

from __future__ import annotations

import json

import pytest
from taskstack.presets import load_preset
from taskstack.server.sim.headless import load_target, run_preset, start_note

DURATION = 2.0  # [s]


@pytest.fixture(scope="module")
def preset_progress() -> dict[str, float]:
    return run_preset(load_preset("dual_arm_assembly"), duration=DURATION).metrics.progress_final


def test_a_saved_stack_runs_from_its_own_start(client, tmp_path, preset_progress):
    doc = client.get("/api/stack").json()["document"]
    assert doc["start"]["q"] and doc["robot"] == "dual_iiwa"
    path = tmp_path / "stack.json"
    path.write_text(json.dumps(doc))
    target = load_target(str(path))
    assert start_note(target) is None  # it names its start state
    got = run_preset(target, duration=DURATION).metrics.progress_final
    assert got == pytest.approx(preset_progress, abs=1e-9)
    assert preset_progress["s_left"] > 0.4  # a run that moved, not two idle ones


def test_a_stack_without_start_says_what_it_assumes(tmp_path):
    doc = load_preset("dual_arm_assembly").stack.model_dump(mode="json", exclude_none=True)
    path = tmp_path / "bare.json"
    path.write_text(json.dumps(doc))
    note = start_note(load_target(str(path)))
    assert note is not None and "neutral configuration" in note


def test_experiment_round_trip(client, tmp_path, preset_progress):
    client.patch("/api/stack/levels/2", json={"gamma": 77.0})  # an edited experiment
    exp = client.get("/api/experiment").json()
    assert exp["model"] == "dual_iiwa" and exp["stack"]["levels"][2]["gamma"] == 77.0
    before = client.get("/api/stack").json()["document"]
    r = client.put("/api/experiment", json=exp)
    assert r.status_code == 200, r.text
    assert client.get("/api/stack").json()["document"] == before
    assert client.put("/api/experiment", json={"model": "dual_iiwa"}).status_code == 422
    path = tmp_path / "exp.json"
    path.write_text(json.dumps(exp))
    run = run_preset(load_target(str(path)), duration=DURATION)
    assert run.metrics.failures == 0 and run.metrics.progress_final["s_left"] > 0.4
