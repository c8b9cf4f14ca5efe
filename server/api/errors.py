"""Errors: every refusal has one reply shape, and each *kind* of error one HTTP status, here.

:data:`STATUS` maps each kind to its status (malformed 400, unknown name 404, a stale edit
409, too large 413, invalid or infeasible 422, too many solves 429, a busy or failed loop 503,
a solve over its time limit 504; 429 and 503 carry ``Retry-After``). The reply is
``{"message", "detail": [{"field", "msg", "loc", "type"}], "conflict"?}``; ``field`` names the
offending field (``body.levels.1.gamma``, ``path.name``); ``conflict`` lists the hard task rows
of an infeasible stack. :class:`BodyGuard` bounds and checks request bodies before the
application sees them.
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
from taskstack.errors import error_fields
from taskstack.hlp.document import DocumentError
from taskstack.server.live import LoopError
from taskstack.stack.edits import EditError, EditErrorKind

MAX_BODY_BYTES = 1 << 20  # 1 MiB: stack documents and edits
MAX_SOLVE_BODY_BYTES = 4 << 20  # 4 MiB: POST /api/solve
MAX_DRAIN_BYTES = 64 << 20  # an oversized body is read (and dropped) up to this much
SOLVE_PATH = "/api/solve"
RETRY_AFTER_S = 1  # [s] the Retry-After of 429 and 503

#: Error kind → HTTP status.
STATUS: dict[str, int] = {
    "malformed": 400,  # malformed JSON, not UTF-8, nested too deep
    "not_found": 404,  # unknown preset, task or level
    "conflict": 409,  # the stack changed under the edit
    "too_large": 413,  # body over the size limit
    "invalid": 422,  # invalid field, infeasible stack
    "too_many": 429,  # too many solves at once (Retry-After)
    "busy": 503,  # the simulation did not answer in time (Retry-After)
    "internal": 503,  # the loop process is gone or failed: the API itself is fine
    "timeout": 504,  # a solve over its time limit
}


class ApiError(Exception):
    """An error of a ``kind`` with ``(field, message)`` pairs (and extra reply fields)."""

    def __init__(self, kind: str, errors: list[tuple[str, str]], **extra: Any) -> None:
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.kind, self.errors, self.extra = kind, errors, extra


def error_body(items: list[tuple[str, str, str]], **extra: Any) -> dict[str, Any]:
    """The JSON of an :class:`ErrorResponse` from ``(field, message, type)`` triples."""
    detail = [
        {"field": f, "msg": m, "loc": f.split(".") if f else [], "type": t} for f, m, t in items
    ]
    message = "; ".join(f"{f}: {m}" if f else m for f, m, _ in items) or "error"
    return {"message": message, "detail": detail, **extra}


def error_response(kind: str, items: list[tuple[str, str, str]], **extra: Any) -> JSONResponse:
    status = STATUS[kind]
    headers = {"Retry-After": str(RETRY_AFTER_S)} if status in (429, 503) else None
    return JSONResponse(error_body(items, **extra), status_code=status, headers=headers)


#: Where a request's parts are named from: a field already under one keeps its name.
REQUEST_PARTS = ("body", "path", "query")


def prefixed(prefix: str, field: str) -> str:
    """``prefix.field`` (just ``prefix`` for an empty field; ``field`` as it is when it
    already names its part of the request, ``path.name``)."""
    if field.split(".", 1)[0] in REQUEST_PARTS:
        return field
    return f"{prefix}.{field}" if field else prefix


def from_edit(err: EditError, prefix: str = "body") -> ApiError:
    kind = "not_found" if err.kind == EditErrorKind.NOT_FOUND else "invalid"
    return ApiError(kind, [(prefixed(prefix, f), m) for f, m in err.errors])


def from_loop(err: LoopError, prefix: str = "body") -> ApiError:
    extra = {}
    if isinstance(err.value, dict) and err.value.get("conflict"):
        extra["conflict"] = err.value["conflict"]
    fields = [(prefixed(prefix, f) if err.kind in ("invalid", "not_found") else f or "", m)
              for f, m in err.errors]  # fmt: skip
    return ApiError(err.kind, fields, **extra)


def from_document(err: DocumentError) -> ApiError:
    """A problem document's errors (``levels[0].A``; a batch's ``[1].n``) under ``body``."""
    return ApiError("invalid", [("body" + ("" if not f or f.startswith("[") else ".") + f, m)
                                for f, m in err.fields])  # fmt: skip


async def _validation_handler(_: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, RequestValidationError)
    errs = err.errors()
    kind = "malformed" if any(e.get("type") == "json_invalid" for e in errs) else "invalid"
    items = [(f or "body", m, str(e.get("type", "value_error")))
             for (f, m), e in zip(error_fields(errs), errs, strict=True)]  # fmt: skip
    return error_response(kind, items)


async def _api_handler(_: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, ApiError)
    return error_response(err.kind, [(f, m, err.kind) for f, m in err.errors], **err.extra)


async def _edit_handler(request: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, EditError)
    return await _api_handler(request, from_edit(err))


async def _loop_handler(request: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, LoopError)
    return await _api_handler(request, from_loop(err))


async def _http_handler(_: Request, err: Exception) -> JSONResponse:
    assert isinstance(err, StarletteHTTPException)
    return JSONResponse(
        error_body([("", str(err.detail), "http_error")]),
        status_code=err.status_code,
        headers=getattr(err, "headers", None),
    )


async def _fallback_handler(_: Request, err: Exception) -> JSONResponse:  # pragma: no cover
    return JSONResponse(error_body([("", f"internal error: {type(err).__name__}: {err}",
                                     "internal")]), status_code=500)  # fmt: skip


def install_error_handlers(app: FastAPI) -> None:
    """Register the handlers above on ``app``."""
    app.add_exception_handler(RequestValidationError, _validation_handler)
    app.add_exception_handler(ApiError, _api_handler)
    app.add_exception_handler(EditError, _edit_handler)
    app.add_exception_handler(LoopError, _loop_handler)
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
    """ASGI middleware: bounded body read, size limit (413) and strict JSON (400/422).

    Pure ASGI: it reads each POST/PUT/PATCH body first, up to ``MAX_BODY_BYTES`` (``/api/solve``:
    ``MAX_SOLVE_BODY_BYTES``), and replays it to the application. A body over the limit is
    drained (up to ``MAX_DRAIN_BYTES``), so that a client that sends it all before reading
    still gets the 413.
    """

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
            await self._too_large(scope, receive, send, f"body of {int(declared)} bytes", limit)
            return
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            more = message.get("more_body", False)
            if size > limit:
                if more:
                    await self._too_large(scope, receive, send, f"body over {size} bytes", limit)
                else:
                    await self._reply(scope, receive, send, limit, f"body over {size} bytes")
                return
            chunks.append(chunk)
        body = b"".join(chunks)
        # /api/solve bodies (up to 4 MiB) are parsed in its worker process, off the event loop.
        checked = scope["path"] != SOLVE_PATH
        problem = _check_json(body, headers.get(b"content-type", b"")) if checked else None
        if problem is not None:
            kind, field, msg = problem
            await error_response(kind, [(field, msg, "json_invalid")])(scope, receive, send)
            return
        sent = False

        async def replay() -> Message:
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _too_large(
        self, scope: Scope, receive: Receive, send: Send, what: str, limit: int
    ) -> None:
        """Drain the rest of the body (bounded), then answer 413: a client that writes its
        whole body before reading would otherwise see a reset connection, not the reply."""
        drained, more = 0, True
        while more and drained < MAX_DRAIN_BYTES:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            drained += len(message.get("body", b""))
            more = message.get("more_body", False)
        await self._reply(scope, receive, send, limit, what)

    @staticmethod
    async def _reply(scope: Scope, receive: Receive, send: Send, limit: int, what: str) -> None:
        msg = f"{what}: at most {limit} bytes accepted"
        await error_response("too_large", [("body", msg, "too_large")])(scope, receive, send)


def _check_json(body: bytes, content_type: bytes) -> tuple[str, str, str] | None:
    """``(kind, field, message)`` if a JSON body is malformed or holds NaN/inf."""
    if not body or (content_type and b"json" not in content_type.lower()):
        return None
    try:
        data = json.loads(body)
    except UnicodeDecodeError:
        return "malformed", "body", "not UTF-8"
    except json.JSONDecodeError as err:
        return "malformed", "body", f"malformed JSON: {err.msg} (line {err.lineno}, " \
            f"column {err.colno})"  # fmt: skip
    except RecursionError:
        return "malformed", "body", "JSON nested too deeply"
    path = non_finite_path(data)
    if path is not None:
        return "invalid", path, "NaN and infinite numbers are not accepted"
    return None
