"""Health, presets, simulation control and telemetry (REST and WebSocket)."""

from __future__ import annotations

import asyncio
import contextlib
from typing import Annotated

from fastapi import APIRouter, Body, Depends, Query, Request, WebSocket

from server.api.deps import BODY_ERRORS, errors, get_live, status_reply
from server.api.models import (
    Health,
    PresetInfo,
    PresetList,
    PresetRequest,
    SimStatusModel,
    StepRequest,
    TelemetryRecord,
    TelemetryResponse,
)
from server.live import LiveSession
from tasks.presets import list_presets, load_preset

MAX_TELEMETRY = 2_000  # ≈ 10 s at Ts = 5 ms; ~4 MB of JSON

router = APIRouter()
Live = Annotated[LiveSession, Depends(get_live)]


@router.get("/api/health", response_model=Health, tags=["session"])
def health(live: Live, request: Request) -> Health:
    """Liveness: the preset, whether the simulation runs, its time and the stack version."""
    st = live.status()
    return Health(
        preset=st.preset,
        paused=st.paused,
        running=st.running,
        t=st.t,
        step=st.step,
        version=st.version,
        telemetry_clients=live.hub.clients,
        viser_url=request.app.state.viser_url,
    )


@router.get("/api/presets", response_model=PresetList, tags=["session"])
def presets(live: Live) -> PresetList:
    """The presets that ``POST /api/session/preset`` accepts."""
    out = []
    for name in list_presets():
        p = load_preset(name)
        out.append(PresetInfo(name=name, description=p.description, model=p.model))
    return PresetList(presets=out, current=live.preset.name)


@router.post(
    "/api/session/preset",
    response_model=SimStatusModel,
    responses=errors(400, 404, 413, 422),
    tags=["session"],
)
def set_preset(body: PresetRequest, live: Live) -> SimStatusModel:
    """Load a preset: its scene, start state and stack (the simulation restarts)."""
    return status_reply(live.load_preset(body.name))


@router.post("/api/sim/reset", response_model=SimStatusModel, tags=["sim"])
def sim_reset(live: Live) -> SimStatusModel:
    """Back to the start state; an edited stack stays in force."""
    return status_reply(live.reset())


@router.post("/api/sim/pause", response_model=SimStatusModel, tags=["sim"])
def sim_pause(live: Live) -> SimStatusModel:
    return status_reply(live.pause())


@router.post("/api/sim/resume", response_model=SimStatusModel, tags=["sim"])
def sim_resume(live: Live) -> SimStatusModel:
    return status_reply(live.resume())


@router.post("/api/sim/step", response_model=SimStatusModel, responses=BODY_ERRORS, tags=["sim"])
def sim_step(live: Live, body: Annotated[StepRequest | None, Body()] = None) -> SimStatusModel:
    """Pause, then advance ``n`` control steps (default 1)."""
    return status_reply(live.step(body.n if body is not None else 1))


@router.get("/api/telemetry", response_model=TelemetryResponse, responses=errors(422), tags=["sim"])
def telemetry(
    live: Live,
    last: Annotated[int, Query(ge=1, le=MAX_TELEMETRY, description="most recent steps")] = 100,
) -> TelemetryResponse:
    """The most recent step records, oldest first."""
    with live.locked() as session:
        total = session.telemetry.total
    records = [TelemetryRecord.model_validate(r) for r in live.telemetry(last)]
    return TelemetryResponse(records=records, total=total, capacity=live.telemetry_capacity)


@router.websocket("/ws/telemetry")
async def telemetry_ws(websocket: WebSocket) -> None:
    """A JSON text message at the live session's telemetry rate (≥ 20 Hz), downsampled."""
    live: LiveSession = websocket.app.state.live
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
