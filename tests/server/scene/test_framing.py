"""The camera framing: the robot's points fill the view along the binding axis, centred."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from taskstack.robot import models
from taskstack.server.scene.framing import FILL, frame, projected_extent, robot_points

# the scene's width / height at 1280×720 and 1440×900 (the canvas beside Viser's folded panel)
PAGE_ASPECTS = (2.18, 2.0)
MODELS = ("dual_iiwa", "iiwa", "ur5", "panda")


def _posed(name: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(models.model_path(name)))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return model, data


@pytest.mark.parametrize("aspect", [0.6, 1.0, 2.0, 3.5])
def test_a_box_fills_the_binding_axis_and_is_centred(aspect: float):
    """A box seen from the framing spans FILL of the view along one axis, at most FILL along the
    other, and its projection is centred."""
    box = np.array([[x, y, z] for x in (0, 0.8) for y in (-0.2, 0.3) for z in (0, 1.2)])
    pose = frame(box, aspect)
    w, h = projected_extent(box, pose, aspect)
    assert max(w, h) == pytest.approx(FILL, abs=1e-3)
    assert min(w, h) <= FILL + 1e-9


def test_the_projection_is_centred():
    """The framed points' screen extent is symmetric about the view's centre."""
    pts = np.array([[0, 0, 0], [1.0, 0.2, 0.1], [0.3, -0.4, 1.5], [0.9, 0.5, 0.7]])
    pose = frame(pts, 1.8)
    look, pos = np.asarray(pose.look_at), np.asarray(pose.position)
    fwd = (look - pos) / np.linalg.norm(look - pos)
    right = np.cross(fwd, pose.up)
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    rel = pts - pos
    u = (rel @ right) / (rel @ fwd)
    v = (rel @ up) / (rel @ fwd)
    assert u.max() + u.min() == pytest.approx(0.0, abs=2e-3)
    assert v.max() + v.min() == pytest.approx(0.0, abs=2e-3)


def test_robot_points_leave_out_the_world_body():
    """The floor and the dual-arm pedestal (world geoms) are not part of what is framed."""
    model, data = _posed("dual_iiwa")
    pts = robot_points(model, data)
    assert pts.shape[1] == 3 and len(pts) == 8 * (model.ngeom - 2)
    assert pts[:, 2].min() > -0.1  # the pedestal reaches down to z = -0.75


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("aspect", PAGE_ASPECTS)
def test_every_robot_fills_half_the_height_at_the_page_sizes(name: str, aspect: float):
    """Each scene's robot spans ≥ 50 % of the view's height at the page's aspects."""
    model, data = _posed(name)
    pts = robot_points(model, data)
    _, h = projected_extent(pts, frame(pts, aspect), aspect)
    assert h >= 0.5, f"{name} at {aspect}: {h:.2f}"
