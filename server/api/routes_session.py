"""Health, presets, simulation control, the ghost robot and telemetry (REST and WebSocket)."""

from __future__ import annotations

import asyncio
import contextlib
import functools
from dataclasses import asdict
from typing import Annotated, Any

from fastapi import APIRouter, Body, Depends, Query, Request, WebSocket
from taskstack.presets import list_presets, load_preset
from taskstack.server.api.deps import BODY_ERRORS, errors, get_live, status_reply
from taskstack.server.api.errors import ApiError, from_loop
from taskstack.server.api.models import (
    FailureReportModel,
    GhostRequest,
    GhostState,
    Health,
    LPPattern,
    PresetInfo,
    PresetList,
    PresetRequest,
    RobotInfo,
    SimStatusModel,
    SpeedRequest,
    StepRequest,
    TelemetryRecord,
    TelemetryResponse,
)
from taskstack.server.live import GHOST, MAIN, LiveClient, LoopError, SimStatus
from taskstack.server.live.client import HISTORY

# What the page calls each scene of taskstack.robot.models.MODEL_NAMES (a test holds the two
# to each other).
ROBOT_LABELS = {
    "dual_iiwa": "Dual KUKA iiwa14 (turntable)",
    "iiwa": "KUKA iiwa14",
    "ur5": "UR5",
    "panda": "Franka Panda",
}
MAX_TELEMETRY = 2_000  # ≈ 10 s at ts = 5 ms; ~4 MB of JSON

router = APIRouter()
Live = Annotated[LiveClient, Depends(get_live)]
SIM_ERRORS = errors(503)


@router.get("/api/health", response_model=Health, tags=["session"])
def health(live: Live, request: Request) -> Health:
    """Liveness: the preset, whether the simulation runs (and is on time), its time, the
    stack version and the failed steps (last minute, since the server and the session
    started). Answered from the last telemetry: never waits for the simulation."""
    st = live.status()
    scene = request.app.state.scene
    return Health(
        preset=st.preset, paused=st.paused, running=st.running, loop_late_s=live.late_s,
        t=st.t, step=st.step, version=live.stack().version, telemetry_clients=live.hub.clients,
        viser_url=request.app.state.viser_url,
        scene_frames=None if scene is None else scene.frames,
        failure_counts=_failure_counts(st),
    )  # fmt: skip


def _failure_counts(status: SimStatus) -> FailureReportModel | None:
    report = status.failure_counts
    return None if report is None else FailureReportModel.model_validate(asdict(report))


def robot_info(model: str) -> RobotInfo:
    """The robot model ``model`` by name and label (its name when it has no label)."""
    return RobotInfo(name=model, label=ROBOT_LABELS.get(model, model.replace("_", " ")))


@functools.cache
def _presets() -> tuple[PresetInfo, ...]:
    return tuple(PresetInfo(name=name, description=(p := load_preset(name)).description,
                            model=p.model, robot=robot_info(p.model))
                 for name in list_presets())  # fmt: skip


@router.get("/api/presets", response_model=PresetList, tags=["session"])
def presets(live: Live) -> PresetList:
    """The presets that ``POST /api/session/preset`` accepts."""
    return PresetList(presets=list(_presets()), current=live.status().preset)


def _sim(call, prefix: str = "body"):  # type: ignore[no-untyped-def]
    try:
        return status_reply(call())
    except LoopError as err:
        raise from_loop(err, prefix) from None


@router.post("/api/session/preset", response_model=SimStatusModel,
             responses=errors(400, 404, 413, 422, 503), tags=["session"])  # fmt: skip
def set_preset(body: PresetRequest, live: Live) -> SimStatusModel:
    """Load a preset: its scene, start state and stack (the simulation restarts)."""
    return _sim(lambda: live.load_preset(body.name))


@router.get("/api/experiment", response_model=dict[str, Any], responses=errors(503),
            tags=["session"])  # fmt: skip
def get_experiment(live: Live) -> dict[str, Any]:
    """The whole experiment as one preset document — scene (``model``), start state, stack,
    timeline (while it is in force), solver — that ``PUT /api/experiment`` loads and
    ``taskstack run FILE --headless`` runs, to the same result."""
    try:
        return live.experiment()
    except LoopError as err:
        raise from_loop(err) from None


@router.put("/api/experiment", response_model=SimStatusModel,
            responses=errors(400, 413, 422, 503), tags=["session"])  # fmt: skip
def put_experiment(body: Annotated[dict[str, Any], Body()], live: Live) -> SimStatusModel:
    """Load an experiment (a preset document): the simulation restarts from its start state."""
    return _sim(lambda: live.load_experiment(body))


@router.post("/api/sim/reset", response_model=SimStatusModel, responses=SIM_ERRORS, tags=["sim"])
def sim_reset(live: Live) -> SimStatusModel:
    """Back to the start state; an edited stack stays in force."""
    return _sim(live.reset)


@router.post("/api/sim/pause", response_model=SimStatusModel, responses=SIM_ERRORS, tags=["sim"])
def sim_pause(live: Live) -> SimStatusModel:
    return _sim(live.pause)


@router.post("/api/sim/resume", response_model=SimStatusModel, responses=SIM_ERRORS,
             tags=["sim"])  # fmt: skip
def sim_resume(live: Live) -> SimStatusModel:
    return _sim(live.resume)


@router.post("/api/sim/step", response_model=SimStatusModel,
             responses={**BODY_ERRORS, **SIM_ERRORS}, tags=["sim"])  # fmt: skip
def sim_step(live: Live, body: Annotated[StepRequest | None, Body()] = None) -> SimStatusModel:
    """Pause, then advance ``n`` control steps (default 1) — fewer when they take more than
    1 s of computation: the reply's ``t`` and ``step`` say how far it went."""
    return _sim(lambda: live.step(body.n if body is not None else 1))


@router.put("/api/sim/speed", response_model=SimStatusModel,
            responses={**BODY_ERRORS, **SIM_ERRORS}, tags=["sim"])  # fmt: skip
def sim_speed(body: SpeedRequest, live: Live) -> SimStatusModel:
    """Run at ``factor`` × real time; 0 fast-forwards (as fast as the steps go)."""
    return _sim(lambda: live.set_speed(body.factor))


@router.get("/api/ghost", response_model=GhostState, tags=["ghost"])
def get_ghost(live: Live) -> GhostState:
    """Whether the ghost robot runs, and its solver."""
    return GhostState.of(live.ghost)


@router.put("/api/ghost", response_model=GhostState, responses={**BODY_ERRORS, **SIM_ERRORS},
            tags=["ghost"])  # fmt: skip
def put_ghost(body: GhostRequest, live: Live) -> GhostState:
    """Switch the ghost on (or change its solver): a second robot running this solver on the
    same stack, in its own simulation, from the main robot's state."""
    settings = body.to_settings()
    _sim(lambda: live.set_ghost(settings))
    return get_ghost(live)


@router.delete("/api/ghost", response_model=GhostState, responses=SIM_ERRORS, tags=["ghost"])
def delete_ghost(live: Live) -> GhostState:
    _sim(lambda: live.set_ghost(None))
    return GhostState(on=False)


@router.post("/api/ghost/sync", response_model=SimStatusModel,
             responses=errors(422, 503), tags=["ghost"])  # fmt: skip
def sync_ghost(live: Live) -> SimStatusModel:
    """Put the ghost back onto the main robot's state."""
    return _sim(live.sync_ghost)


@router.get("/api/lp", response_model=LPPattern | None, responses=errors(422, 503),
            tags=["sim"])  # fmt: skip
def lp_pattern(
    live: Live, robot: Annotated[str, Query(pattern=f"^({MAIN}|{GHOST})$")] = MAIN
) -> LPPattern | None:
    """The LP of the robot's last step: sparsity pattern, rows by level, active rows (null
    before the first step, or for a method without a compiled LP)."""
    try:
        lp = live.lp(robot)
    except LoopError as err:
        raise from_loop(err, "query") from None
    return None if lp is None else LPPattern(**lp)


@router.get("/api/telemetry", response_model=TelemetryResponse, responses=errors(422),
            tags=["sim"])  # fmt: skip
def telemetry(
    live: Live,
    last: Annotated[int, Query(ge=1, le=MAX_TELEMETRY, description="most recent steps")] = 100,
    robot: Annotated[str, Query(pattern=f"^({MAIN}|{GHOST})$")] = MAIN,
) -> TelemetryResponse:
    """The most recent step records of a robot, oldest first (derived figures on the last)."""
    records, total = live.telemetry(last, robot)
    if robot == GHOST and live.ghost is None:
        raise ApiError("invalid", [("query.robot", "the ghost is off")])
    return TelemetryResponse(records=[TelemetryRecord.model_validate(r) for r in records],
                             total=total, capacity=HISTORY,
                             failure_counts=_failure_counts(live.status()))  # fmt: skip


@router.websocket("/ws/telemetry")
async def telemetry_ws(websocket: WebSocket) -> None:
    """A JSON text message at the live session's telemetry rate (30 Hz), downsampled."""
    live: LiveClient = websocket.app.state.live
    await websocket.accept()
    sid, queue = live.hub.subscribe()

    async def wait_closed() -> None:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                return

    closed = asyncio.create_task(wait_closed())
    try:
        while True:
            nxt = asyncio.create_task(queue.get())
            done, _ = await asyncio.wait({nxt, closed}, return_when=asyncio.FIRST_COMPLETED)
            if closed in done:
                nxt.cancel()
                break
            await websocket.send_text(nxt.result())
    except Exception:  # the client vanished mid-send: drop it
        pass
    finally:
        live.hub.unsubscribe(sid)
        closed.cancel()
        with contextlib.suppress(Exception):
            await websocket.close()
