"""Shared route helpers: the live session of the app and the documented error replies."""

from __future__ import annotations

from typing import Any

from fastapi import Request

from server.api.models import ErrorResponse, SimStatusModel, StackResponse
from server.live import LiveSession, SimStatus, StackView


def get_live(request: Request) -> LiveSession:
    """The :class:`LiveSession` the app was created with."""
    return request.app.state.live


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """``responses=`` of a route: the error shape for each code (422 replaces FastAPI's)."""
    text = {
        400: "malformed JSON",
        404: "unknown preset, task or level",
        413: "body too large",
        422: "invalid field (named in detail[].field)",
    }
    return {c: {"model": ErrorResponse, "description": text.get(c, "error")} for c in codes}


BODY_ERRORS = errors(400, 413, 422)


def stack_reply(view: StackView) -> StackResponse:
    return StackResponse(version=view.version, document=view.document, disabled=list(view.disabled))


def status_reply(status: SimStatus) -> SimStatusModel:
    return SimStatusModel(**status.__dict__)
