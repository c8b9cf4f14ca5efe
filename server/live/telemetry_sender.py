"""Telemetry batches sent on a thread of their own, so that a busy reader never stalls a step.

A pipe holds ~64 KB; a batch of a fast-forwarded dual arm is ~50 KB. When the API process is
slow to read (its reader thread waiting for the GIL behind a request), a send from the control
loop's thread would block until the reader catches up — more than 100 ms between two steps.
:class:`TelemetrySender` keeps one batch in flight: :meth:`offer` hands it to the sender thread
and returns at once, and the loop builds the next batch only once that one is out, so no record
is dropped (the records wait in the sessions' buffers, as between two batches).
"""

from __future__ import annotations

import threading
from multiprocessing.connection import Connection
from typing import Any


class TelemetrySender:
    """Sends what :meth:`offer` is given over ``conn``, one object at a time, on a daemon
    thread. ``broken`` turns true when the other end is gone (then nothing is sent again)."""

    def __init__(self, conn: Connection) -> None:
        self._conn = conn
        self._pending: Any = None
        self._busy = False
        self._closed = False
        self.broken = False
        self._cv = threading.Condition()
        self._thread = threading.Thread(target=self._run, name="taskstack-telemetry-send",
                                        daemon=True)  # fmt: skip
        self._thread.start()

    @property
    def idle(self) -> bool:
        """Nothing in flight: the next :meth:`offer` is sent at once."""
        with self._cv:
            return not self._busy

    def offer(self, item: Any) -> None:
        """Send ``item`` (call only when :attr:`idle`; a second offer replaces the first)."""
        with self._cv:
            self._pending, self._busy = item, True
            self._cv.notify()

    def close(self, timeout: float = 0.5) -> None:
        """Stop the thread once the batch in flight is out (or after ``timeout`` [s])."""
        with self._cv:
            self._closed = True
            self._cv.notify()
        self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._busy and not self._closed:
                    self._cv.wait()
                if not self._busy:
                    return
                item = self._pending
                self._pending = None
            try:
                self._conn.send(item)
            except (BrokenPipeError, OSError, ValueError):
                self.broken = True
            with self._cv:
                self._busy = False
            if self.broken:
                return


__all__ = ["TelemetrySender"]
