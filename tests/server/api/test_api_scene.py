"""GET /api/scene (cameras, the robot's points, gizmos) and POST /api/scene/reset-camera."""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import numpy as np
import pytest
import viser
from taskstack.server.api import create_app
from taskstack.server.live import LiveClient
from taskstack.server.scene import LiveScene

from tests.server.api.conftest import wait_for

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient


@pytest.fixture
def scene_client(live: LiveClient) -> Iterator[tuple[TestClient, LiveScene]]:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    scene = LiveScene(server, live)
    try:
        with TestClient(create_app(live=live, scene=scene)) as c:
            yield c, scene
    finally:
        scene.stop()
        server.stop()


def test_scene_view_lists_the_robot_and_lifted_gizmos(scene_client, live: LiveClient):
    """The robot's box corners, each path end as a point and a gizmo standing above it."""
    c, scene = scene_client
    assert wait_for(lambda: scene.overlays is not None and scene.overlays.version >= 0, 10)
    body = c.get("/api/scene").json()
    assert body["cameras"] == []  # no browser tab
    robot = np.array(body["robot"])
    assert robot.shape[1] == 3 and len(robot) >= 8 * 14
    assert np.ptp(robot[:, 2]) > 0.8  # the arms stand over a metre tall
    points = {tuple(p) for p in body["task_points"]}
    for g in body["gizmos"]:
        below = (g["position"][0], g["position"][1], g["position"][2] - 0.6 * g["scale"])
        assert min(np.linalg.norm(np.subtract(below, p)) for p in points) < 1e-9
        assert 0.1 < g["scale"] < 0.4  # [m] sized to the 1.4 m robot
    assert {(g["task"], g["field"]) for g in body["gizmos"]} == {
        ("left_path", "start"), ("left_path", "end"), ("right_path", "start"),
        ("right_path", "end"),
    }  # fmt: skip


def test_reset_camera_without_tabs_frames_none(scene_client):
    """Reset-camera answers how many tabs it framed (none here)."""
    c, _ = scene_client
    r = c.post("/api/scene/reset-camera")
    assert r.status_code == 200 and r.json() == {"framed": 0}


def test_without_a_scene_both_answer_404(client: TestClient):
    """A server started with --no-scene names why there is no camera to reset."""
    for r in (client.get("/api/scene"), client.post("/api/scene/reset-camera")):
        assert r.status_code == 404
        assert "--no-scene" in r.json()["message"]
