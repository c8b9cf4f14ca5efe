"""Visitor sessions: one child ``taskstack serve`` per browser, at most ``limit`` at once.

Each session is a child process of its own (its own live loop, API and Viser server, bound to
127.0.0.1 on free ports); the ports are read from the lines the child prints before ``ready``.
A session with no open WebSocket and no request for ``idle_s`` seconds is stopped by a reaper
thread (one nobody opened after ``UNCLAIMED_S``). A child is stopped by SIGTERM (it stops its
loop and its servers), then SIGKILL to its process group (whatever is left after a grace
period); on Linux a child also gets SIGTERM if the front dies, so that no process and no port
outlives the front.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

API_LINE = re.compile(r"^Taskstack API:\s+http://[^\s:]+:(\d+)")
VISER_LINE = re.compile(r"^Viser scene:\s+(?:http://[^\s:]+:(\d+)|off)")
LOG_LINES = 40  # what a failed start reports of the child's output
GRACE_S = 1.0  # [s] a child's time to stop on SIGTERM before SIGKILL
# [s] a session nobody opened (a ``GET /`` whose redirect was not followed: a crawler, a
# health check) is stopped after this, not after the whole idle timeout
UNCLAIMED_S = 30.0
PR_SET_PDEATHSIG = 1  # prctl(2)


class SessionsFull(Exception):
    """Every session is in use."""


@dataclass(eq=False)
class Session:
    """One visitor's child ``taskstack serve``."""

    id: str
    proc: subprocess.Popen[str]
    last_seen: float  # [s] monotonic: the last request or WebSocket close
    api_port: int | None = None
    viser_port: int | None = None
    open_sockets: int = 0  # proxied WebSockets open now (a visitor with the page open)
    claimed: bool = False  # a request reached it through the front
    ready: threading.Event = field(default_factory=threading.Event)
    failed: str | None = None  # why the child did not start
    log: deque[str] = field(default_factory=lambda: deque(maxlen=LOG_LINES))

    def alive(self) -> bool:
        """The child runs."""
        return self.proc.poll() is None

    def touch(self) -> None:
        """Note activity now (the idle timeout starts again)."""
        self.last_seen = time.monotonic()

    def idle_for(self, now: float) -> float:
        """Seconds without activity at ``now`` (0 while a WebSocket is open)."""
        return 0.0 if self.open_sockets > 0 else now - self.last_seen

    def idle_limit(self, idle_s: float) -> float:
        """[s] the idle time that stops it: ``idle_s``, shorter while nobody opened it."""
        return idle_s if self.claimed else min(idle_s, UNCLAIMED_S)


class SessionManager:
    """Start, find and stop the children of the sessions front.

    Args:
        command: the child's command line; it must print ``Taskstack API: http://host:port``,
            ``Viser scene: http://host:port`` (or ``off``) and then a line starting ``ready``.
        limit: sessions at once (:meth:`create` raises :class:`SessionsFull` beyond).
        idle_s: [s] a session without activity this long is stopped.
    """

    def __init__(self, command: Sequence[str], limit: int, idle_s: float) -> None:
        self.command = list(command)
        self.limit = limit
        self.idle_s = idle_s
        self._sessions: dict[str, Session] = {}
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self._reaper: threading.Thread | None = None

    # -- sessions ------------------------------------------------------------------------------

    def create(self) -> Session:
        """Start a new child (it gets ready in the background); call from the main thread (a
        child's parent-death signal is tied to the thread that started it)."""
        with self._lock:
            self._drop_dead()
            if self._closing.is_set() or len(self._sessions) >= self.limit:
                raise SessionsFull(f"all {self.limit} sessions are in use")
            proc = subprocess.Popen(
                self.command,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                bufsize=1,
                env={**os.environ, "PYTHONUNBUFFERED": "1"},
                start_new_session=True,  # its own process group: stopped with its loop process
                preexec_fn=_die_with_parent if sys.platform == "linux" else None,
            )
            session = Session(id=secrets.token_urlsafe(12), proc=proc, last_seen=time.monotonic())
            self._sessions[session.id] = session
        threading.Thread(target=self._read, args=(session,), daemon=True,
                         name=f"session-{session.id}").start()  # fmt: skip
        return session

    def get(self, session_id: str | None) -> Session | None:
        """The running session ``session_id``, or None."""
        with self._lock:
            session = self._sessions.get(session_id or "")
        return session if session is not None and session.alive() else None

    def active(self) -> int:
        """Sessions running or starting."""
        with self._lock:
            self._drop_dead()
            return len(self._sessions)

    def ids(self) -> list[str]:
        """The sessions' ids."""
        with self._lock:
            return list(self._sessions)

    # -- stopping ------------------------------------------------------------------------------

    def reap_idle(self, now: float | None = None) -> list[str]:
        """Stop every session idle for ``idle_s`` or more; returns their ids."""
        now = time.monotonic() if now is None else now
        with self._lock:
            self._drop_dead()
            idle = [s for s in self._sessions.values()
                    if s.idle_for(now) >= s.idle_limit(self.idle_s)]  # fmt: skip
            for s in idle:
                del self._sessions[s.id]
        for s in idle:
            threading.Thread(target=_stop_group, args=([s.proc],), daemon=True).start()
        return [s.id for s in idle]

    def start_reaper(self) -> None:
        """Check for idle sessions in a thread until :meth:`stop_all`."""
        period = min(1.0, self.idle_s / 4)

        def run() -> None:
            while not self._closing.wait(period):
                self.reap_idle()

        self._reaper = threading.Thread(target=run, daemon=True, name="session-reaper")
        self._reaper.start()

    def stop(self, session_id: str) -> None:
        """Stop one session (waits for its child)."""
        with self._lock:
            session = self._sessions.pop(session_id, None)
        if session is not None:
            _stop_group([session.proc])

    def terminate_all(self) -> None:
        """Ask every child to stop (SIGTERM) without waiting; no new session after. The front
        calls it on its stop signal, so that the children stop while it closes connections."""
        self._closing.set()
        with self._lock:
            procs = [s.proc for s in self._sessions.values()]
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                proc.terminate()

    def stop_all(self, grace_s: float = GRACE_S) -> None:
        """Stop every child: SIGTERM, then SIGKILL after ``grace_s``; no new session after."""
        self._closing.set()
        with self._lock:
            procs = [s.proc for s in self._sessions.values()]
            self._sessions.clear()
        _stop_group(procs, grace_s)

    # -- internals -----------------------------------------------------------------------------

    def _drop_dead(self) -> None:
        for sid in [sid for sid, s in self._sessions.items() if not s.alive()]:
            del self._sessions[sid]

    @staticmethod
    def _read(session: Session) -> None:
        """The child's output: its ports, ``ready``, then drained (a full pipe would block it)."""
        assert session.proc.stdout is not None
        for line in session.proc.stdout:
            session.log.append(line.rstrip())
            if session.ready.is_set():
                continue
            if m := API_LINE.match(line):
                session.api_port = int(m.group(1))
            elif m := VISER_LINE.match(line):
                session.viser_port = int(m.group(1)) if m.group(1) else None
            elif line.startswith("ready") and session.api_port is not None:
                session.touch()  # the idle time counts from here, not from the spawn
                session.ready.set()
        if not session.ready.is_set():
            code = session.proc.wait()
            session.failed = f"the session's server exited ({code}): " + " | ".join(session.log)


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the front's process ends (Linux)."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _signal_group(proc: subprocess.Popen[str], sig: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, sig)


def _stop_group(procs: list[subprocess.Popen[str]], grace_s: float = GRACE_S) -> None:
    """SIGTERM each child (it stops its loop process and servers), wait up to ``grace_s`` for
    all, then SIGKILL each child's process group: whatever is left of it."""
    for proc in procs:
        with contextlib.suppress(ProcessLookupError):
            proc.terminate()
    deadline = time.monotonic() + grace_s
    for proc in procs:
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=max(0.0, deadline - time.monotonic()))
    for proc in procs:
        _signal_group(proc, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=1.0)
