"""Fan-out of telemetry messages to WebSocket clients (asyncio queues, one per client).

Thread-safe: the publisher thread calls :meth:`TelemetryHub.publish`; each client's queue is
filled on its own event loop. A slow client loses its oldest messages, a vanished one is
dropped on the next publish.
"""

from __future__ import annotations

import asyncio
import threading


class TelemetryHub:
    """Thread-safe fan-out of encoded messages to asyncio subscribers."""

    def __init__(self, queue_size: int = 4) -> None:
        self._lock = threading.Lock()
        self._subs: dict[int, tuple[asyncio.AbstractEventLoop, asyncio.Queue[str]]] = {}
        self._next = 0
        self._queue_size = queue_size
        self.published = 0
        self.dropped_clients = 0
        self.latest: str | None = None

    def subscribe(self) -> tuple[int, asyncio.Queue[str]]:
        """Register the calling event loop's subscriber; returns ``(id, queue)``."""
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue[str] = asyncio.Queue(self._queue_size)
        with self._lock:
            sid = self._next
            self._next += 1
            self._subs[sid] = (loop, queue)
            latest = self.latest
        if latest is not None:
            queue.put_nowait(latest)
        return sid, queue

    def unsubscribe(self, sid: int) -> None:
        with self._lock:
            self._subs.pop(sid, None)

    @property
    def clients(self) -> int:
        with self._lock:
            return len(self._subs)

    def publish(self, message: str) -> None:
        """Queue ``message`` for every subscriber (dropping its oldest if full)."""
        with self._lock:
            self.latest = message
            self.published += 1
            subs = list(self._subs.items())
        for sid, (loop, queue) in subs:
            try:
                loop.call_soon_threadsafe(_put_latest, queue, message)
            except RuntimeError:  # the client's loop is closed: it vanished
                self.unsubscribe(sid)
                self.dropped_clients += 1


def _put_latest(queue: asyncio.Queue[str], message: str) -> None:
    while queue.full():
        queue.get_nowait()
    queue.put_nowait(message)
