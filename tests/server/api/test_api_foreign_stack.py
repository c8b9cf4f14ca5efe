"""A stack written for another robot is refused whole, naming the field, and breaks nothing."""

from __future__ import annotations


def test_another_robots_stack_is_refused_and_the_session_keeps_working(client):
    """The didactical iiwa stack PUT on the UR5 preset is a 422 on ``robot``; reset still works."""
    assert client.post("/api/session/preset", json={"name": "didactical"}).status_code == 200
    foreign = client.get("/api/stack").json()["document"]
    assert client.post("/api/session/preset", json={"name": "interactive_ur5"}).status_code == 200
    before = client.get("/api/stack").json()
    r = client.put("/api/stack", json=foreign)
    assert r.status_code == 422
    assert any(d["field"].endswith("robot") for d in r.json()["detail"]), r.json()
    unnamed = {**foreign, "robot": None}  # no scene named: its start state's joints are checked
    r = client.put("/api/stack", json=unnamed)
    assert r.status_code == 422
    assert any("start.q." in d["field"] for d in r.json()["detail"]), r.json()
    assert client.get("/api/stack").json()["version"] == before["version"]
    assert client.post("/api/sim/reset").status_code == 200
