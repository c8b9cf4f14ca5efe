"""The dual-arm preset's scene for other IK libraries (taskstack.presets.dual_arm)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from taskstack.presets import load_preset
from taskstack.presets.dual_arm import dual_iiwa_model, preset_paths, preset_start


def test_the_clearance_spheres_are_added_only_on_request() -> None:
    """With a clearance, two colliding spheres of radius clearance/2 sit at the tool sites."""
    plain, spheres = dual_iiwa_model(), dual_iiwa_model(clearance=0.3)
    assert plain.nq == spheres.nq == 15
    names = {spheres.geom(g).name for g in range(spheres.ngeom)}
    assert {"left_clearance", "right_clearance"} <= names
    assert not {"left_clearance", "right_clearance"} & {plain.geom(g).name
                                                        for g in range(plain.ngeom)}  # fmt: skip
    geom = spheres.geom("left_clearance")
    assert geom.size[0] == pytest.approx(0.15) and geom.contype[0] == geom.conaffinity[0] == 1


def test_the_start_pose_puts_the_tool_tips_on_the_paths_start() -> None:
    """preset_start follows the preset's joint values by name; the tool tips are at A."""
    model = dual_iiwa_model()
    q = preset_start(model)
    q0 = load_preset("dual_arm_assembly").initial_state.q
    for j in range(model.njnt):
        assert q[model.jnt_qposadr[j]] == pytest.approx(q0[model.joint(j).name])
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    for side, (a, b, rate) in preset_paths().items():
        assert rate > 0.0 and np.linalg.norm(b - a) > 0.0
        assert np.linalg.norm(data.site(f"{side}_tool").xpos - a) < 1e-3
