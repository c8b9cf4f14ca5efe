"""Every endpoint of the REST API, through FastAPI's TestClient."""

from __future__ import annotations

import time

import pytest
from taskstack.presets import list_presets, load_preset
from taskstack.server.api.ws_models import TelemetryMessage
from taskstack.server.live import LiveClient
from taskstack.server.live.loop import TELEMETRY_RATE
from taskstack.stack import StackDocument

from tests.server.api.conftest import sim_advances, wait_for


def levels_of(body: dict) -> list[list[str]]:
    return [[t["name"] for t in lv["tasks"]] for lv in body["document"]["levels"]]


def test_health(client):
    r = client.get("/api/health")
    assert r.status_code == 200
    body = r.json()
    assert body["status"] == "ok" and body["preset"] == "dual_arm_assembly"
    assert body["running"] and not body["paused"]
    assert body["viser_url"] == "http://127.0.0.1:8080"
    assert sim_advances(client)


def test_presets_list_and_switch(client, live: LiveClient):
    body = client.get("/api/presets").json()
    assert [p["name"] for p in body["presets"]] == list_presets()
    assert body["current"] == "dual_arm_assembly"
    gen = live.status().generation
    r = client.post("/api/session/preset", json={"name": "didactical"})
    assert r.status_code == 200, r.text
    assert r.json()["preset"] == "didactical" and r.json()["generation"] == gen + 1
    assert client.get("/api/stack").json()["document"]["name"] == "didactical"
    assert sim_advances(client)
    r = client.post("/api/session/preset", json={"name": "nope"})
    assert r.status_code == 404 and r.json()["detail"][0]["field"] == "body.name"
    assert client.post("/api/session/preset", json={}).status_code == 422


def test_get_and_put_stack_round_trip(client):
    before = client.get("/api/stack").json()
    StackDocument.model_validate(before["document"])
    r = client.put("/api/stack", json=before["document"])
    assert r.status_code == 200, r.text
    assert r.json()["version"] == before["version"] + 1
    assert r.json()["document"] == before["document"]
    assert client.get("/api/stack").json()["version"] == before["version"] + 1


def test_move_task_between_levels_new_level_and_empty_level_removed(client):
    before = levels_of(client.get("/api/stack").json())
    n = len(before)
    r = client.post("/api/stack/move", json={"task": "left_progress_rate", "level": n})
    assert r.status_code == 200, r.text
    after = levels_of(r.json())
    # left_progress (level 3) emptied → gone; a new lowest level holds the task
    assert len(after) == n and after[-1] == ["left_progress_rate"]
    assert ["left_progress_rate"] not in after[:-1]
    r = client.post("/api/stack/move", json={"task": "right_path", "level": 1, "index": 0})
    assert levels_of(r.json())[1][0] == "right_path"
    assert client.post("/api/stack/move", json={"task": "x", "level": 1}).status_code == 404
    r = client.post("/api/stack/move", json={"task": "right_path", "level": 99})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.level"
    r = client.post("/api/stack/move", json={"task": "right_path", "level": 2, "index": 50})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.index"


def test_move_levels(client):
    names = [lv["name"] for lv in client.get("/api/stack").json()["document"]["levels"]]
    r = client.post("/api/stack/levels/move", json={"from": 4, "to": 1})
    assert r.status_code == 200, r.text
    got = [lv["name"] for lv in r.json()["document"]["levels"]]
    assert got == [names[0], names[4], names[1], names[2], names[3]]
    r = client.post("/api/stack/levels/move", json={"from": 0, "to": 2})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.from"
    assert client.post("/api/stack/levels/move", json={"from": 1}).status_code == 422


def test_patch_level_gamma(client):
    r = client.patch("/api/stack/levels/2", json={"gamma": 42.0})
    assert r.status_code == 200 and r.json()["document"]["levels"][2]["gamma"] == 42.0
    r = client.patch("/api/stack/levels/2", json={"gamma": None})
    assert r.json()["document"]["levels"][2]["gamma"] is None
    for body, field in (({"gamma": -1}, "body.gamma"), ({"gamma": "x"}, "body.gamma")):
        r = client.patch("/api/stack/levels/2", json=body)
        assert r.status_code == 422 and r.json()["detail"][0]["field"] == field
    assert client.patch("/api/stack/levels/9", json={"gamma": 1}).status_code == 404
    assert client.patch("/api/stack/levels/0", json={"gamma": 1}).status_code == 422


def test_patch_task_enabled_and_parameters(client, live: LiveClient):
    r = client.patch("/api/stack/tasks/tool_clearance", json={"enabled": False})
    assert r.status_code == 200 and r.json()["disabled"] == ["tool_clearance"]
    assert any(t["name"] == "tool_clearance" for t in r.json()["document"]["levels"][1]["tasks"])
    # in force when the reply came: the next telemetry measures no clearance any more
    step = live.status().step
    assert wait_for(lambda: (r := live.latest()) is not None and r.step > step and r.measured
                    and r.distances == {})  # fmt: skip
    r = client.patch("/api/stack/tasks/tool_clearance", json={"enabled": True})
    assert r.json()["disabled"] == []
    r = client.patch("/api/stack/tasks/left_path", json={"parameters": {"end": [0.6, 0.2, 0.3]}})
    assert r.status_code == 200
    spec = r.json()["document"]["levels"][2]["tasks"][0]
    assert spec["end"] == [0.6, 0.2, 0.3]
    r = client.patch("/api/stack/tasks/left_path", json={"parameters": {"type": "x"}})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.parameters.type"
    r = client.patch("/api/stack/tasks/left_path", json={"parameters": {"gain": -2}})
    assert r.status_code == 422 and r.json()["detail"][0]["field"].endswith("gain")
    assert client.patch("/api/stack/tasks/nope", json={"enabled": True}).status_code == 404


def test_solver_get_put(client, live: LiveClient):
    body = client.get("/api/solver").json()
    assert body["method"] == "wlp-adaptive" and body["ts"] == 0.005
    assert body["qp_backend"] == "daqp"
    r = client.put(
        "/api/solver", json={"method": "slp", "gamma": 100.0, "rate_bound": 3.0, "ts": 0.01}
    )
    assert r.status_code == 200, r.text
    got = r.json()
    assert (got["method"], got["gamma"], got["rate_bound"], got["ts"]) == ("slp", 100, 3, 0.01)
    assert got["version"] == body["version"] + 1
    assert live.status().ts == 0.01 or wait_for(lambda: live.status().ts == 0.01)
    r = client.put("/api/solver", json={"ts": 0.0033})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.ts"
    r = client.put("/api/solver", json={"method": "simplex"})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.method"
    r = client.put("/api/solver", json={"gamma": None, "rate_bound": None})
    assert r.json()["gamma"] is None and r.json()["rate_bound"] is None
    options = client.get("/api/solver/options").json()
    assert "wlp-adaptive" in options["methods"] and options["qp_backends"] == ["daqp", "proxsuite"]


def test_sim_pause_step_resume_reset(client):
    r = client.post("/api/sim/pause")
    assert r.status_code == 200 and r.json()["paused"]
    t0 = r.json()["t"]
    time.sleep(0.1)
    assert client.get("/api/health").json()["t"] == t0
    r = client.post("/api/sim/step", json={"n": 4})
    assert r.json()["t"] == pytest.approx(t0 + 4 * 0.005)
    assert client.post("/api/sim/step").json()["t"] == pytest.approx(t0 + 5 * 0.005)
    assert client.post("/api/sim/step", json={"n": 0}).status_code == 422
    assert client.post("/api/sim/step", json={"n": 10**6}).status_code == 422
    r = client.post("/api/sim/resume")
    assert not r.json()["paused"]
    assert sim_advances(client)
    client.patch("/api/stack/levels/1", json={"gamma": 7.0})
    r = client.post("/api/sim/reset")
    assert r.status_code == 200 and r.json()["t"] < 0.2
    # the edited stack survives a reset
    assert client.get("/api/stack").json()["document"]["levels"][1]["gamma"] == 7.0
    assert sim_advances(client)


def test_telemetry_last_n(client):
    assert wait_for(lambda: client.get("/api/health").json()["step"] >= 20)
    r = client.get("/api/telemetry", params={"last": 10})
    assert r.status_code == 200
    body = r.json()
    assert len(body["records"]) == 10 and body["total"] >= 10
    steps = [rec["step"] for rec in body["records"]]
    assert steps == sorted(steps)
    rec = body["records"][-1]
    assert rec["status"] == "optimal" and len(rec["qdot_cmd"]) == 15
    assert set(rec["distances"]) and rec["levels"][0] == "vertical_tools_and_collision"
    for bad in (0, -1, "x", 2001):
        assert client.get("/api/telemetry", params={"last": bad}).status_code == 422


def test_websocket_stream_rate_and_content(client):
    with client.websocket_connect("/ws/telemetry") as ws:
        first = ws.receive_json()
        t0 = time.perf_counter()
        msgs = [ws.receive_json() for _ in range(25)]
        rate = 25 / (time.perf_counter() - t0)
    print(f"\nWS {rate:.1f} msg/s")  # measured, not asserted: wall clock depends on the machine
    assert TELEMETRY_RATE >= 20
    for key in (
        "violations",
        "joints_actuated",
        "status",
        "progress",
        "distances",
        "qdot_cmd",
        "verification",
        "joints_actuated_optimum",
        "joints",
    ):
        assert key in msgs[-1]
    assert first["type"] == "telemetry" and msgs[-1]["step"] > first["step"]
    # q and q̇ come in the robot's joint order; the message names it
    names = load_preset(msgs[-1]["preset"]).make_robot().joint_names
    assert msgs[-1]["joints"] == names and len(names) == len(msgs[-1]["qdot_cmd"])


def test_websocket_messages_match_the_published_schema(client):
    """Every message validates against the `TelemetryMessage` component (extra fields
    forbidden: a field the server adds must be documented), with the ghost off and on."""
    spec = client.get("/openapi.json").json()["components"]["schemas"]
    assert {"TelemetryMessage", "StepMessage", "GhostStepMessage"} <= set(spec)
    with client.websocket_connect("/ws/telemetry") as ws:
        for _ in range(5):
            TelemetryMessage.model_validate(ws.receive_json())
        assert client.put("/api/ghost", json={"method": "slp"}).status_code == 200
        try:
            with_ghost = None
            for _ in range(150):  # up to ~5 s
                m = ws.receive_json()
                TelemetryMessage.model_validate(m)
                if "ghost" in m:
                    with_ghost = m
                    break
            assert with_ghost is not None, "no message carried the ghost's step"
            assert with_ghost["ghost"]["method"] == "slp"
        finally:
            client.delete("/api/ghost")


def test_status_replies_name_the_joints(client):
    status = client.post("/api/sim/pause").json()
    assert status["joints"] == load_preset(status["preset"]).make_robot().joint_names
    assert len(status["joints"]) == 15
    client.post("/api/sim/resume")


def test_root_page_and_openapi(client):
    r = client.get("/")
    assert r.status_code == 200
    assert "/docs" in r.text or "<html" in r.text.lower()
    spec = client.get("/openapi.json").json()
    paths = spec["paths"]
    for path in (
        "/api/health", "/api/presets", "/api/session/preset", "/api/stack", "/api/stack/move",
        "/api/stack/levels/move", "/api/stack/levels/{k}", "/api/stack/tasks/{name}",
        "/api/stack/levels", "/api/stack/tasks", "/api/targets/{name}", "/api/task-types",
        "/api/solver", "/api/solver/options", "/api/sim/reset", "/api/sim/pause",
        "/api/sim/resume", "/api/sim/step", "/api/telemetry", "/api/solve", "/api/ghost",
        "/api/ghost/sync",
    ):  # fmt: skip
        assert path in paths, path
    assert "ProblemDocument" in spec["components"]["schemas"]


def test_static_webui_served_when_built(live, tmp_path):
    from fastapi.testclient import TestClient
    from taskstack.server.api import create_app

    (tmp_path / "index.html").write_text("<html>webui</html>")
    with TestClient(create_app(live=live, static_dir=tmp_path)) as c:
        assert c.get("/").text == "<html>webui</html>"
        assert c.get("/api/health").status_code == 200


def test_the_web_ui_schema_is_current():
    """webui/openapi.json (the source of the page's TypeScript types) is the served schema."""
    import json
    from pathlib import Path

    from taskstack.server.api.schema import dump, openapi_schema

    path = Path(__file__).resolve().parents[3] / "webui" / "openapi.json"
    assert path.read_text(encoding="utf-8") == dump(openapi_schema()), (
        "webui/openapi.json is stale: run "
        "`python -m taskstack.server.api.schema webui/openapi.json` "
        "and `npm run gen:api` in webui/"
    )
    assert json.loads(path.read_text())["paths"]["/api/stack"]
