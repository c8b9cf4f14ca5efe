"""The robot in force: its task frames and where they are now (``GET /api/robot/frames``).

The page's task form offers these frames as a list instead of free text, and fills a new
target from the frame's current pose. The poses are computed here, in the API process, from the
joint positions of the last step the loop reported (never waiting for the loop), on a kinematic
model of the same scene loaded once per scene.
"""

from __future__ import annotations

import functools
import threading
from typing import Annotated

import numpy as np
import pinocchio as pin
from fastapi import APIRouter, Depends
from pydantic import BaseModel, Field
from taskstack.robot.robot import Robot
from taskstack.server.api.deps import errors, get_live
from taskstack.server.live import LiveClient

router = APIRouter(tags=["session"])
Live = Annotated[LiveClient, Depends(get_live)]
_lock = threading.Lock()  # one robot model per scene, shared by the request threads


class FramePose(BaseModel):
    name: str
    position: list[float] | None = Field(description="origin, world axes [m]; None before a step")
    orientation: list[float] | None = Field(
        description="world ← frame as a quaternion (w, x, y, z); None before a step"
    )


class RobotFrames(BaseModel):
    model: str = Field(description="the scene in force (dual_iiwa, iiwa, ur5, panda, …)")
    t: float | None = Field(description="simulated time of the poses [s] (None: no step yet)")
    frames: list[FramePose] = Field(description="the task frames (MJCF sites), in model order")


@functools.cache
def _robot(model: str) -> Robot:
    return Robot.from_model_name(model)


def frame_poses(robot: Robot, q: np.ndarray | None) -> list[FramePose]:
    """The task frames of ``robot`` (its sites, else every frame) at ``q`` (None: no poses)."""
    names = robot.site_names or robot.frame_names
    if q is None or q.shape != (robot.nq,):
        return [FramePose(name=n, position=None, orientation=None) for n in names]
    robot.update(q)
    out = []
    for n in names:
        quat = pin.Quaternion(robot.frame_rotation(n))  # coeffs (x, y, z, w)
        wxyz = [float(quat.w), float(quat.x), float(quat.y), float(quat.z)]
        out.append(FramePose(name=n, position=robot.frame_position(n).tolist(), orientation=wxyz))
    return out


@router.get("/api/robot/frames", response_model=RobotFrames, responses=errors(503))
def robot_frames(live: Live) -> RobotFrames:
    """The robot's task frames and their poses at the last step (the loop is not asked)."""
    status = live.status()
    rec = live.latest()
    with _lock:
        robot = _robot(status.model)
        q = None if rec is None else np.asarray(rec.q, dtype=float)
        frames = frame_poses(robot, q)
    return RobotFrames(model=status.model, t=None if rec is None else rec.t, frames=frames)
