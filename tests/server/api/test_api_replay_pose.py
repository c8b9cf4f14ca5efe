"""PUT/GET/DELETE /api/recording/pose: the 3D robot drawn at a replayed pose, the live robot
untouched; bad poses refused naming the field; 404 without a scene."""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import numpy as np
import pytest
import viser
from taskstack.server.api import create_app
from taskstack.server.live import LiveClient
from taskstack.server.scene import LiveScene

from tests.server.api.conftest import sim_advances, wait_for

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient


@pytest.fixture
def scene_client(live: LiveClient) -> Iterator[tuple[TestClient, LiveScene]]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    scene = LiveScene(server, live)
    try:
        with TestClient(create_app(live=live, scene=scene)) as c:
            assert wait_for(lambda: scene.frames >= 2, 10)
            yield c, scene
    finally:
        scene.stop()
        server.stop()


def drawn_q(scene: LiveScene) -> np.ndarray:
    """The qpos the scene's last frame drew (its private MjData)."""
    assert scene._data is not None
    return np.array(scene._data.qpos)


def test_a_replayed_pose_is_drawn_and_the_live_robot_goes_on(scene_client, live: LiveClient):
    """Every joint at the recorded values: the pose route and the drawn robot show them, the
    simulation keeps running at its own pose; DELETE gives the live pose back."""
    c, scene = scene_client
    joints = live.status().joints
    q = [0.1 * (i % 5) - 0.2 for i in range(len(joints))]
    r = c.put("/api/recording/pose", json={"q": q, "joints": joints})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["replaying"] is True
    posed = dict(zip(body["joints"], body["q"], strict=True))
    assert posed == pytest.approx(dict(zip(joints, q, strict=True)))
    assert wait_for(lambda: np.allclose(drawn_q(scene), q), 5)  # MuJoCo qpos order = joints
    assert sim_advances(c) and not np.allclose(live.qpos(), q)
    assert np.allclose(drawn_q(scene), q)  # still the replayed pose, frames later
    r = c.delete("/api/recording/pose")
    assert r.status_code == 200 and r.json()["replaying"] is False
    assert wait_for(lambda: not np.allclose(drawn_q(scene), q), 5)
    assert c.get("/api/recording/pose").json()["replaying"] is False


def test_joints_not_named_follow_the_live_pose(scene_client, live: LiveClient):
    """A pose of one joint sets that joint only; ``{"q": null}`` ends the replay."""
    c, scene = scene_client
    name = live.status().joints[2]
    r = c.put("/api/recording/pose", json={"q": [1.234], "joints": [name]})
    assert r.status_code == 200, r.text
    body = r.json()
    posed = dict(zip(body["joints"], body["q"], strict=True))
    assert posed[name] == pytest.approx(1.234)
    live_q = dict(zip(scene.joint_names(), live.qpos(), strict=True))
    others = [j for j in posed if j != name]
    assert max(abs(posed[j] - live_q[j]) for j in others) < 0.05  # [rad] the live pose, a step on
    assert c.put("/api/recording/pose", json={"q": None}).json()["replaying"] is False


def test_without_joints_q_is_in_the_robots_joint_order(scene_client, live: LiveClient):
    """``joints`` omitted: q holds every joint of the robot, in GET's order."""
    c, _ = scene_client
    order = c.get("/api/recording/pose").json()["joints"]
    q = [0.05 * i for i in range(len(order))]
    body = c.put("/api/recording/pose", json={"q": q}).json()
    assert body["joints"] == order and body["q"] == pytest.approx(q)


@pytest.mark.parametrize(
    ("payload", "field", "words"),
    [
        ({"q": [0.1, 0.2], "joints": ["left_joint1"]}, "body.q", "2 values for 1 joints"),
        ({"q": [0.1, 0.2], "joints": ["left_joint1", "elbow"]}, "body.joints.1", "unknown joint"),
        ({"q": [0.1]}, "body.q", "1 values for"),
        ({"q": ["x"]}, "body.q.0", ""),
        ({"joints": ["left_joint1"]}, "body.q", ""),
        ({"q": [0.1], "pose": 1}, "body.pose", ""),
    ],
)
def test_a_bad_pose_is_refused_naming_the_field(scene_client, payload, field, words):
    """422 with the offending field (and the robot's joints for an unknown name); the drawn
    pose stays live."""
    c, scene = scene_client
    r = c.put("/api/recording/pose", json=payload)
    assert r.status_code == 422, r.text
    fields = [d["field"] for d in r.json()["detail"]]
    assert field in fields and words in r.json()["message"]
    if "unknown" in words:
        assert "left_joint1" in r.json()["message"]  # lists what exists
    assert scene.replaying is False


def test_without_a_scene_the_pose_routes_answer_404(client: TestClient):
    """``--no-scene``: no robot to pose, said so."""
    for r in (client.get("/api/recording/pose"), client.delete("/api/recording/pose"),
              client.put("/api/recording/pose", json={"q": None})):  # fmt: skip
        assert r.status_code == 404 and "--no-scene" in r.json()["message"]
