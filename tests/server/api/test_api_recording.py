"""Recording the live run: every step kept, the stack's versions, the figures of the file."""

from __future__ import annotations

import json

from taskstack.server.sim.recording import loads

from tests.server.api.conftest import *  # noqa: F403 — the loop and client fixtures
from tests.server.api.conftest import wait_for


def test_record_keeps_every_step_and_stack_version(client):
    """A recording over an edit has consecutive steps, both stack versions and its figures."""
    r = client.post("/api/recording/start")
    assert r.status_code == 200 and r.json()["recording"] is True, r.text
    assert wait_for(lambda: client.get("/api/recording/status").json()["steps"] > 100)
    assert client.patch("/api/stack/levels/2", json={"gamma": 33.0}).status_code == 200
    edited = client.get("/api/stack").json()["version"]
    assert wait_for(lambda: client.get("/api/recording/status").json()["steps"] > 300)
    stop = client.post("/api/recording/stop").json()
    assert stop["recording"] is False and stop["ended"] == "stopped"
    data = client.get("/api/recording").json()
    rec = loads(json.dumps(data).encode())
    steps = [r.step for r in rec.records]
    assert steps == list(range(steps[0], steps[0] + len(steps)))  # none missed
    assert len(steps) == stop["steps"] > 300
    versions = [s["version"] for s in rec.stacks]
    assert versions[-1] == edited and len(versions) >= 2
    assert {r.stack_version for r in rec.records} <= set(versions)
    came = next(r.step for r in rec.records if r.stack_version == edited)
    assert rec.stacks[-1]["step"] == came  # the step the edit came in force
    assert rec.stacks[-1]["document"]["levels"][2]["gamma"] == 33.0
    assert rec.experiment["model"] == "dual_iiwa" and rec.records[0].q.size == len(rec.joints)
    assert rec.metrics().to_json() == stop["metrics"] == data["metrics"]


def test_a_reset_ends_the_recording(client):
    """A reset starts a new run: the recording ends there, saying so."""
    client.post("/api/recording/start")
    assert wait_for(lambda: client.get("/api/recording/status").json()["steps"] > 20)
    client.post("/api/sim/reset")
    assert wait_for(lambda: client.get("/api/recording/status").json()["ended"] == "reset")
    assert client.get("/api/recording").status_code == 200


def test_no_recording_is_404(live):
    """Before any recording ended there is no file to download."""
    from fastapi.testclient import TestClient
    from taskstack.server.api import create_app

    with TestClient(create_app(live=live)) as fresh:
        r = fresh.get("/api/recording")
        assert r.status_code == 404 and r.json()["detail"][0]["field"] == "recording"
