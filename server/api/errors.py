"""Errors: one reply shape (:class:`~server.api.models.ErrorResponse`) for every 4xx.

* request validation (pydantic) → 422 naming each field (malformed JSON → 400);
* :class:`server.live.LiveError` → its status (404 unknown task/level, 422 invalid or
  infeasible stack);
* bodies over the size limit → 413 before any parsing; NaN/Infinity (or numbers that overflow
  to inf) anywhere in a JSON body → 422 naming the field; nesting too deep → 400.

A guard (:class:`BodyGuard`, pure ASGI) reads each POST/PUT/PATCH body first, bounded, and
replays it to the application.
"""

from __future__ import annotations

import json
import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from server.live import LiveError

MAX_BODY_BYTES = 1 << 20  # 1 MiB: stack documents and edits
MAX_SOLVE_BODY_BYTES = 4 << 20  # 4 MiB: POST /api/solve
SOLVE_PATH = "/api/solve"


def error_body(status: int, items: list[tuple[str, str, str]]) -> dict[str, Any]:
    """The JSON of an :class:`ErrorResponse` from ``(field, message, type)`` triples."""
    detail = [
        {"field": f, "msg": m, "loc": f.split(".") if f else [], "type": t} for f, m, t in items
    ]
    message = "; ".join(f"{f}: {m}" if f else m for f, m, _ in items) or f"HTTP {status}"
    return {"message": message, "detail": detail}


def error_response(status: int, items: list[tuple[str, str, str]]) -> JSONResponse:
    return JSONResponse(error_body(status, items), status_code=status)


def _field(loc: tuple | list) -> str:
    return ".".join(str(p) for p in loc)


async def _validation_handler(_: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, RequestValidationError)
    items, status = [], 422
    for e in err.errors():
        if e.get("type") == "json_invalid":
            status = 400
        msg = str(e.get("msg", "invalid")).removeprefix("Value error, ")
        items.append((_field(e.get("loc", ())) or "body", msg, str(e.get("type", "value_error"))))
    return error_response(status, items)


async def _live_handler(_: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, LiveError)
    kind = "not_found" if err.status == 404 else "value_error"
    return error_response(err.status, [(f, m, kind) for f, m in err.errors])


async def _http_handler(_: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, StarletteHTTPException)
    return JSONResponse(
        error_body(err.status_code, [("", str(err.detail), "http_error")]),
        status_code=err.status_code,
        headers=getattr(err, "headers", None),
    )


async def _fallback_handler(_: Request, err: Exception) -> JSONResponse:  # pragma: no cover
    return error_response(500, [("", f"internal error: {type(err).__name__}: {err}", "internal")])


def install_error_handlers(app: FastAPI) -> None:
    """Register the handlers above on ``app``."""
    app.add_exception_handler(RequestValidationError, _validation_handler)
    app.add_exception_handler(LiveError, _live_handler)
    app.add_exception_handler(StarletteHTTPException, _http_handler)
    app.add_exception_handler(Exception, _fallback_handler)


def non_finite_path(value: Any, path: str = "body") -> str | None:
    """Dotted path of the first NaN/±inf number in a parsed JSON value, else None."""
    stack = [(value, path)]
    while stack:
        v, p = stack.pop()
        if isinstance(v, float) and not math.isfinite(v):
            return p
        if isinstance(v, dict):
            stack.extend((x, f"{p}.{k}") for k, x in v.items())
        elif isinstance(v, list):
            stack.extend((x, f"{p}.{i}") for i, x in enumerate(v))
    return None


class BodyGuard:
    """ASGI middleware: bounded body read, size limit (413) and strict JSON (400/422)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] not in ("POST", "PUT", "PATCH"):
            await self.app(scope, receive, send)
            return
        limit = MAX_SOLVE_BODY_BYTES if scope["path"] == SOLVE_PATH else MAX_BODY_BYTES
        headers = dict(scope.get("headers") or [])
        declared = headers.get(b"content-length")
        if declared is not None and declared.isdigit() and int(declared) > limit:
            await self._reply(scope, receive, send, 413, f"body of {int(declared)} bytes", limit)
            return
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > limit:
                await self._reply(scope, receive, send, 413, f"body over {size} bytes", limit)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        body = b"".join(chunks)
        problem = _check_json(body, headers.get(b"content-type", b""))
        if problem is not None:
            status, field, msg = problem
            await JSONResponse(error_body(status, [(field, msg, "json_invalid")]), status)(
                scope, receive, send
            )
            return
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    @staticmethod
    async def _reply(
        scope: Scope, receive: Receive, send: Send, status: int, what: str, limit: int
    ) -> None:
        msg = f"{what}: at most {limit} bytes accepted"
        await JSONResponse(error_body(status, [("body", msg, "too_large")]), status)(
            scope, receive, send
        )


def _check_json(body: bytes, content_type: bytes) -> tuple[int, str, str] | None:
    """``(status, field, message)`` if a JSON body is malformed or holds NaN/inf."""
    if not body or (content_type and b"json" not in content_type.lower()):
        return None
    try:
        data = json.loads(body)
    except UnicodeDecodeError:
        return 400, "body", "not UTF-8"
    except json.JSONDecodeError as err:
        return 400, "body", f"malformed JSON: {err.msg} (line {err.lineno}, column {err.colno})"
    except RecursionError:
        return 400, "body", "JSON nested too deeply"
    path = non_finite_path(data)
    if path is not None:
        return 422, path, "NaN and infinite numbers are not accepted"
    return None
