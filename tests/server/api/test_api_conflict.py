"""Edits with inverted bounds or an infeasible hard level are refused whole, 422, by name."""

from __future__ import annotations

from tests.server.api.conftest import *  # noqa: F403 — the loop and client fixtures


def test_an_inverted_limit_is_refused_naming_field_and_joint(client) -> None:
    """PATCH position_limits with lower 1.5 > upper 1.0 on left_joint4: 422 at that field."""
    before = client.get("/api/stack").json()
    doc = before["document"]
    (pl,) = [t for t in doc["levels"][0]["tasks"] if t["name"] == "position_limits"]
    n = len(pl["joints"])
    lower, upper = [-1.0] * n, [1.0] * n
    k = pl["joints"].index("left_joint4")
    lower[k] = 1.5
    r = client.patch("/api/stack/tasks/position_limits",
                     json={"parameters": {"lower": lower, "upper": upper}})  # fmt: skip
    assert r.status_code == 422
    body = r.json()
    assert "position_limits[left_joint4]: lower 1.5 > upper 1.0" in body["message"]
    assert any(d["field"].endswith(f"upper.{k}") for d in body["detail"]), body["detail"]
    assert client.get("/api/stack").json()["version"] == before["version"]  # nothing installed


def test_a_limit_excluding_the_current_position_is_refused_with_its_tasks(client) -> None:
    """A new hard limit the joint is outside of: 422 with a typed conflict list by task and
    joint, each with its message."""
    # the preset holds left_joint4 near −2.07 rad: far below [2.5, 2.9]
    task = {"name": "pl_x", "type": "joint_position_limit", "joints": ["left_joint4"],
            "lower": 2.5, "upper": 2.9}  # fmt: skip
    r = client.post("/api/stack/tasks", json={"level": 0, "task": task})
    assert r.status_code == 422
    body = r.json()
    pairs = {(c["task"], c["joint"]) for c in body["conflict"]}
    assert ("pl_x", "left_joint4") in pairs
    assert all(c["message"] and "left_joint4" in c["message"] for c in body["conflict"])
    assert "pl_x[left_joint4]: q = " in body["message"]
