"""Bad input never gives a 5xx, never stops the simulation and never loses the stack."""

from __future__ import annotations

import copy
import json

import pytest
from taskstack.server.api.errors import MAX_BODY_BYTES

from tests.server.api.conftest import sim_advances

JSON = {"content-type": "application/json"}


def stack_state(client) -> tuple[int, dict]:
    body = client.get("/api/stack").json()
    return body["version"], body["document"]


def bad_stacks(doc: dict) -> list[tuple[str, dict, str]]:
    """(case, document, expected field prefix)."""
    out = []
    d = copy.deepcopy(doc)
    d["levels"][2]["tasks"][0]["frame"] = "no_such_frame"
    out.append(("unknown frame", d, "body.levels.2.tasks.0"))
    d = copy.deepcopy(doc)
    d["levels"][2]["tasks"][0]["gain"] = "fast"
    out.append(("wrong type", d, "body.levels.2.tasks.0"))
    d = copy.deepcopy(doc)
    d["levels"][1]["name"] = d["levels"][2]["name"]
    out.append(("duplicate level", d, "body"))
    d = copy.deepcopy(doc)
    d["levels"][0]["tasks"][0]["limit"] = 0.0  # |q̇| ≤ 0 while moving: hard level infeasible
    out.append(("infeasible hard level", d, "body.levels.0"))
    d = copy.deepcopy(doc)
    d["solver"]["ts"] = 0.0025
    out.append(("Ts not a multiple of the timestep", d, "body.solver.ts"))
    d = copy.deepcopy(doc)
    d["levels"] = []
    out.append(("no levels", d, "body.levels"))
    d = copy.deepcopy(doc)
    d["surprise"] = 1
    out.append(("unknown field", d, "body.surprise"))
    return out


def test_bad_stacks_rejected_whole_previous_kept(client):
    assert sim_advances(client, 0.05)  # moving, so that a zero velocity limit is infeasible
    version, doc = stack_state(client)
    for case, bad, field in bad_stacks(doc):
        r = client.put("/api/stack", json=bad)
        assert r.status_code == 422, (case, r.text)
        fields = [e["field"] for e in r.json()["detail"]]
        assert any(f.startswith(field) for f in fields), (case, fields)
        assert stack_state(client) == (version, doc), case
    assert sim_advances(client)


@pytest.mark.parametrize(
    ("content", "status", "field"),
    [
        (b'{"levels": [', 400, "body"),
        (b"\xff\xfe", 400, "body"),
        (b'{"name": "x", "levels": [{"name": "a", "gamma": NaN}]}', 422, "body.levels.0.gamma"),
        (b'{"levels": [{"name": "a", "gamma": Infinity}]}', 422, "body.levels.0.gamma"),
        (b'{"name": "x", "levels": [{"name": "a", "gamma": 1e999}]}', 422, "body.levels.0.gamma"),
        (b"[" * 100_000 + b"]" * 100_000, 400, "body"),
        (b'"just a string"', 422, "body"),
        (b"[]", 422, "body"),
    ],
)  # fmt: skip
def test_malformed_bodies(client, content, status, field):
    version, doc = stack_state(client)
    r = client.put("/api/stack", content=content, headers=JSON)
    assert r.status_code == status, r.text
    assert r.json()["detail"][0]["field"] == field
    assert stack_state(client) == (version, doc)


def test_huge_body_is_413_before_parsing(client):
    version, doc = stack_state(client)
    big = json.dumps({"name": "x" * (MAX_BODY_BYTES + 10), "levels": []}).encode()
    r = client.put("/api/stack", content=big, headers=JSON)
    assert r.status_code == 413 and r.json()["detail"][0]["field"] == "body"

    def chunks():  # no content-length: counted while read
        for _ in range(MAX_BODY_BYTES // 65536 + 2):
            yield b" " * 65536

    r = client.put("/api/stack", content=chunks(), headers=JSON)
    assert r.status_code == 413
    assert stack_state(client) == (version, doc)
    assert sim_advances(client)


def test_too_many_tasks_rejected(client):
    version, doc = stack_state(client)
    bad = copy.deepcopy(doc)
    task = bad["levels"][3]["tasks"][0]
    bad["levels"][3]["tasks"] = [dict(task, name=f"t{i}") for i in range(300)]
    r = client.put("/api/stack", json=bad)
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.levels"
    assert stack_state(client) == (version, doc)


def test_wrong_types_in_edits(client):
    version, doc = stack_state(client)
    cases = [
        ("post", "/api/stack/move", {"task": 3, "level": "x"}),
        ("post", "/api/stack/move", {"task": "left_path", "level": -1}),
        ("post", "/api/stack/levels/move", {"from": 1.5, "to": 2}),
        ("patch", "/api/stack/levels/1", {"gamma": [1]}),
        ("patch", "/api/stack/tasks/left_path", {"enabled": "maybe"}),
        ("patch", "/api/stack/tasks/left_path", {"parameters": {"start": [1, 2]}}),
        ("patch", "/api/stack/tasks/left_path", {"parameters": {"nope": 1}}),
        ("put", "/api/solver", {"ts": -1}),
        ("put", "/api/solver", {"regularization": "l3"}),
        ("post", "/api/session/preset", {"name": 7}),
    ]
    for method, path, body in cases:
        r = getattr(client, method)(path, json=body)
        assert r.status_code == 422, (path, body, r.text)
        assert r.json()["detail"][0]["field"], (path, body)
    assert client.patch("/api/stack/levels/x", json={"gamma": 1}).status_code == 422
    assert stack_state(client) == (version, doc)
    assert sim_advances(client)
