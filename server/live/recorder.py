"""Record the live run: every step record of the main robot, and each stack it ran.

:class:`LiveRecorder` reads what :class:`~taskstack.server.live.client.LiveClient` already
keeps (its long history, the stack in force) on a thread of its own, so recording adds no
command to the loop and nothing to its step. It starts from the experiment in force
(``GET /api/experiment``, the ghost's solver) and ends when stopped, at a reset or preset
switch (a new run: the steps would start again) or after ``max_steps`` steps. The result is a
:class:`~taskstack.server.sim.recording.Recording`.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any

from taskstack.server.live.client import HISTORY, LiveClient
from taskstack.server.sim.recording import Recording, from_records, record_from_json

MAX_RECORD_STEPS = 12_000  # 60 s at ts = 5 ms; a record's JSON is ~2 kB
STACK_POLL_S = 0.05  # [s] how often the stack in force is looked at (edits are rarer)
RECORDS_EVERY = 5  # stack polls per read of the new step records


@dataclass(frozen=True)
class RecorderStatus:
    """Whether a recording runs, how much it holds and why it ended."""

    recording: bool
    steps: int
    t_start: float | None  # [s] simulated time of the first recorded step
    t_end: float | None  # [s] of the last
    stacks: int  # stack versions seen
    ended: str | None  # None (running or never started), "stopped", "reset", "full"


class LiveRecorder:
    """One recording at a time of ``live`` (see the module docstring)."""

    def __init__(self, live: LiveClient, *, max_steps: int = MAX_RECORD_STEPS) -> None:
        self.live = live
        self.max_steps = max_steps
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._records: list[dict[str, Any]] = []
        self._stacks: list[dict[str, Any]] = []
        self._experiment: dict[str, Any] = {}
        self._ghost: dict[str, Any] | None = None
        self._joints: tuple[str, ...] = ()
        self._ts = 0.0
        self._epoch = 0
        self._last_step = -1
        self._wall = (0.0, 0.0)
        self._ended: str | None = None
        self._done: Recording | None = None

    def start(self) -> RecorderStatus:
        """Start a new recording (a running one is stopped and dropped first).

        Raises:
            LoopError: the experiment in force could not be read.
        """
        self.stop()
        experiment = self.live.experiment()
        status = self.live.status()
        ghost = self.live.ghost
        with self._lock:
            self._experiment = experiment
            self._ghost = None if ghost is None else ghost.to_json()
            self._joints, self._ts = tuple(status.joints), float(status.ts)
            self._epoch, self._last_step = status.epoch, status.step - 1
            self._records, self._stacks, self._ended, self._done = [], [], None, None
            self._wall = (time.perf_counter(), 0.0)
            self._note_stack(status.step)
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="taskstack-recorder",
                                            daemon=True)  # fmt: skip
            self._thread.start()
        return self.status()

    def stop(self) -> RecorderStatus:
        """End the recording (its last records read first); its status."""
        thread = self._thread
        if thread is not None:
            self._stop.set()
            thread.join(2.0)
            self._thread = None
            with self._lock:
                self._pull()
                self._end("stopped")
        return self.status()

    def status(self) -> RecorderStatus:
        with self._lock:
            recs = self._records
            return RecorderStatus(
                recording=self._thread is not None and self._ended is None, steps=len(recs),
                t_start=recs[0]["t"] if recs else None, t_end=recs[-1]["t"] if recs else None,
                stacks=len(self._stacks), ended=self._ended,
            )  # fmt: skip

    def recording(self) -> Recording | None:
        """The last ended recording (None: none yet, or one still running)."""
        with self._lock:
            return self._done

    # ----------------------------------------------------------------- thread
    def _run(self) -> None:
        tick = 0
        while not self._stop.wait(STACK_POLL_S):
            with self._lock:
                if self._ended is not None:
                    return
                tick += 1
                if self.live.status().epoch != self._epoch:
                    self._end("reset")  # what it read so far is the run up to the reset
                    return
                self._note_stack(self.live.status().step)
                if tick % RECORDS_EVERY == 0:
                    self._pull()
                    if len(self._records) >= self.max_steps:
                        self._end("full")
                        return

    def _note_stack(self, step: int) -> None:
        view = self.live.stack()
        if not self._stacks or self._stacks[-1]["version"] != view.version:
            doc = view.document.model_dump(mode="json", exclude_none=True)
            self._stacks.append({"version": view.version, "step": step, "document": doc})

    def _pull(self) -> None:
        """Append the step records made since the last read (under the lock)."""
        if self._ended is not None or self.live.status().epoch != self._epoch:
            return
        new = self.live.status().step - 1 - self._last_step
        if new <= 0:
            return
        recs, _ = self.live.telemetry(min(HISTORY, new + 64))
        for r in recs:
            if r["step"] > self._last_step and len(self._records) < self.max_steps:
                self._records.append(r)
                self._last_step = r["step"]

    def _end(self, why: str) -> None:
        if self._ended is not None:
            return
        self._ended = why
        self._wall = (self._wall[0], time.perf_counter())
        records = [record_from_json(r, f"records.{i}") for i, r in enumerate(self._records)]
        first: dict[int, int] = {}
        for r in records:
            first.setdefault(r.stack_version, r.step)
        for s in self._stacks:  # seen by polling: the step the records say it came in force
            s["step"] = first.get(s["version"], s["step"])
        solver = (self._stacks[0]["document"].get("solver") or {}) if self._stacks else {}
        self._done = from_records(
            records, experiment=self._experiment, ts=self._ts, joints=self._joints,
            method=str(solver.get("method", "")),
            regularization=str(solver.get("regularization", "")),
            wall_time_s=self._wall[1] - self._wall[0], stacks=self._stacks, ghost=self._ghost,
        )  # fmt: skip
