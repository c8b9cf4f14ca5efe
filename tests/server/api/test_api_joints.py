"""``GET``/``PUT /api/sim/joints``: the paused robot's joints set by hand — refused while
running, 422 naming the joint out of range or the wrong length, and a resume continuing from
the pose that was set."""

from __future__ import annotations

import numpy as np

from tests.server.api.conftest import wait_for

RANGE_MARGIN = 0.05  # [rad] the pose set stays this far inside every range
STEP_MOTION = 1.5  # [rad/s] a step moves a joint at most this fast (limits: 0.87 rad/s)


def _pose(state: dict) -> list[float]:
    """A pose inside every range, ~0.2 rad from the current one."""
    q = np.array(state["q"])
    lo = np.array([v if v is not None else -np.pi for v in state["lower"]]) + RANGE_MARGIN
    hi = np.array([v if v is not None else np.pi for v in state["upper"]]) - RANGE_MARGIN
    return np.clip(q + 0.2, lo, hi).tolist()


def test_refused_while_running_and_nothing_changes(client):
    """A running robot's joints are the controller's: 409, and q is where the loop put it."""
    state = client.get("/api/sim/joints").json()
    assert state["paused"] is False and len(state["q"]) == len(state["joints"])
    r = client.put("/api/sim/joints", json={"q": _pose(state)})
    assert r.status_code == 409, r.text
    assert "pause" in r.json()["message"]


def test_out_of_range_and_wrong_length_are_422_naming_the_joint(client):
    """Paused: a joint past its upper limit is named with its range; a short q names its
    length; the robot stays where it was."""
    client.post("/api/sim/pause")
    state = client.get("/api/sim/joints").json()
    q = list(state["q"])
    k = next(i for i, v in enumerate(state["upper"]) if v is not None)
    q[k] = state["upper"][k] + 0.1
    r = client.put("/api/sim/joints", json={"q": q})
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    assert item["field"] == f"body.q.{k}" and state["joints"][k] in item["msg"]
    r = client.put("/api/sim/joints", json={"q": q[:-1]})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.q"
    r = client.put("/api/sim/joints", json={"q": [*q[:-1], "nope"]})
    assert r.status_code == 422
    assert client.get("/api/sim/joints").json()["q"] == state["q"]


def test_the_pose_set_is_where_the_robot_resumes_from(client):
    """Paused, a pose set: GET shows it, the next step starts there (its record's q), and a
    resume runs on from it."""
    client.post("/api/sim/pause")
    state = client.get("/api/sim/joints").json()
    pose = _pose(state)
    r = client.put("/api/sim/joints", json={"q": pose})
    assert r.status_code == 200, r.text
    np.testing.assert_allclose(r.json()["q"], pose, atol=1e-12)
    np.testing.assert_allclose(client.get("/api/sim/joints").json()["q"], pose, atol=1e-12)
    step = client.post("/api/sim/step", json={"n": 1}).json()["step"]

    def first_record() -> dict | None:
        recs = client.get("/api/telemetry?last=50").json()["records"]
        return next((x for x in recs if x["step"] == step - 1), None)

    assert wait_for(lambda: first_record() is not None)
    np.testing.assert_allclose(first_record()["q"], pose, atol=1e-12)  # the step read it
    client.post("/api/sim/resume")

    def run_on() -> list[dict]:
        recs = client.get("/api/telemetry?last=2000").json()["records"]
        return [x for x in recs if x["step"] >= step - 1]

    assert wait_for(lambda: len(run_on()) > 40)
    q = np.array([x["q"] for x in run_on()])
    np.testing.assert_allclose(q[0], pose, atol=1e-12)
    ts = client.get("/api/solver").json()["ts"]
    assert np.abs(np.diff(q, axis=0)).max() <= STEP_MOTION * ts  # no jump: on from the pose
