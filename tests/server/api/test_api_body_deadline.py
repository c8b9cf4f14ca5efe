"""Request bodies have a read deadline: slow and short bodies get 408, others pass untouched."""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Iterator

import pytest
import uvicorn
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse
from starlette.routing import Route
from taskstack.server.api.body_deadline import BodyDeadline

from tests.server.api.test_serve_subprocess import served  # noqa: F401 (a fixture)

DEADLINE = 1.0  # [s] the middleware's deadline in the in-process tests


async def echo(request: Request) -> JSONResponse:
    body = await request.body()
    return JSONResponse({"bytes": len(body)})


@pytest.fixture(scope="module")
def server() -> Iterator[int]:
    app = BodyDeadline(Starlette(routes=[Route("/echo", echo, methods=["POST"])]), DEADLINE)
    config = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning", lifespan="off")
    srv = uvicorn.Server(config)
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    while not srv.started:
        time.sleep(0.01)
    yield srv.servers[0].sockets[0].getsockname()[1]
    srv.should_exit = True
    thread.join(5)


def raw_request(port: int, head: bytes, parts: list[tuple[float, bytes]]) -> tuple[float, bytes]:
    """Send ``head`` then each ``(pause, bytes)``; the reply and the seconds until it came."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        t0 = time.perf_counter()
        s.sendall(head)
        for pause, data in parts:
            time.sleep(pause)
            try:
                s.sendall(data)
            except (BrokenPipeError, ConnectionResetError):
                break  # the server answered and closed before the body was done
        reply = b""
        while chunk := s.recv(65536):
            reply += chunk
        return time.perf_counter() - t0, reply


def post_head(length: int | None) -> bytes:
    framing = f"Content-Length: {length}" if length is not None else "Transfer-Encoding: chunked"
    return (f"POST /echo HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n{framing}\r\n"
            "Connection: close\r\n\r\n").encode()  # fmt: skip


def test_a_short_body_is_answered_408_within_the_deadline(server):
    """A body that declares 50 MB and sends 65 KB gets 408 about one deadline later."""
    took, reply = raw_request(server, post_head(50_000_000), [(0.0, b"x" * 65_000)])
    assert reply.startswith(b"HTTP/1.1 408")
    assert DEADLINE <= took < DEADLINE + 1.0
    assert json.loads(reply.split(b"\r\n\r\n", 1)[1])["detail"][0]["field"] == "body"


def test_a_slow_chunked_body_is_answered_408(server):
    """A chunked body trickling in past the deadline is cut off the same way."""
    parts = [(0.4, b"2\r\n{}\r\n")] * 5
    took, reply = raw_request(server, post_head(None), parts)
    assert reply.startswith(b"HTTP/1.1 408")
    assert took < DEADLINE + 1.5


def test_a_body_in_time_passes_untouched(server):
    """A body that arrives in pieces within the deadline reaches the application whole."""
    body = b"[" + b"0," * 50_000 + b"0]"
    parts = [(0.1, body[:40_000]), (0.1, body[40_000:])]
    _, reply = raw_request(server, post_head(len(body)), parts)
    assert reply.startswith(b"HTTP/1.1 200")
    assert json.loads(reply.split(b"\r\n\r\n", 1)[1]) == {"bytes": len(body)}


def test_taskstack_serve_answers_a_short_body_and_stays_up(served):  # noqa: F811
    """The real server answers a never-completed body 408 and keeps serving others."""
    _, api, _, _ = served
    port = int(api.rsplit(":", 1)[1])
    head = (b"PUT /api/stack HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Content-Length: 50000\r\nConnection: close\r\n\r\n")  # fmt: skip
    took, reply = raw_request(port, head, [(0.0, b"{" * 1000)])
    assert reply.startswith(b"HTTP/1.1 408")
    assert took < 5.0 + 1.5
    _, ok = raw_request(port, b"GET /api/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n",
                        [])  # fmt: skip
    assert ok.startswith(b"HTTP/1.1 200")
