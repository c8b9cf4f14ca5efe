"""Shared route helpers: the live session of the app and the documented error replies."""

from __future__ import annotations

import dataclasses
from typing import Any

from fastapi import Request
from taskstack.server.api.models import ErrorResponse, SimStatusModel, StackResponse
from taskstack.server.live import LiveClient, SimStatus, StackView


def get_live(request: Request) -> LiveClient:
    """The :class:`LiveClient` the app was created with."""
    return request.app.state.live


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """``responses=`` of a route: the error shape for each code (422 replaces FastAPI's)."""
    text = {
        400: "malformed JSON",
        404: "unknown preset, task or level",
        409: "the stack changed meanwhile (the edit was not made)",
        413: "body too large",
        422: "invalid field (named in detail[].field); an infeasible stack lists its conflict",
        429: "too many solves at once (Retry-After)",
        503: "the simulation did not answer in time (Retry-After)",
        504: "the solve ran past its time limit",
    }
    return {c: {"model": ErrorResponse, "description": text.get(c, "error")} for c in codes}


BODY_ERRORS = errors(400, 413, 422)
EDIT_ERRORS = errors(400, 404, 409, 413, 422, 503)


def stack_reply(view: StackView) -> StackResponse:
    return StackResponse(version=view.version, document=view.document,
                         disabled=list(view.disabled), timeline=view.timeline)  # fmt: skip


def status_reply(status: SimStatus) -> SimStatusModel:
    return SimStatusModel(**dataclasses.asdict(status))
