"""Record the live run and download it as one file (``taskstack replay`` reads it).

``POST /api/recording/start`` starts (from the experiment in force), ``POST
/api/recording/stop`` ends it and answers its figures (the metrics of ``taskstack run
--metrics``), ``GET /api/recording`` is the file (format: :mod:`taskstack.server.sim.recording`).
``PUT /api/recording/pose`` draws the 3D robot at a replayed pose (the page's Replay, at every
seek) until ``DELETE`` (or ``{"q": null}``); the live robot is not touched.
"""

from __future__ import annotations

import threading
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request, Response
from pydantic import BaseModel, ConfigDict, Field
from taskstack.server.api.deps import BODY_ERRORS, errors, get_live
from taskstack.server.api.errors import ApiError, from_loop
from taskstack.server.live import LiveClient, LoopError
from taskstack.server.live.recorder import LiveRecorder
from taskstack.server.sim.recording import dumps

router = APIRouter()
_lock = threading.Lock()


class RecordingStatus(BaseModel):
    """Whether a recording runs, what it holds, why it ended and (ended) its figures."""

    recording: bool
    steps: int = Field(description="step records kept")
    t_start: float | None = Field(description="[s] simulated time of the first step")
    t_end: float | None = Field(description="[s] of the last")
    stacks: int = Field(description="stack versions the recording went through")
    ended: str | None = Field(description="null (running or none), stopped, reset or full")
    metrics: dict[str, Any] | None = Field(
        default=None, description="an ended recording's figures (taskstack run --metrics)"
    )


def get_recorder(request: Request) -> LiveRecorder:
    """The recorder of the request's live session (made on first use)."""
    live: LiveClient = get_live(request)
    state = request.app.state
    with _lock:
        recorders = getattr(state, "recorders", None)
        if recorders is None:
            recorders = state.recorders = {}
        rec = recorders.get(id(live))
        if rec is None or rec.live is not live:
            rec = recorders[id(live)] = LiveRecorder(live)
        return rec


Recorder = Annotated[LiveRecorder, Depends(get_recorder)]


def _status(rec: LiveRecorder) -> RecordingStatus:
    st = rec.status()
    done = rec.recording() if st.ended else None
    return RecordingStatus(recording=st.recording, steps=st.steps, t_start=st.t_start,
                           t_end=st.t_end, stacks=st.stacks, ended=st.ended,
                           metrics=None if done is None else done.metrics().to_json())  # fmt: skip


@router.post("/api/recording/start", response_model=RecordingStatus, responses=errors(503),
             tags=["recording"])  # fmt: skip
def start_recording(rec: Recorder) -> RecordingStatus:
    """Start recording the main robot's steps (a recording in progress is dropped)."""
    try:
        rec.start()
    except LoopError as err:
        raise from_loop(err) from None
    return _status(rec)


@router.post("/api/recording/stop", response_model=RecordingStatus, tags=["recording"])
def stop_recording(rec: Recorder) -> RecordingStatus:
    """End the recording; the reply has its figures."""
    rec.stop()
    return _status(rec)


@router.get("/api/recording/status", response_model=RecordingStatus, tags=["recording"])
def recording_status(rec: Recorder) -> RecordingStatus:
    return _status(rec)


@router.get("/api/recording", response_model=dict[str, Any], responses=errors(404),
            tags=["recording"])  # fmt: skip
def get_recording(rec: Recorder) -> Response:
    """The last ended recording as its file's JSON (format ``taskstack-recording`` 1)."""
    done = rec.recording()
    if done is None:
        raise ApiError("not_found", [("recording", "no ended recording: start one, then stop it")])
    # encoded once, as the file is written (a minute of steps is ~25 MB: no model validation)
    return Response(dumps(done), media_type="application/json")


MAX_POSE_JOINTS = 512
JointValue = Annotated[float, Field(allow_inf_nan=False)]  # [rad] or [m]


class ReplayPoseBody(BaseModel):
    """A recorded pose to draw: a record's ``q`` and the recording's ``joints``."""

    model_config = ConfigDict(extra="forbid")

    q: list[JointValue] | None = Field(
        max_length=MAX_POSE_JOINTS, description="joint values [rad, m]; null: the live pose again"
    )
    joints: list[str] | None = Field(
        default=None, max_length=MAX_POSE_JOINTS,
        description="their joint names (a recording's joints); null: the robot's joints in order",
    )  # fmt: skip


class ReplayPose(BaseModel):
    """The pose the 3D robot is drawn at."""

    replaying: bool = Field(description="a replayed pose is drawn (not the live one)")
    joints: list[str] = Field(description="the robot's joints")
    q: list[float] = Field(description="their values as drawn [rad, m]")


def _scene(request: Request) -> Any:
    scene = request.app.state.scene
    if scene is None:
        raise ApiError("not_found", [("", "the server runs without a 3D scene (--no-scene)")])
    return scene


def _pose(scene: Any) -> ReplayPose:
    posed = scene.posed_q()
    joints, q = ([], []) if posed is None else posed
    return ReplayPose(replaying=scene.replaying, joints=joints, q=q)


@router.get("/api/recording/pose", response_model=ReplayPose, responses=errors(404),
            tags=["recording"])  # fmt: skip
def replay_pose(request: Request) -> ReplayPose:
    """The pose the 3D robot is drawn at (replayed or live)."""
    return _pose(_scene(request))


@router.put("/api/recording/pose", response_model=ReplayPose,
            responses={**BODY_ERRORS, **errors(404)}, tags=["recording"])  # fmt: skip
def put_replay_pose(body: ReplayPoseBody, request: Request) -> ReplayPose:
    """Draw the 3D robot at a replayed pose (joints not named follow the live pose); ``q``
    null: the live pose again. The live robot and its loop are not touched."""
    scene = _scene(request)
    try:
        scene.replay_pose(body.q, body.joints)
    except ValueError as err:  # the scene's PoseError (not imported: the API runs without viser)
        field = getattr(err, "field", "")
        raise ApiError("invalid", [(f"body.{field}" if field else "body",
                                    getattr(err, "message", str(err)))]) from None  # fmt: skip
    return _pose(scene)


@router.delete("/api/recording/pose", response_model=ReplayPose, responses=errors(404),
               tags=["recording"])  # fmt: skip
def end_replay_pose(request: Request) -> ReplayPose:
    """Draw the live pose again."""
    scene = _scene(request)
    scene.replay_pose(None)
    return _pose(scene)
