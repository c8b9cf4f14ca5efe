"""What the API serves after a reset or a preset switch (only the new run's records, from its
first step; the stack in force at a new version), names in errors, and the failure accounting
of GET /api/health, GET /api/telemetry and the WebSocket."""

from __future__ import annotations

from taskstack.presets import load_preset
from taskstack.server.api.ws_models import TelemetryMessage
from taskstack.server.live import LiveClient

from tests.server.api.conftest import wait_for


def _steps(client, last: int = 2000) -> list[int]:
    return [r["step"] for r in client.get(f"/api/telemetry?last={last}").json()["records"]]


def test_after_a_reset_the_telemetry_holds_only_the_new_runs_records(client):
    """Half a second of steps, a reset: GET /api/telemetry starts at step 0 and counts up by
    one, with no record of before the reset ahead of it."""
    assert wait_for(lambda: len(_steps(client)) > 60)
    for _ in range(2):
        assert client.post("/api/sim/reset").status_code == 200
        steps = _steps(client)
        assert steps == list(range(len(steps))), steps[:5]
        assert wait_for(lambda: len(_steps(client)) > 5)
        steps = _steps(client)
        assert steps == list(range(len(steps))), steps[:5]


def test_after_a_preset_switch_the_first_record_is_step_0(client):
    """Each of three switches: the new session's telemetry starts at step 0 (none lost, none
    of the previous session)."""
    for name in ("didactical", "dual_arm_assembly", "didactical"):
        assert client.post("/api/session/preset", json={"name": name}).status_code == 200
        assert wait_for(lambda: len(_steps(client)) > 10)
        steps = _steps(client)
        assert steps[0] == 0 and steps == list(range(len(steps))), steps[:5]


def test_a_timeline_reset_shows_segment_0_at_a_new_version(client):
    """didactical fast-forwarded into segment 2, then reset: the reply's GET /api/stack shows
    segment 0's levels at a higher version, and the stream's steps run that version."""
    assert client.post("/api/session/preset", json={"name": "didactical"}).status_code == 200
    assert client.put("/api/sim/speed", json={"factor": 0}).status_code == 200
    assert wait_for(lambda: client.get("/api/health").json()["t"] > 2.1, timeout=20)
    before = client.get("/api/stack").json()
    seg0 = [lv.name for lv in load_preset("didactical").segments[0].levels[1:]]
    assert [lv["name"] for lv in before["document"]["levels"][1:]] != seg0
    reset = client.post("/api/sim/reset").json()
    after = client.get("/api/stack").json()
    assert after["version"] > before["version"] and reset["version"] == after["version"]
    assert [lv["name"] for lv in after["document"]["levels"][1:]] == seg0
    assert wait_for(lambda: client.get("/api/telemetry?last=1").json()["records"])
    rec = client.get("/api/telemetry?last=1").json()["records"][-1]
    assert rec["stack_version"] == after["version"] or rec["t"] >= 1.0


def test_an_unknown_task_is_named_by_its_path(client):
    """PATCH/DELETE of a task that does not exist: 404 naming ``path.name``."""
    for method in ("patch", "delete"):
        kwargs = {"json": {"enabled": False}} if method == "patch" else {}
        r = getattr(client, method)("/api/stack/tasks/nope", **kwargs)
        assert r.status_code == 404 and r.json()["detail"][0]["field"] == "path.name", r.text
    r = client.patch("/api/stack/levels/20", json={"name": "x"})
    assert r.status_code == 404 and r.json()["detail"][0]["field"] == "path.k", r.text


def test_a_move_keeps_a_level_just_added(client):
    """POST /api/stack/levels, then a move between two other levels: the new level stays."""
    r = client.post("/api/stack/levels", json={"name": "spare"})
    assert r.status_code == 200, r.text
    r = client.post("/api/stack/move", json={"task": "left_progress_rate", "level": 1})
    assert r.status_code == 200, r.text
    assert "spare" in [lv["name"] for lv in r.json()["document"]["levels"]]


def test_a_custom_stack_without_progress_variables_is_accepted(client):
    """PUT /api/stack on dual_arm_assembly of a stack that declares no progress variable."""
    doc = client.get("/api/stack").json()["document"]
    hard = dict(doc["levels"][0])
    hard["tasks"] = [t for t in hard["tasks"] if t["type"].startswith("joint_")]
    tools = [t for lv in doc["levels"][1:] for t in lv["tasks"]
             if t["type"] == "frame_angular_velocity"]  # fmt: skip
    custom = {k: v for k, v in doc.items() if k not in ("variables", "start")}
    custom["levels"] = [hard, {"name": "tools", "tasks": tools}]
    r = client.put("/api/stack", json=custom)
    assert r.status_code == 200, r.text


def test_a_no_op_edit_on_an_all_disabled_stack_is_a_200(client):
    """interactive_ur5 with every task disabled: the same patch again and a solver change."""
    assert client.post("/api/session/preset", json={"name": "interactive_ur5"}).status_code == 200
    names = [t["name"] for lv in client.get("/api/stack").json()["document"]["levels"]
             for t in lv["tasks"]]  # fmt: skip
    for name in names:
        r = client.patch(f"/api/stack/tasks/{name}", json={"enabled": False})
        assert r.status_code == 200, r.text
    r = client.patch("/api/stack/tasks/position_limits", json={"enabled": False})
    assert r.status_code == 200, r.text
    r = client.put("/api/solver", json={"method": "wlp-adaptive"})
    assert r.status_code == 200 and r.json()["method"] == "wlp-adaptive", r.text


def test_failed_steps_are_counted_in_health_telemetry_and_the_stream(client, live: LiveClient):
    """Every solve limited to 1e-9 Ts (the test hook): the failures show up per status and
    fallback in the last minute and since the session and server started, with messages; the
    WebSocket message carries the same report and validates against its schema."""
    before = client.get("/api/health").json()["failure_counts"]["since_server_start"]["failed"]
    live.set_solve_budget(1e-9)

    def counts() -> dict:
        return client.get("/api/health").json()["failure_counts"]

    assert wait_for(lambda: counts()["since_server_start"]["failed"] - before >= 20
                    and counts()["since_session_start"]["failed"] >= 20)  # fmt: skip
    report = counts()
    assert report["last_minute"]["by_status"].get("time_limit", 0) >= 20
    assert report["window_s"] == 60.0
    failed_by_fallback = sum(n for k, n in report["last_minute"]["by_fallback"].items()
                             if k != "none")  # fmt: skip
    assert failed_by_fallback == report["last_minute"]["failed"]
    server = report["since_server_start"]["failed"]
    assert server - before >= 20 and server >= report["since_session_start"]["failed"] >= 20
    note = report["recent"][-1]
    assert note["status"] == "time_limit" and note["message"].startswith("time_limit")
    envelope = client.get("/api/telemetry?last=5").json()
    assert envelope["failure_counts"]["since_session_start"]["failed"] >= 20
    assert any(r["failure"].startswith("time_limit") for r in envelope["records"])
    with client.websocket_connect("/ws/telemetry") as ws:
        for _ in range(5):
            m = TelemetryMessage.model_validate(ws.receive_json())
        assert m.failure_counts is not None  # type: ignore[attr-defined]
        assert m.failure_counts.last_minute.failed >= 20  # type: ignore[attr-defined]
