"""Where the scene's camera stands so that the robot fills the view.

The robot is the set of corners of its moving geoms' bounding boxes (``geom_aabb`` placed by
``mj_kinematics``), plus what its tasks draw (targets, path ends: where the tools will go).
:func:`frame` keeps a fixed viewing direction (front-right, from above) and solves for the
look-at point and the distance at which every point lies inside ``fill`` of the frustum, for
the client's aspect ratio: the robot fills ``fill`` of the view along its binding axis.
:func:`projected_extent` is the inverse check (what share of the view a set of points takes).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

VIEW_DIRECTION = (0.72, -0.56, 0.42)  # from the look-at point towards the camera (normalised)
UP = (0.0, 0.0, 1.0)  # the MuJoCo scenes' world z
FOV = math.radians(45.0)  # [rad] vertical field of view: little perspective distortion
FILL = 0.82  # share of the frustum the robot takes along its binding axis
HIDDEN_GROUPS = 3  # mjviser shows geom groups 0-2 only


@dataclasses.dataclass(frozen=True)
class CameraPose:
    """A camera for viser: ``position`` and ``look_at`` [m, world], ``fov`` [rad, vertical]."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float


def robot_points(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Corners (N×3, world) of the bounding boxes of the visible geoms of moving bodies
    (fixed to the world: the floor, a pedestal are not the robot), at ``data``'s pose (after
    ``mj_kinematics``)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    out = []
    for g in range(model.ngeom):
        if (model.geom_bodyid[g] == 0 or model.geom_group[g] >= HIDDEN_GROUPS
                or model.geom_rgba[g, 3] <= 0
                or model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE):  # fmt: skip
            continue
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        local = centre + signs * half  # [m] geom frame
        out.append(data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T)
    return np.concatenate(out) if out else np.zeros((0, 3))


def _basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, right, up) of a camera looking along ``-direction`` with world z up."""
    forward = -direction / np.linalg.norm(direction)
    right = np.cross(forward, UP)
    right /= np.linalg.norm(right)
    return forward, right, np.cross(right, forward)


def frame(
    points: np.ndarray,
    aspect: float,
    *,
    direction: tuple[float, float, float] = VIEW_DIRECTION,
    fov: float = FOV,
    fill: float = FILL,
) -> CameraPose:
    """The camera that shows every one of ``points`` inside ``fill`` of the view.

    Args:
        points: N×3 world points [m] (N ≥ 1).
        aspect: the view's width / height.
        direction: from the look-at point towards the camera.
        fov: vertical field of view [rad].
        fill: share of the view's height (or width, if that binds) the points span.

    Returns:
        The camera pose; the points' projection is centred in the view.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    forward, right, up = _basis(np.asarray(direction, dtype=float))
    ty = math.tan(fov / 2) * fill
    tx = ty * aspect
    look = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    dist = 1.0
    for _ in range(4):  # distance for the current centre, then centre the projection
        rel = pts - look
        x, y, z = rel @ right, rel @ up, rel @ forward
        dist = float(np.max(np.maximum(np.abs(y) / ty, np.abs(x) / tx) - z))
        depth = dist + z
        u, v = x / (depth * tx), y / (depth * ty)
        look = look + right * (0.5 * (u.max() + u.min()) * dist * tx)
        look = look + up * (0.5 * (v.max() + v.min()) * dist * ty)
    dist = max(dist, 0.05)
    position = look - forward * dist
    return CameraPose(tuple(map(float, position)), tuple(map(float, look)), UP, fov)  # type: ignore[arg-type]


def projected_extent(points: np.ndarray, pose: CameraPose, aspect: float) -> tuple[float, float]:
    """Share of the view's (width, height) that ``points`` span seen from ``pose``."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    look, pos = np.asarray(pose.look_at), np.asarray(pose.position)
    forward, right, up = _basis(pos - look)
    rel = pts - pos
    depth = rel @ forward
    t = math.tan(pose.fov / 2)
    u = (rel @ right) / (depth * t * aspect)
    v = (rel @ up) / (depth * t)
    return float(u.max() - u.min()) / 2, float(v.max() - v.min()) / 2
