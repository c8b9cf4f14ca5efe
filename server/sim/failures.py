"""How often steps fail: counts per status and per fallback, over the last minute and since a start.

A live loop adds every step of its main robot to a :class:`FailureTally` (O(1) per step: one
bucket per wall-clock second, ``WINDOW_S`` of them); :meth:`FailureTally.report` sums them
into a :class:`FailureReport` — the last minute, since the server started (every preset and
reset), since the session started (the preset or experiment loaded; resets included) — with
the last few failures and their messages. The report is plain frozen data, so that the
telemetry batch and ``GET /api/health`` carry it as it is, without asking the loop.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from taskstack.server.sim.telemetry import StepRecord

WINDOW_S = 60  # [s] of wall time the recent counts cover
RECENT_FAILURES = 8  # failures kept with their message
MESSAGE_CHARS = 240  # a failure's message is cut to this many characters


@dataclass(frozen=True)
class FailureCounts:
    """Steps counted over a span, and the failed ones among them."""

    steps: int  # every step (solved or failed)
    failed: int  # steps whose solve gave no answer (the safe stop acted)
    by_status: dict[str, int] = field(default_factory=dict)  # failed steps per solve status
    by_fallback: dict[str, int] = field(default_factory=dict)  # every step per command applied


@dataclass(frozen=True)
class FailureNote:
    """One failed step."""

    step: int
    t: float  # [s] simulated, at the start of the step
    wall_time: float  # [s] Unix time of the step
    status: str
    fallback: str  # hard_level or brake
    message: str  # the step's ``failure`` text (cut to MESSAGE_CHARS)


@dataclass(frozen=True)
class FailureReport:
    """The failure accounting of the main robot (see the module docstring)."""

    window_s: float  # [s] what ``last_minute`` covers
    last_minute: FailureCounts
    since_server_start: FailureCounts
    since_session_start: FailureCounts
    server_started: float  # [s] Unix time the loop started
    session_started: float  # [s] Unix time the session (preset, experiment) was loaded
    recent: tuple[FailureNote, ...] = ()  # the session's last failures, oldest first


class _Counts:
    """Mutable counts (one span or one second)."""

    __slots__ = ("by_fallback", "by_status", "failed", "steps")

    def __init__(self) -> None:
        self.steps = 0
        self.failed = 0
        self.by_status: dict[str, int] = {}
        self.by_fallback: dict[str, int] = {}

    def add(self, ok: bool, status: str, fallback: str) -> None:
        self.steps += 1
        self.by_fallback[fallback] = self.by_fallback.get(fallback, 0) + 1
        if not ok:
            self.failed += 1
            self.by_status[status] = self.by_status.get(status, 0) + 1

    def merge(self, other: _Counts) -> None:
        self.steps += other.steps
        self.failed += other.failed
        for mine, theirs in ((self.by_status, other.by_status),
                             (self.by_fallback, other.by_fallback)):  # fmt: skip
            for k, n in theirs.items():
                mine[k] = mine.get(k, 0) + n

    def frozen(self) -> FailureCounts:
        return FailureCounts(self.steps, self.failed, dict(sorted(self.by_status.items())),
                             dict(sorted(self.by_fallback.items())))  # fmt: skip


class FailureTally:
    """Counts every step it is given (see the module docstring).

    Args:
        window_s: span of the recent counts [s] (whole seconds).
        clock: monotonic seconds (tests pass their own).
        wall_clock: Unix seconds, for the notes and start times.
    """

    def __init__(
        self,
        window_s: int = WINDOW_S,
        *,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
    ) -> None:
        self.window_s = int(window_s)
        self._clock, self._wall = clock, wall_clock
        self._seconds: deque[tuple[int, _Counts]] = deque()
        self._server = _Counts()
        self._session = _Counts()
        self._recent: deque[FailureNote] = deque(maxlen=RECENT_FAILURES)
        self.server_started = self.session_started = wall_clock()

    def new_session(self) -> None:
        """Another session is in force: its counts and notes start from zero."""
        self._session = _Counts()
        self._recent.clear()
        self.session_started = self._wall()

    def add(self, rec: StepRecord) -> None:
        """Count the step ``rec``."""
        second = int(self._clock())
        if not self._seconds or self._seconds[-1][0] != second:
            self._seconds.append((second, _Counts()))
            self._drop_old(second)
        for counts in (self._seconds[-1][1], self._server, self._session):
            counts.add(rec.ok, rec.status, rec.fallback)
        if not rec.ok:
            text = rec.failure or rec.status
            self._recent.append(FailureNote(rec.step, rec.t, self._wall(), rec.status,
                                            rec.fallback, text[:MESSAGE_CHARS]))  # fmt: skip

    def _drop_old(self, now: int) -> None:
        while self._seconds and self._seconds[0][0] <= now - self.window_s:
            self._seconds.popleft()

    def report(self) -> FailureReport:
        """The counts now (the last minute summed from its seconds: ≤ ``window_s`` merges)."""
        self._drop_old(int(self._clock()))
        recent = _Counts()
        for _, counts in self._seconds:
            recent.merge(counts)
        return FailureReport(
            window_s=float(self.window_s), last_minute=recent.frozen(),
            since_server_start=self._server.frozen(), since_session_start=self._session.frozen(),
            server_started=self.server_started, session_started=self.session_started,
            recent=tuple(self._recent),
        )  # fmt: skip


__all__ = ["FailureCounts", "FailureNote", "FailureReport", "FailureTally"]
