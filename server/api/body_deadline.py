"""Request bodies have a read deadline: a slow or short body is answered 408, not held open.

Without it a client that declares ``Content-Length: 50000000`` and sends a few kilobytes holds a
connection (and the request's coroutine) forever: uvicorn waits for the rest as long as the
socket stays open. :class:`BodyDeadline` gives every request ``BODY_READ_DEADLINE`` seconds from
its first byte of headers to its last byte of body, whatever the framing (``Content-Length`` or
chunked), so the same limit holds behind a reverse proxy that streams bodies through.
"""

from __future__ import annotations

import asyncio
import json
from typing import Any

from starlette.types import ASGIApp, Message, Receive, Scope, Send

BODY_READ_DEADLINE = 5.0  # [s] a whole request body (4 MiB at ≥ 1 MB/s)


class BodyDeadline:
    """ASGI middleware: the body of an HTTP request must arrive within ``seconds``.

    Past the deadline the client gets HTTP 408 with the API's error shape, the application sees
    a disconnect (and anything it still sends is dropped), and uvicorn closes the connection.
    Reads after the body is complete (an application waiting for a disconnect) are not bounded.
    """

    def __init__(self, app: ASGIApp, seconds: float = BODY_READ_DEADLINE) -> None:
        self.app = app
        self.seconds = seconds

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.seconds
        state: dict[str, Any] = {"complete": False, "expired": False, "started": False}

        async def guarded_send(message: Message) -> None:
            if state["expired"]:
                return
            if message["type"] == "http.response.start":
                state["started"] = True
            await send(message)

        async def guarded_receive() -> Message:
            if state["complete"] or state["expired"]:
                return await receive()
            try:
                message = await asyncio.wait_for(receive(), max(deadline - loop.time(), 0.0))
            except TimeoutError:
                await self._expire(state, send)
                return {"type": "http.disconnect"}
            if message["type"] != "http.request" or not message.get("more_body", False):
                state["complete"] = True
            return message

        try:
            await self.app(scope, guarded_receive, guarded_send)
        except Exception:
            if not state["expired"]:
                raise  # the application's own error; after the 408 it only saw a disconnect

    async def _expire(self, state: dict[str, Any], send: Send) -> None:
        """Answer 408 (unless a response already started) and mute the application."""
        started = state["started"]
        state["expired"] = True
        if started:
            return
        from taskstack.server.api.errors import error_body

        msg = f"the request body did not arrive within {self.seconds:g} s"
        body = json.dumps(error_body([("body", msg, "timeout")])).encode()
        await send({"type": "http.response.start", "status": 408,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode()),
                                (b"connection", b"close")]})  # fmt: skip
        await send({"type": "http.response.body", "body": body})


__all__ = ["BODY_READ_DEADLINE", "BodyDeadline"]
