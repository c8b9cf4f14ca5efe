"""A stand-in for a session's ``taskstack serve``: the same start-up lines, a tiny API.

``GET/PUT /api/stack`` keep a document in memory, ``/echo/…`` answers its raw path and query,
``/deep/redirect`` redirects to its own absolute URL of ``/api/stack``; ``WS /ws/telemetry``
sends one message then echoes, ``WS /`` is the "Viser" socket (it selects a ``viser-v…``
subprotocol and echoes bytes). ``fake_child.py fail`` exits with code 3 before ``ready``.
"""

from __future__ import annotations

import socket
import sys

import uvicorn
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, PlainTextResponse, RedirectResponse
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket

STATE: dict = {"stack": {"levels": []}}


async def stack(request: Request) -> JSONResponse:
    if request.method == "PUT":
        STATE["stack"] = await request.json()
    return JSONResponse(STATE["stack"])


async def echo_query(request: Request) -> PlainTextResponse:
    raw = request.scope["raw_path"].decode()
    return PlainTextResponse(f"{raw}?{request.url.query}", headers={"x-fake": "1"})


async def redirect(request: Request) -> RedirectResponse:
    return RedirectResponse(str(request.url.replace(path="/api/stack", query="")))


async def telemetry(ws: WebSocket) -> None:
    await ws.accept()
    await ws.send_json({"type": "telemetry"})
    while True:
        await ws.send_text(await ws.receive_text())


async def viser(ws: WebSocket) -> None:
    offered = [p for p in ws.scope.get("subprotocols", []) if p.startswith("viser-v")]
    await ws.accept(subprotocol=offered[0] if offered else None)
    while True:
        await ws.send_bytes(await ws.receive_bytes())


def main() -> None:
    if sys.argv[1:] == ["fail"]:
        print("cannot start: fake failure", flush=True)
        sys.exit(3)
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(16)
    port = sock.getsockname()[1]
    app = Starlette(routes=[
        Route("/api/stack", stack, methods=["GET", "PUT"]),
        Route("/echo/{rest:path}", echo_query),
        Route("/deep/redirect", redirect),
        WebSocketRoute("/ws/telemetry", telemetry),
        WebSocketRoute("/", viser),
    ])  # fmt: skip
    print(f"Taskstack API: http://127.0.0.1:{port}  (docs: …)", flush=True)
    print(f"Viser scene:   http://127.0.0.1:{port}", flush=True)
    print("ready in 0.01 s  (Ctrl-C stops)", flush=True)
    uvicorn.Server(uvicorn.Config(app, log_level="warning")).run(sockets=[sock])


if __name__ == "__main__":
    main()
