"""Test hooks, registered only by ``taskstack serve --test-hooks``."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends
from pydantic import BaseModel, ConfigDict, Field
from taskstack.server.api.deps import get_live, status_reply
from taskstack.server.api.models import SimStatusModel
from taskstack.server.live import LiveClient

router = APIRouter(tags=["debug"], include_in_schema=False)


class StallRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")

    seconds: Annotated[float, Field(gt=0.0, le=60.0)]


@router.post("/api/debug/stall", response_model=SimStatusModel)
def stall(body: StallRequest, live: Annotated[LiveClient, Depends(get_live)]) -> SimStatusModel:
    """The loop's next step takes ``seconds`` longer (it holds its process busy)."""
    return status_reply(live.stall(body.seconds))
