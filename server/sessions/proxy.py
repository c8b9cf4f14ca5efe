"""Requests and WebSockets of ``/s/{id}/…`` forwarded to the session's child on 127.0.0.1.

``/s/{id}/viser/…`` goes to the child's Viser server (its page and its WebSocket), everything
else to the child's API (the page, REST, ``/ws/telemetry``). Bodies are passed as they are (a
compressed reply stays compressed); the request waits for a child that is still starting.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from urllib.parse import quote

import httpx
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.websockets import WebSocket, WebSocketDisconnect
from taskstack.server.sessions.manager import Session
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed, InvalidHandshake, InvalidURI
from websockets.typing import Subprotocol

VISER_PREFIX = "viser"
START_TIMEOUT_S = 60.0  # [s] how long a request waits for its session's child to start
UPSTREAM_TIMEOUT_S = 60.0  # [s] a reply of the child (its own deadlines are shorter)
WS_OPEN_TIMEOUT_S = 10.0  # [s] the child's WebSocket handshake (it is running: ready above)
# Hop-by-hop headers (RFC 9110 §7.6.1) and those the proxy sets itself.
_DROP = frozenset(
    {"connection", "keep-alive", "proxy-authenticate", "proxy-authorization", "te", "trailer"}
    | {"transfer-encoding", "upgrade", "host", "content-length"}
)
WS_NOT_READY = 1013  # "try again later": the session's child did not start
WS_GONE = 4404  # the session does not exist (any more)
# The child's close codes told to the client as they are (1006 and the like cannot be sent).
_PASSED_CLOSE_CODES = frozenset({1000, 1001, 1011, 1012, 1013})


def raw_rest(scope: dict, session_id: str, rest: str) -> str:
    """The request's path after ``/s/{id}/`` as the client sent it (``%2F`` stays escaped, so
    that a task named ``a/b`` stays one path segment); ``rest`` when the raw path is unknown."""
    raw = scope.get("raw_path")
    marker = f"/s/{session_id}/"
    if isinstance(raw, bytes) and (at := raw.decode("latin-1").find(marker)) >= 0:
        return raw.decode("latin-1")[at + len(marker) :]
    return quote(rest)


def _relative_location(location: str, port: int, rest: str) -> str:
    """A redirect of the child to itself (``http://127.0.0.1:port/x``), relative to the
    client's URL under the session (a reverse proxy's prefix stays)."""
    own = f"http://127.0.0.1:{port}/"
    if not location.startswith(own):
        return location
    return "../" * rest.count("/") + location[len(own) :] or "./"


def target(session: Session, rest: str) -> tuple[int | None, str]:
    """The child's port and path for the front's ``/s/{id}/{rest}``."""
    head, _, tail = rest.partition("/")
    if head == VISER_PREFIX:
        return session.viser_port, "/" + tail
    return session.api_port, "/" + rest


async def wait_ready(session: Session, timeout_s: float = START_TIMEOUT_S) -> str | None:
    """Wait for the child to be ready; None, or why it is not."""
    end = time.monotonic() + timeout_s
    while not session.ready.is_set():
        if session.failed is not None:
            return session.failed
        if time.monotonic() > end:
            return f"the session did not start within {timeout_s:.0f} s"
        await asyncio.sleep(0.05)
    return None


def _error(status: int, message: str, retry_after: int | None = None) -> JSONResponse:
    headers = {"Retry-After": str(retry_after)} if retry_after is not None else None
    return JSONResponse({"message": message, "detail": []}, status_code=status, headers=headers)


async def forward_http(client: httpx.AsyncClient, request: Request, session: Session,
                       rest: str) -> Response:  # fmt: skip
    """Forward ``request`` to the session's child; its reply, or a JSON error (503/502)."""
    session.claimed = True
    session.touch()
    problem = await wait_ready(session)
    if problem is not None:
        return _error(503, problem, retry_after=2)
    port, path = target(session, rest)
    if port is None:
        return _error(404, "this session runs without a 3D scene")
    url = f"http://127.0.0.1:{port}{path}"
    if request.url.query:
        url += "?" + request.url.query
    headers = [(k, v) for k, v in request.headers.items() if k.lower() not in _DROP]
    try:
        outgoing = client.build_request(request.method, url, headers=headers,
                                        content=await request.body())  # fmt: skip
        upstream = await client.send(outgoing, stream=True)
        try:
            body = b"".join([chunk async for chunk in upstream.aiter_raw()])  # still encoded
        finally:
            await upstream.aclose()
    except httpx.HTTPError as err:
        return _error(502, f"the session's server does not answer: {type(err).__name__}")
    finally:
        session.touch()
    out = [(k, _relative_location(v, port, rest) if k.lower() == "location" else v)
           for k, v in upstream.headers.multi_items() if k.lower() not in _DROP]  # fmt: skip
    response = Response(content=body, status_code=upstream.status_code)
    response.raw_headers = [(k.encode("latin-1"), v.encode("latin-1")) for k, v in out] + [
        (b"content-length", str(len(body)).encode())
    ]
    return response


async def forward_ws(websocket: WebSocket, session: Session, rest: str) -> None:
    """Relay ``websocket`` to the session's child, both ways, text and binary, until either
    side closes; the client's subprotocols are offered to the child (Viser's ``viser-v…``)."""
    session.claimed = True
    problem = await wait_ready(session)
    port, path = target(session, rest)
    if problem is not None or port is None:
        await websocket.close(code=WS_NOT_READY)
        return
    url = f"ws://127.0.0.1:{port}{path}"
    if websocket.url.query:
        url += "?" + websocket.url.query
    offered = [Subprotocol(p) for p in websocket.scope.get("subprotocols", [])]
    try:
        upstream = await connect(url, subprotocols=offered or None, max_size=None,
                                 compression=None, open_timeout=WS_OPEN_TIMEOUT_S)  # fmt: skip
    except (OSError, InvalidHandshake, InvalidURI, TimeoutError):
        await websocket.close(code=WS_NOT_READY)
        return
    session.open_sockets += 1
    try:
        await websocket.accept(subprotocol=upstream.subprotocol)
        await _relay(websocket, upstream)
    finally:
        session.open_sockets -= 1
        session.touch()
        await upstream.close()
        with contextlib.suppress(RuntimeError, WebSocketDisconnect):
            code = upstream.close_code
            await websocket.close(code=code if code in _PASSED_CLOSE_CODES else 1000)


async def _relay(websocket: WebSocket, upstream: ClientConnection) -> None:
    async def down() -> None:
        with contextlib.suppress(ConnectionClosed, WebSocketDisconnect, RuntimeError):
            async for message in upstream:
                if isinstance(message, bytes):
                    await websocket.send_bytes(message)
                else:
                    await websocket.send_text(message)

    async def up() -> None:
        with contextlib.suppress(ConnectionClosed, WebSocketDisconnect, RuntimeError):
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    return
                if message.get("bytes") is not None:
                    await upstream.send(message["bytes"])
                elif message.get("text") is not None:
                    await upstream.send(message["text"])

    tasks = [asyncio.create_task(down()), asyncio.create_task(up())]
    _, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    for task in pending:
        task.cancel()
    for task in pending:
        with contextlib.suppress(asyncio.CancelledError):
            await task
