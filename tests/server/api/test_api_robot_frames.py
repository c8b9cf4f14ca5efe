"""GET /api/robot/frames: the robot's task frames and their poses at the last step; and the
telemetry message's phase (the assembly cycle in force)."""

from __future__ import annotations

import numpy as np
from taskstack.presets import load_preset
from taskstack.server.api.routes_robot import frame_poses
from taskstack.server.live import LiveClient

from .conftest import wait_for


def test_frames_list_the_sites_with_their_current_pose(client, live: LiveClient) -> None:
    """The dual-arm flanges are listed, at the pose of the last step the stream reported."""
    assert wait_for(lambda: live.latest() is not None)
    body = client.get("/api/robot/frames").json()
    assert body["model"] == "dual_iiwa"
    by_name = {f["name"]: f for f in body["frames"]}
    assert {"left_flange", "right_flange"} <= set(by_name)
    left = by_name["left_flange"]
    assert len(left["position"]) == 3
    assert abs(np.linalg.norm(left["orientation"]) - 1.0) < 1e-9  # a unit quaternion
    assert body["t"] is not None and body["t"] >= 0.0


def test_frame_poses_at_the_start_pose_put_the_flange_at_the_path_start() -> None:
    """At the preset's start state the left flange sits at its path's start point A, pointing
    down (the preset's start pose is solved for that)."""
    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    q = preset.initial_state_for(robot).q
    poses = {f.name: f for f in frame_poses(robot, q)}
    np.testing.assert_allclose(poses["left_flange"].position, [0.3, -0.24, 0.4], atol=1e-9)
    _w, x, y, _z = poses["left_flange"].orientation
    z_axis_z = 1.0 - 2.0 * (x * x + y * y)  # the (2, 2) entry of the rotation matrix
    assert abs(z_axis_z + 1.0) < 1e-9
    assert all(f.position is None for f in frame_poses(robot, None))


def test_telemetry_message_names_the_assembly_cycle(live: LiveClient) -> None:
    """The dual-arm preset's message carries its phase: cycle 1, assembling, in the first 5 s."""
    assert wait_for(lambda: live.status().phase is not None)
    msg = live.message()
    phase = msg["phase"]
    assert phase["kind"] == "cycle"
    assert phase["since"] <= msg["t"] < phase["until"]
