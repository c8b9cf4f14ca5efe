"""The 3D scene's cameras and gizmos: reset-camera, and what each viewer sees (for tests and
tools that must find a gizmo on screen). Without a scene (``--no-scene``) both answer 404."""

from __future__ import annotations

import dataclasses
from typing import Any

from fastapi import APIRouter, Request
from pydantic import BaseModel, Field
from taskstack.server.api.deps import errors
from taskstack.server.api.errors import ApiError

router = APIRouter(tags=["scene"])

Vec3 = tuple[float, float, float]


class ClientCameraModel(BaseModel):
    client_id: int = Field(description="Viser's id of the browser tab")
    position: Vec3 = Field(description="camera position [m, world]")
    look_at: Vec3 = Field(description="the point it looks at [m, world]")
    up: Vec3 = Field(description="its up direction")
    fov: float = Field(description="vertical field of view [rad]")
    width: int = Field(description="the canvas width [px]")
    height: int = Field(description="the canvas height [px]")


class GizmoModel(BaseModel):
    task: str
    field: str = Field(description="the task parameter a drag edits (target, start, end)")
    position: Vec3 = Field(description="the gizmo's origin [m, world] (above its point)")
    scale: float = Field(description="its arrows' length [m]")


class SceneView(BaseModel):
    cameras: list[ClientCameraModel] = Field(description="every tab's camera, as last reported")
    robot: list[Vec3] = Field(
        description="the robot's bounding-box corners at its latest pose [m, world]"
    )
    task_points: list[Vec3] = Field(
        description="targets and path ends [m, world] (a framing shows them too)"
    )
    gizmos: list[GizmoModel]
    gizmo_edits: int = Field(description="gizmo drags that became stack edits")
    framings: int = Field(description="camera framings made (connects, presets, resets)")


class CameraReset(BaseModel):
    framed: int = Field(description="how many tabs were framed")


def _vec(p: Any) -> Vec3:
    return (float(p[0]), float(p[1]), float(p[2]))


def _scene(request: Request) -> Any:
    scene = request.app.state.scene
    if scene is None:
        raise ApiError("not_found", [("", "the server runs without a 3D scene (--no-scene)")])
    return scene


@router.get("/api/scene", response_model=SceneView, responses=errors(404))
def scene_view(request: Request) -> SceneView:
    """Every tab's camera, what a framing shows (the robot, its tasks' points) and the gizmos."""
    scene = _scene(request)
    robot = scene.robot_points()
    ov = scene.overlays
    gizmos = [] if ov is None else [
        GizmoModel(task=t, field=f, position=p, scale=ov.gizmo_scale) for t, f, p in ov.gizmos()
    ]  # fmt: skip
    return SceneView(
        cameras=[ClientCameraModel(**dataclasses.asdict(c)) for c in scene.cameras()],
        robot=[] if robot is None else [_vec(p) for p in robot],
        task_points=[] if ov is None else [_vec(p) for p in ov.points()],
        gizmos=gizmos,
        gizmo_edits=0 if ov is None else ov.edits,
        framings=scene.camera.framings,
    )


@router.post("/api/scene/reset-camera", response_model=CameraReset, responses=errors(404))
def reset_camera(request: Request) -> CameraReset:
    """Frame every tab's camera on the robot again (the page's reset-camera button, key C)."""
    return CameraReset(framed=_scene(request).reset_camera())
