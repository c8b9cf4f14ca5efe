"""The API process's handle on the live loop: :class:`LiveClient`.

It starts the loop process (:func:`taskstack.server.live.loop.run_loop`), sends it commands
one at a time (each reply awaited no longer than a timeout) and reads its telemetry batches on
a thread of its own: the latest status, each robot's long history, the poses for the scene.
A publisher thread sends one WebSocket message every 1/30 s from that state whatever the loop
does (``loop_late``, ``late_s`` when no batch came for ``LATE_AFTER``): a stuck loop cannot
silence the telemetry, the REST reads or the scene.

Every status and batch carries the loop's ``epoch`` (grown at every reset and session
switch): a newer epoch empties the history, a batch of an older one is dropped, and of two
statuses the one the loop made last is kept (``serial``): what a reader sees never goes back.
Edits (:mod:`taskstack.stack.edits`) are applied here to the stack in force and sent as one
``Install`` with their base version (made again on a newer stack: :meth:`LiveClient.edit`).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import multiprocessing as mp
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import asdict, replace
from typing import Any

import numpy as np
from taskstack.hlp.settings import SolverSettings
from taskstack.server.jsonable import finite_json
from taskstack.server.live import protocol as p
from taskstack.server.live.hub import TelemetryHub
from taskstack.server.live.loop import STEP_CALL_BUDGET, TELEMETRY_RATE, LoopConfig, run_loop
from taskstack.server.sim.telemetry import StepRecord
from taskstack.stack import StackDocument

COMMAND_TIMEOUT = 2.0  # [s] a command the loop has not answered by then: "busy"
PRESET_TIMEOUT = 30.0  # [s] a preset switch loads models
START_TIMEOUT = 60.0  # [s] the loop process imports and loads its first preset
LATE_AFTER = 0.25  # [s] no batch for this long: the loop is late
HISTORY = 10_000  # step records kept per robot for GET /api/telemetry
EDIT_RETRIES = 3  # an edit is made again on a stack that changed meanwhile


class LoopError(Exception):
    """A command the loop refused or could not answer: ``kind`` (``invalid``,
    ``not_found``, ``conflict``, ``busy``, ``internal``), ``(field, message)`` pairs and
    an optional ``value`` (e.g. the conflicting hard rows)."""

    def __init__(self, kind: str, errors: list[tuple[str, str]], value: Any = None) -> None:
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.kind, self.errors, self.value = kind, errors, value


class LiveClient:
    """Start and drive the live loop (see the module docstring).

    Args:
        preset: preset to start with.
        paused: start paused.
        telemetry_rate: WebSocket messages per second.
        allow_stall: let tests inject a slow step (:meth:`stall`).
    """

    def __init__(
        self,
        preset: str,
        *,
        paused: bool = False,
        telemetry_rate: float = TELEMETRY_RATE,
        allow_stall: bool = False,
    ) -> None:
        self.hub = TelemetryHub()
        self.telemetry_rate = telemetry_rate
        self._config = LoopConfig(preset, paused, telemetry_rate, allow_stall)
        self._ids = itertools.count(1)
        self._cmd_lock = threading.Lock()
        self._edit_lock = threading.Lock()
        self._state_lock = threading.Lock()
        self._history: dict[str, deque[StepRecord]] = {}
        self._latest: dict[str, StepRecord] = {}
        self._qpos: dict[str, np.ndarray] = {}
        self._events: deque[str] = deque(maxlen=256)
        self._ghost: SolverSettings | None = None
        self._last_batch = 0.0  # perf_counter of the last batch
        self._epoch = 0  # the newest epoch seen (older batches are stale)
        self._stop = threading.Event()
        ctx = mp.get_context("spawn")  # threads live here: never fork this process
        self._cmd, child_cmd = ctx.Pipe()
        self._tel, child_tel = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=run_loop, args=(self._config, child_cmd, child_tel),
                                 name="taskstack-loop", daemon=True)  # fmt: skip
        self._proc.start()
        child_cmd.close()
        child_tel.close()
        try:
            if not self._cmd.poll(START_TIMEOUT):
                raise EOFError
            first: p.Reply = self._cmd.recv()
        except (EOFError, OSError):
            self.stop()
            raise LoopError("internal", [("", "the loop process did not start")]) from None
        if not first.ok:
            self.stop()
            raise LoopError(first.kind, list(first.errors))
        self._view: p.StackView = first.value
        self._status: p.SimStatus | None = None
        self._reader = threading.Thread(target=self._read, name="taskstack-telemetry",
                                        daemon=True)  # fmt: skip
        self._publisher = threading.Thread(target=self._publish, name="taskstack-ws",
                                           daemon=True)  # fmt: skip
        self._reader.start()
        self._publisher.start()
        self.status()  # the first status, fetched (no batch yet)

    # ----------------------------------------------------------------- commands
    def call(self, cmd_type: type[p.Command], *, timeout: float = COMMAND_TIMEOUT,
             **fields: Any) -> Any:  # fmt: skip
        """Send one command, wait for its reply; its value.

        Raises:
            LoopError: refused by the loop, or ``busy`` when it did not answer in time.
        """
        if not self._cmd_lock.acquire(timeout=timeout):
            raise LoopError("busy", [("", f"the simulation is busy (no answer in {timeout:g} s)")])
        try:
            cmd = cmd_type(next(self._ids), **fields)
            try:
                self._cmd.send(cmd)
            except (BrokenPipeError, OSError):
                raise LoopError("internal", [("", "the simulation process has stopped")]) from None
            end = time.perf_counter() + timeout
            while True:
                left = end - time.perf_counter()
                if left <= 0 or not self._cmd.poll(left):
                    raise LoopError("busy", [("", f"the simulation did not answer in "
                                                  f"{timeout:g} s; try again")])  # fmt: skip
                reply: p.Reply = self._cmd.recv()
                if reply.id == cmd.id:
                    break  # an older reply (a command that timed out) is dropped
        except EOFError:
            raise LoopError("internal", [("", "the simulation process has stopped")]) from None
        finally:
            self._cmd_lock.release()
        if not reply.ok:
            raise LoopError(reply.kind, list(reply.errors), reply.value)
        if isinstance(reply.value, p.SimStatus):
            with self._state_lock:
                self._take_status(reply.value)
        return reply.value

    def _take_status(self, status: p.SimStatus) -> None:
        """Keep ``status`` if it is newer; a newer epoch empties the history (under the
        state lock)."""
        if status.epoch > self._epoch:
            self._epoch = status.epoch
            for hist in self._history.values():
                hist.clear()
            self._latest.clear()
        if self._status is None or status.serial > self._status.serial:
            self._status = status

    def edit(self, change: Callable[[StackDocument], StackDocument]) -> p.StackView:
        """Install ``change(stack in force)``; the new view (its version is in force).

        ``change`` is a pure edit (:mod:`taskstack.stack.edits`): it raises ``EditError`` for an
        invalid edit, which propagates unchanged.
        """
        with self._edit_lock:
            for attempt in range(EDIT_RETRIES):
                view = self.stack()
                document = change(view.document)
                try:
                    new = self.call(p.Install, document=document, base_version=view.version)
                except LoopError as err:
                    if err.kind == "conflict" and attempt + 1 < EDIT_RETRIES:
                        self._set_view(err.value)
                        continue
                    raise
                self._set_view(new)
                return new
        raise AssertionError("unreachable")  # pragma: no cover

    def put_stack(self, document: StackDocument) -> p.StackView:
        """Replace the whole stack."""
        return self.edit(lambda _doc: document)

    def _set_view(self, view: p.StackView | None) -> None:
        if view is not None:
            with self._state_lock:
                if view.version >= self._view.version:
                    self._view = view

    def pause(self) -> p.SimStatus:
        return self.call(p.Pause)

    def resume(self) -> p.SimStatus:
        return self.call(p.Resume)

    def step(self, n: int = 1) -> p.SimStatus:
        return self.call(p.Step, n=n, timeout=COMMAND_TIMEOUT + STEP_CALL_BUDGET)

    def set_speed(self, factor: float) -> p.SimStatus:
        """Run at ``factor`` × real time (0: as fast as possible)."""
        return self.call(p.SetSpeed, factor=factor)

    def reset(self) -> p.SimStatus:
        """Back to the start state (the reply's epoch empties the history); the stack in
        force is read again (a reset to the preset's stack is a new version)."""
        status = self.call(p.Reset)
        self._set_view(self.call(p.GetStack))
        return status

    def load_preset(self, name: str) -> p.SimStatus:
        return self._new_session(self.call(p.LoadPreset, name=name, timeout=PRESET_TIMEOUT))

    def experiment(self) -> dict[str, Any]:
        """The whole experiment (scene, start state, stack, timeline) as a preset document."""
        return self.call(p.GetExperiment)

    def load_experiment(self, preset: dict[str, Any]) -> p.SimStatus:
        """Replace the session by one of an exported experiment."""
        return self._new_session(self.call(p.LoadExperiment, preset=preset, timeout=PRESET_TIMEOUT))

    def _new_session(self, status: p.SimStatus) -> p.SimStatus:
        """After the loop replaced its session: its stack, and no ghost (the reply's epoch
        emptied the history)."""
        self._set_view(self.call(p.GetStack))
        with self._state_lock:
            self._ghost = None
        return status

    def set_ghost(self, settings: SolverSettings | None) -> p.SimStatus:
        status = self.call(p.SetGhost, settings=settings, timeout=PRESET_TIMEOUT)
        with self._state_lock:
            self._ghost = settings
            if settings is None:
                self._history.pop(p.GHOST, None)
                self._latest.pop(p.GHOST, None)
                self._qpos.pop(p.GHOST, None)
        return status

    def sync_ghost(self) -> p.SimStatus:
        return self.call(p.SyncGhost)

    def lp(self, robot: str = p.MAIN) -> dict[str, Any] | None:
        """The LP of ``robot``'s last step (see ``Session.lp_pattern``)."""
        return self.call(p.GetLP, robot=robot)

    def stall(self, seconds: float) -> p.SimStatus:
        """Test hook: the loop's next step takes ``seconds`` longer."""
        return self.call(p.Stall, seconds=seconds)

    def set_solve_budget(self, fraction: float | None) -> p.SimStatus:
        """Test hook: each step's solve may take ``fraction`` × Ts (tiny: every step fails)."""
        return self.call(p.SolveBudget, fraction=fraction)

    # ----------------------------------------------------------------- state (never waits)
    def stack(self) -> p.StackView:
        """The stack in force, as last reported by the loop."""
        with self._state_lock:
            return self._view

    def status(self) -> p.SimStatus:
        """The loop's status: from the last batch (or asked for, before the first one)."""
        with self._state_lock:
            status = self._status
        if status is None:
            status = self.call(p.GetStatus)
        return status if self.running else replace(status, running=False)

    @property
    def running(self) -> bool:
        return self._proc.is_alive()

    @property
    def late_s(self) -> float:
        """How long no telemetry came from the loop [s] (0 while it is on time)."""
        if self._last_batch == 0.0:
            return 0.0
        late = time.perf_counter() - self._last_batch
        return late if late > LATE_AFTER else 0.0

    @property
    def ghost(self) -> SolverSettings | None:
        with self._state_lock:
            return self._ghost

    def latest(self, robot: str = p.MAIN) -> StepRecord | None:
        with self._state_lock:
            return self._latest.get(robot)

    def qpos(self, robot: str = p.MAIN) -> np.ndarray | None:
        """MuJoCo ``qpos`` of ``robot`` at its last step (a copy)."""
        with self._state_lock:
            q = self._qpos.get(robot)
            return None if q is None else q.copy()

    def telemetry(self, last: int, robot: str = p.MAIN) -> tuple[list[dict[str, Any]], int]:
        """The last ``last`` records of ``robot`` as JSON dicts (the latest one measured), and
        how many steps that robot has made."""
        with self._state_lock:
            hist = self._history.get(robot, deque())
            recs = list(hist)[-last:]
            latest = self._latest.get(robot)
            total = self._status.step if self._status is not None else 0
        if recs and latest is not None and recs[-1].step == latest.step:
            recs[-1] = latest
        return [finite_json(r.to_json()) for r in recs], total

    # ----------------------------------------------------------------- threads
    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                batch: p.TelemetryBatch = self._tel.recv()
            except (EOFError, OSError):
                return
            with self._state_lock:
                self._last_batch = time.perf_counter()
                if batch.status.epoch < self._epoch:  # sent before a reset or switch
                    continue
                self._take_status(batch.status)
                for robot, recs in batch.records.items():
                    hist = self._history.setdefault(robot, deque(maxlen=HISTORY))
                    hist.extend(recs)
                for robot in list(self._history):
                    if robot not in batch.records:
                        del self._history[robot]
                self._latest = dict(batch.latest)
                self._qpos = batch.qpos
                self._events.extend(batch.events)
                self._ghost = batch.ghost
                if batch.stack is not None and batch.stack.version >= self._view.version:
                    self._view = batch.stack

    def _publish(self) -> None:
        period = 1.0 / self.telemetry_rate
        next_t = time.perf_counter()
        while not self._stop.is_set():
            with contextlib.suppress(Exception):  # a message that fails is skipped, not fatal
                self.hub.publish(json.dumps(self.message(), allow_nan=False))
            next_t += period
            now = time.perf_counter()
            if next_t < now:
                next_t = now + period
            self._stop.wait(next_t - now)

    def message(self) -> dict[str, Any]:
        """The WebSocket message: status, events since the last message, the latest step of
        the main robot (and of the ghost, under ``ghost``)."""
        with self._state_lock:
            status = self._status
            events = list(self._events)
            self._events.clear()
            latest = dict(self._latest)
            ghost = self._ghost
        late = self.late_s
        msg: dict[str, Any] = {"type": "telemetry", "events": events,
                               "loop_late": late > 0.0 or not self.running, "late_s": late,
                               "running": self.running}  # fmt: skip
        if status is not None:
            msg.update(preset=status.preset, version=status.version,
                       generation=status.generation, paused=status.paused, step=status.step,
                       t=status.t, ts=status.ts, failures=status.failures, segment=status.segment,
                       realtime_factor=None if late else status.realtime_factor,
                       joints_actuated_optimum=status.joints_actuated_optimum,
                       speed=status.speed, step_gap_s=status.step_gap_s,
                       joints=list(status.joints), epoch=status.epoch,
                       applied={k: asdict(v) for k, v in status.applied.items()},
                       failure_counts=_failure_counts(status),
                       phase=None if status.phase is None else asdict(status.phase))  # fmt: skip
        main = latest.get(p.MAIN)
        if main is not None:
            msg.update(_record_message(main))
        g = latest.get(p.GHOST)
        if g is not None and ghost is not None:
            msg["ghost"] = {**_record_message(g), **ghost.to_json()}
        return finite_json(msg)

    # ----------------------------------------------------------------- lifecycle
    def stop(self, timeout: float = 1.0) -> None:
        """Stop the loop process (asked, then terminated, then killed) and the threads."""
        self._stop.set()
        if self._proc.is_alive():
            with contextlib.suppress(LoopError, OSError, ValueError):
                if self._cmd_lock.acquire(timeout=0.1):
                    try:
                        self._cmd.send(p.Stop(0))
                    finally:
                        self._cmd_lock.release()
            self._proc.join(timeout)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(0.5)
        if self._proc.is_alive():
            self._proc.kill()
            self._proc.join(0.5)
        for conn in (self._cmd, self._tel):
            conn.close()


def _record_message(rec: StepRecord) -> dict[str, Any]:
    return {
        "step": rec.step, "t": rec.t, "levels": list(rec.level_names),
        "violations": list(rec.violations), "joints_actuated": rec.joints_actuated,
        "status": rec.status, "ok": rec.ok, "solver_time_s": rec.solver_time_s,
        "solve_wall_time_s": rec.solve_wall_time_s, "solves": rec.solves,
        "verification": rec.verification, "control_time_s": rec.control_time_s,
        "step_time_s": rec.step_time_s, "progress": dict(rec.progress),
        "progress_rate": dict(rec.progress_rate), "distances": dict(rec.distances),
        "hard_violation": rec.hard_violation, "q": rec.q.tolist(),
        "joint_limit_violation": rec.joint_limit_violation,
        "qdot_cmd": rec.qdot_cmd.tolist(), "qdot_meas": rec.qdot_meas.tolist(),
        "segment": rec.segment, "fallback": rec.fallback,
        "hard_satisfiable": rec.hard_satisfiable, "conflict": [dict(c) for c in rec.conflict],
        "stack_version": rec.stack_version,
    }  # fmt: skip


def _failure_counts(status: p.SimStatus) -> dict[str, Any] | None:
    """The status's failure accounting as JSON (None before the loop counts)."""
    report = status.failure_counts
    return None if report is None else asdict(report)
