"""The sessions front of ``taskstack serve --sessions N``: one simulation per visitor.

``GET /`` gives the browser a session (cookie ``taskstack_session``) and redirects it to
``s/{id}/``; everything under ``/s/{id}/`` (the page, REST, WebSockets, ``viser/``) is the
session's own child server (:mod:`.proxy`). Over the limit, ``GET /`` is a 503 page with
``Retry-After`` that says all sessions are in use. Every redirect is relative, so a reverse proxy
may serve the front under any prefix. ``GET /api/sessions`` tells the limit and the sessions in
use. The front's port is the only one open to the outside; the children listen on 127.0.0.1.
"""

from __future__ import annotations

import argparse
import contextlib
import html
import math
import sys
import threading
import time
from collections.abc import AsyncIterator
from types import FrameType
from typing import Any

import httpx
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket
from taskstack.server.sessions.manager import SessionManager, SessionsFull
from taskstack.server.sessions.proxy import (
    UPSTREAM_TIMEOUT_S,
    VISER_PREFIX,
    WS_GONE,
    forward_http,
    forward_ws,
    raw_rest,
)

COOKIE = "taskstack_session"
RETRY_AFTER_MAX_S = 120  # [s] what the full page asks a browser to wait at most
METHODS = ["GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"]

_FULL_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Taskstack: all sessions in use</title>
<meta http-equiv="refresh" content="{retry}"></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 3em auto">
<h1>All {limit} sessions are in use</h1>
<p>This server runs {limit} simulations at once, one per visitor, and every one is taken.
A session ends {idle} after its visitor closes the page. This page tries again in {retry} s.</p>
</body></html>
"""


def child_command(args: argparse.Namespace) -> list[str]:
    """The ``taskstack serve`` of one session: ``args``' preset and flags, free ports on
    127.0.0.1, the scene's URL relative to the session's path."""
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--host", "127.0.0.1", "--port", "0",
           "--viser-port", "0", "--preset", args.preset,
           "--public-viser-url", f"{VISER_PREFIX}/"]  # fmt: skip
    cmd += [flag for flag, on in (("--paused", args.paused), ("--no-scene", args.no_scene),
                                  ("--test-hooks", args.test_hooks)) if on]  # fmt: skip
    return cmd


def _duration(seconds: float) -> str:
    return f"{seconds / 60:g} min" if seconds >= 120 else f"{seconds:g} s"


def create_front(manager: SessionManager) -> Starlette:
    """The front's application over ``manager`` (whose children the caller stops)."""
    retry = max(1, min(RETRY_AFTER_MAX_S, math.ceil(manager.idle_s)))

    def full_page() -> HTMLResponse:
        page = _FULL_PAGE.format(limit=manager.limit, idle=html.escape(_duration(manager.idle_s)),
                                 retry=retry)  # fmt: skip
        return HTMLResponse(page, status_code=503, headers={"Retry-After": str(retry)})

    def to_session(session_id: str, query: str) -> RedirectResponse:
        location = f"s/{session_id}/" + (f"?{query}" if query else "")
        response = RedirectResponse(location, status_code=303)
        response.set_cookie(COOKIE, session_id, httponly=True, samesite="lax")
        return response

    async def assign(request: Request) -> Response:
        """A session for this browser: its cookie's, else a new one; over the limit, the page."""
        session = manager.get(request.cookies.get(COOKIE))
        if session is None and request.method == "HEAD":
            return Response(status_code=200)  # a health check starts no session
        if session is None:
            try:
                session = manager.create()
            except SessionsFull:
                return full_page()
        return to_session(session.id, request.url.query)

    async def status(_request: Request) -> JSONResponse:
        return JSONResponse({"limit": manager.limit, "active": manager.active(),
                             "idle_timeout_s": manager.idle_s})  # fmt: skip

    async def slash(request: Request) -> Response:
        return RedirectResponse(f"{request.path_params['sid']}/", status_code=308)

    async def proxy(request: Request) -> Response:
        sid, rest = request.path_params["sid"], request.path_params["rest"]
        session = manager.get(sid)
        if (
            rest == ""
            and request.method == "GET"
            and (session is None or request.cookies.get(COOKIE) != sid)
        ):
            # A page of an ended session, or another browser's link: this browser's own session
            # (the query, e.g. a shared experiment, goes along).
            query = request.url.query
            return RedirectResponse("../../" + (f"?{query}" if query else ""), status_code=303)
        if session is None:
            return JSONResponse({"message": f"no session {sid!r}: it ended or never existed "
                                 "(open the page again for a new one)", "detail": []},
                                status_code=404)  # fmt: skip
        rest = raw_rest(request.scope, sid, rest)
        return await forward_http(request.app.state.http, request, session, rest)

    async def proxy_ws(websocket: WebSocket) -> None:
        session = manager.get(websocket.path_params["sid"])
        if session is None:
            await websocket.close(code=WS_GONE)
            return
        sid, rest = websocket.path_params["sid"], websocket.path_params["rest"]
        await forward_ws(websocket, session, raw_rest(websocket.scope, sid, rest))

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        limits = httpx.Limits(max_connections=None, max_keepalive_connections=4 * manager.limit)
        async with httpx.AsyncClient(timeout=UPSTREAM_TIMEOUT_S, limits=limits) as client:
            app.state.http = client
            yield

    routes = [
        Route("/", assign, methods=["GET", "HEAD"]),
        Route("/api/sessions", status, methods=["GET"]),
        Route("/s/{sid}", slash, methods=METHODS),
        Route("/s/{sid}/{rest:path}", proxy, methods=METHODS),
        WebSocketRoute("/s/{sid}/{rest:path}", proxy_ws),
    ]
    return Starlette(routes=routes, lifespan=lifespan)


def _front_server_class() -> type:
    import uvicorn

    class FrontServer(uvicorn.Server):
        """uvicorn's server that, on SIGINT/SIGTERM, also asks the children to stop at once."""

        def __init__(self, config: uvicorn.Config, manager: SessionManager) -> None:
            super().__init__(config)
            self.manager = manager

        def handle_exit(self, sig: int, frame: FrameType | None) -> None:
            self.manager.terminate_all()
            super().handle_exit(sig, frame)

    return FrontServer


def run_front(args: argparse.Namespace, stop: Any, t0: float) -> int:
    """Serve the front until SIGINT/SIGTERM, then stop every child; the exit code."""
    import uvicorn
    from taskstack.server.serve import EXIT_ERROR, EXIT_OK, _bind, _url

    try:
        sock = _bind(args.host, args.port)
    except OSError as err:
        print(f"taskstack serve: cannot bind {args.host}:{args.port}: {err}", file=sys.stderr)
        return EXIT_ERROR
    manager = SessionManager(child_command(args), limit=args.sessions, idle_s=args.session_idle)
    try:
        config = uvicorn.Config(create_front(manager), log_level="warning", lifespan="on",
                                timeout_graceful_shutdown=1)  # fmt: skip
        server = _front_server_class()(config, manager)
        stop.server = server
        url = _url(args.host, sock.getsockname()[1])

        def announce() -> None:
            while not server.started and not server.should_exit:
                time.sleep(0.01)
            if server.started:
                print(f"Taskstack sessions: {url}  (up to {args.sessions}, one per visitor; "
                      f"idle ones stop after {_duration(args.session_idle)})")  # fmt: skip
                print(f"ready in {time.perf_counter() - t0:.2f} s  (Ctrl-C stops)", flush=True)

        threading.Thread(target=announce, daemon=True).start()
        manager.start_reaper()
        if not stop.requested.is_set():
            server.run(sockets=[sock])
    finally:
        manager.stop_all()
        with contextlib.suppress(OSError):
            sock.close()
    print("stopped", flush=True)
    return EXIT_OK
