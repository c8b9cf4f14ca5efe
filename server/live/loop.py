"""The live loop: the simulation and its solver in a process of their own.

:func:`run_loop` is the entry of that process. It owns the sessions (the main robot and, when
on, the ghost), steps them every ``ts`` in real time (no catch-up bursts after a stall),
answers one command at a time *between* two steps, and sends a telemetry batch about 30 times
a second (from a thread of its own: a slow reader never holds up a step). Nothing else runs
in this process, so a slow solve delays only the loop itself; and nothing the API process does
(requests, WebSocket clients, the 3D scene) can delay a step. Imports the solver defers are
made before the first step (:mod:`.warm`).

A stack is installed whole or not at all: compiled once per robot, checked at the current
state, solved once to prime the hot start, then put in force under a new version (a refusal
says why, field by field). Versions are the main session's count of stacks in force (segments
and resets included) and only grow; ``epoch`` grows at every reset and session switch, and no
record of an earlier epoch is sent after it.
"""

from __future__ import annotations

import contextlib
import signal
import time
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

import numpy as np
from pydantic import ValidationError
from taskstack.errors import error_fields
from taskstack.hlp.settings import SolverSettings
from taskstack.limits import MAX_STEPS_PER_CALL
from taskstack.presets import Preset, list_presets, load_preset
from taskstack.server.live import joints
from taskstack.server.live import protocol as p
from taskstack.server.live.telemetry_sender import TelemetrySender
from taskstack.server.live.warm import warm_up
from taskstack.server.sim.failures import FailureTally
from taskstack.server.sim.heap import settle_heap
from taskstack.server.sim.phase import phase_at
from taskstack.server.sim.session import (
    SOLVE_BUDGET,
    Session,
    SessionError,
    StackRefused,
)
from taskstack.server.sim.telemetry import AppliedTally

TELEMETRY_RATE = 30.0  # [Hz] batches to the API process (≥ 20 Hz with margin)
RT_WINDOW = 1.0  # [s] of wall time the real-time factor is measured over
CAPACITY = 512  # step records a session keeps (the API process keeps the long history)
STEP_CALL_BUDGET = 1.0  # [s] a Step command runs at most this long (then answers)
MIN_SPEED, MAX_SPEED = 0.05, 100.0  # × real time (0: as fast as possible)
SENDER_RETRY = 0.002  # [s] a batch still in flight: the next one is tried this much later


@dataclass(frozen=True)
class LoopConfig:
    """How the loop process starts."""

    preset: str
    paused: bool = False
    telemetry_rate: float = TELEMETRY_RATE
    allow_stall: bool = False  # accept the test hooks (``Stall``, ``SolveBudget``)


class Refused(Exception):
    """A command the loop cannot carry out: ``kind`` (``invalid``, ``not_found``,
    ``conflict``) and ``(field, message)`` pairs."""

    def __init__(self, kind: str, errors: list[tuple[str, str]], value: Any = None) -> None:
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.kind, self.errors, self.value = kind, errors, value


def _new_session(preset: str | Preset, first_version: int = 1) -> Session:
    """A live session of the preset named ``preset`` (or of that preset document), its first
    stack at version ``first_version``."""
    if isinstance(preset, str):
        if preset not in list_presets():
            msg = f"unknown preset {preset!r}; presets: {list_presets()}"
            raise Refused("not_found", [("name", msg)])
        preset = load_preset(preset)
    try:
        return Session(preset, capacity=CAPACITY, measure_every_step=False,
                       solve_budget=SOLVE_BUDGET, first_version=first_version)  # fmt: skip
    except SessionError as err:
        raise Refused("invalid", [("model", str(err))]) from None
    except StackRefused as err:
        raise Refused("invalid", [(f"stack.{f}", m) for f, m in err.errors]) from None


def experiment(session: Session) -> dict[str, Any]:
    """The whole experiment of ``session`` as a preset document (JSON-ready)."""
    preset = session.preset
    data = preset.model_dump(mode="json", exclude={"task_sets"}, exclude_none=True)
    if not session.following_timeline:  # edited: the stack in force, no timeline
        data["stack"] = session.document.model_dump(mode="json", exclude_none=True)
        data.pop("timeline", None)
    return data


class Loop:
    """The state of the loop process (see the module docstring)."""

    def __init__(self, config: LoopConfig) -> None:
        self.config = config
        self.paused = config.paused
        self.speed = 1.0  # × real time; 0: as fast as possible
        self.generation = 0
        self.epoch = 0  # resets and session switches
        self._serial = 0  # statuses made (the API process keeps the newest)
        self.events: deque[str] = deque(maxlen=64)
        self.ghost: SolverSettings | None = None
        self.sessions: dict[str, Session] = {}
        self._rt: deque[tuple[float, float]] = deque(maxlen=512)
        self._sent: dict[str, int] = {}
        self._sent_version = -1
        self._stall = 0.0
        self._last_step: float | None = None  # wall time of the last step (None: not running)
        self._gap = 0.0  # longest gap between two steps since the last batch [s]
        self.stopped = False
        self.applied = AppliedTally()  # every applied command, across sessions
        self.failures = FailureTally()  # the main robot's steps, across sessions
        self._install_session(_new_session(config.preset))

    # ----------------------------------------------------------------- sessions
    @property
    def main(self) -> Session:
        return self.sessions[p.MAIN]

    @property
    def version(self) -> int:
        """The stack version in force (the main session's)."""
        return self.main.version

    def _new_session(self, preset: str | Preset) -> Session:
        """A session of ``preset`` whose first version comes after the one in force."""
        return _new_session(preset, self.version + 1)

    def _install_session(self, session: Session) -> None:
        self._last_step = None  # the gap across a session switch is not a step gap
        self.sessions = {p.MAIN: session}
        self.ghost = None
        self.generation += 1
        self.epoch += 1
        self._sent = {}
        self._rt.clear()
        self.failures.new_session()

    def view(self) -> p.StackView:
        return p.StackView(self.version, self.main.document, self.main.following_timeline)

    def status(self) -> p.SimStatus:
        s = self.main
        self._serial += 1
        return p.SimStatus(
            preset=s.preset.name, model=s.preset.model, paused=self.paused, running=True,
            step=s.telemetry.total, t=s.t, ts=s.ts, version=self.version,
            generation=self.generation, failures=s.failures,
            realtime_factor=None if self.paused else self._realtime_factor(),
            segment=s.segment, joints_actuated_optimum=s.preset.joints_actuated_optimum,
            speed=self.speed, step_gap_s=self._gap, joints=tuple(s.robot.joint_names),
            applied=self.applied.figures(), epoch=self.epoch, serial=self._serial,
            failure_counts=self.failures.report(),
            phase=phase_at(s.preset, s.document, s.t, s.segment, s.following_timeline),
        )  # fmt: skip

    def _realtime_factor(self) -> float | None:
        if len(self._rt) < 2:
            return None
        (w0, t0), (w1, t1) = self._rt[0], self._rt[-1]
        return (t1 - t0) / (w1 - w0) if w1 > w0 else None

    # ----------------------------------------------------------------- stepping
    def step_all(self) -> None:
        if self._stall > 0.0:  # test hook: a step that holds the process busy
            end = time.perf_counter() + self._stall
            self._stall = 0.0
            while time.perf_counter() < end:
                pass
        main = self.main
        version = main.document
        for session in self.sessions.values():
            rec = session.step()
            self.applied.add(rec)
            if session is main:
                self.failures.add(rec)
                if rec.event:
                    self.events.append(f"t={rec.t:.3f}: {rec.event}")
        if main.document is not version:  # a timeline segment came into force
            ghost = self.sessions.get(p.GHOST)
            if ghost is not None:
                with contextlib.suppress(StackRefused):
                    self._ghost_install(ghost, ghost.compile(main.document))
        now = time.perf_counter()
        if self._last_step is not None:
            self._gap = max(self._gap, now - self._last_step)
        self._last_step = now
        self._rt.append((now, main.t))
        while len(self._rt) > 2 and now - self._rt[0][0] > RT_WINDOW:
            self._rt.popleft()

    def batch(self) -> p.TelemetryBatch:
        records, latest, qpos = {}, {}, {}
        for name, session in self.sessions.items():
            total = session.telemetry.total
            new = total - self._sent.get(name, 0)
            recs = session.telemetry.snapshot(min(new, session.telemetry.capacity)) if new else []
            self._sent[name] = total
            records[name] = recs
            last = session.telemetry.latest()
            if last is not None:
                latest[name] = session.measured(last)
            qpos[name] = np.array(session.mj_data.qpos, copy=True)
        events, self.events = list(self.events), deque(maxlen=64)
        status = self.status()
        self._gap = 0.0
        stack = None
        if self._sent_version != self.version:  # a new stack is in force: send it once
            stack, self._sent_version = self.view(), self.version
        return p.TelemetryBatch(time.time(), status, records, latest, qpos, events, self.ghost,
                                stack)  # fmt: skip

    # ----------------------------------------------------------------- commands
    def handle(self, cmd: p.Command) -> Any:
        """Carry out ``cmd``; its reply value (raises :class:`Refused`)."""
        if isinstance(cmd, p.Install):
            return self.install(cmd.document, cmd.base_version)
        if isinstance(cmd, p.GetStack):
            return self.view()
        if isinstance(cmd, p.GetLP):
            session = self.sessions.get(cmd.robot)
            if session is None:
                raise Refused("invalid", [("robot", f"no robot {cmd.robot!r} (the ghost is off)")])
            return session.lp_pattern()
        if isinstance(cmd, p.GetStatus):
            pass
        elif isinstance(cmd, p.Pause):
            self._last_step = None  # paused: no gap to measure
            self.paused = True
        elif isinstance(cmd, p.SetSpeed):
            if not (cmd.factor == 0.0 or MIN_SPEED <= cmd.factor <= MAX_SPEED):
                msg = f"0 (as fast as possible) or {MIN_SPEED} to {MAX_SPEED}, got {cmd.factor}"
                raise Refused("invalid", [("factor", msg)])
            self.speed = float(cmd.factor)
            self._rt.clear()
        elif isinstance(cmd, p.Resume):
            self.paused = False
            self._rt.clear()
            for session in self.sessions.values():  # caches went cold while paused
                session.prime()
        elif isinstance(cmd, p.Step):
            if not 1 <= cmd.n <= MAX_STEPS_PER_CALL:
                raise Refused("invalid", [("n", f"must be between 1 and {MAX_STEPS_PER_CALL}, "
                                                f"got {cmd.n}")])  # fmt: skip
            self.paused = True
            self._last_step = None
            end = time.perf_counter() + STEP_CALL_BUDGET
            for _ in range(cmd.n):
                self.step_all()
                if time.perf_counter() > end:  # slow steps: answer, do not block the API
                    break
        elif isinstance(cmd, p.Reset):
            keep = not self.main.following_timeline
            for session in self.sessions.values():
                session.reset(keep_stack=keep)
            ghost = self.sessions.get(p.GHOST)
            if ghost is not None:
                ghost.version = self.version
            self.events.append("reset")
            self.epoch += 1
            self._sent = {name: s.telemetry.total for name, s in self.sessions.items()}
            self._rt.clear()
        elif isinstance(cmd, p.LoadPreset):
            self._install_session(self._new_session(cmd.name))
            self.events.append(f"preset {cmd.name}")
        elif isinstance(cmd, p.GetExperiment):
            return experiment(self.main)
        elif isinstance(cmd, p.LoadExperiment):
            try:
                preset = Preset.model_validate(cmd.preset)
            except ValidationError as err:
                raise Refused("invalid", error_fields(err.errors())) from None
            self._install_session(self._new_session(preset))
            self.events.append(f"experiment {preset.name}")
        elif isinstance(cmd, p.SetGhost):
            self.set_ghost(cmd.settings)
        elif isinstance(cmd, p.SyncGhost):
            self.sync_ghost()
        elif isinstance(cmd, p.Stall):
            if not self.config.allow_stall:
                raise Refused("invalid", [("command", "the loop was not started for tests")])
            self._stall = float(cmd.seconds)
        elif isinstance(cmd, p.SolveBudget):
            if not self.config.allow_stall:
                raise Refused("invalid", [("command", "the loop was not started for tests")])
            for session in self.sessions.values():
                session.set_solve_budget(cmd.fraction)
        elif isinstance(cmd, joints.SetJoints):
            return self.set_joints(cmd.q)
        elif isinstance(cmd, p.Stop):
            self.stopped = True
        else:  # pragma: no cover - the protocol has no other command
            raise Refused("invalid", [("command", f"unknown command {type(cmd).__name__}")])
        return self.status()

    def install(self, document: Any, base_version: int) -> p.StackView:
        if base_version != self.version:
            msg = f"the stack changed: version {self.version}, not {base_version}"
            raise Refused("conflict", [("version", msg)], self.view())
        main = self.main
        try:
            plan = main.compile(document)
            main.check(plan)
            ghost = self.sessions.get(p.GHOST)
            ghost_plan = ghost.compile(document) if ghost is not None else None
        except StackRefused as err:
            conflict = [r.to_json() for r in err.conflict]
            raise Refused("invalid", err.errors, {"conflict": conflict}) from None
        main.install(plan)
        if ghost is not None and ghost_plan is not None:
            self._ghost_install(ghost, ghost_plan)
        self.events.append(f"stack v{self.version}")
        return self.view()

    def set_joints(self, q: tuple[float, ...] | None) -> joints.JointsView:
        """Put the paused main robot at ``q`` (None: read only); see :mod:`.joints`."""
        if q is not None:
            if not self.paused:
                raise Refused("conflict", [("", "the simulation is running: pause it first")])
            errors = joints.joint_errors(self.main, q)
            if errors:
                raise Refused("invalid", errors)
            joints.put_joints(self.main, q)
            self.events.append("joints set by hand")
        return joints.view(self.main, self.paused)

    def _ghost_install(self, ghost: Session, plan: Any) -> None:
        """Run the main robot's stack (compiled for the ghost) on the ghost, at its version."""
        ghost.install(plan)
        ghost.version = self.version

    def set_ghost(self, settings: SolverSettings | None) -> None:
        if settings is None:
            self.sessions.pop(p.GHOST, None)
            self.ghost = None
            return
        main = self.main
        ghost = self.sessions.get(p.GHOST)
        if ghost is None:
            ghost = Session(main.preset, solver=settings, capacity=CAPACITY,
                            measure_every_step=False, solve_budget=SOLVE_BUDGET)  # fmt: skip
            with contextlib.suppress(StackRefused):
                if not main.following_timeline:
                    self._ghost_install(ghost, ghost.compile(main.document))
            ghost.version = self.version
            self._sync(ghost)
            self.sessions[p.GHOST] = ghost
            self._sent.pop(p.GHOST, None)
        else:
            ghost.set_solver(settings)
        self.ghost = settings

    def sync_ghost(self) -> None:
        ghost = self.sessions.get(p.GHOST)
        if ghost is None:
            raise Refused("invalid", [("ghost", "the ghost is off")])
        self._sync(ghost)

    def _sync(self, ghost: Session) -> None:
        main = self.main
        q, _ = main.read_state()
        ghost.set_state(q, main.qdot_prev, main.progress, main.t)


def run_loop(config: LoopConfig, commands: Connection, telemetry: Connection) -> None:
    """Entry of the loop process: step in real time, answer commands, send telemetry."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the API process decides when to stop
    try:
        loop = Loop(config)
    except Exception as err:  # report why, then end
        commands.send(p.Reply(0, False, kind="invalid", errors=(("preset", str(err)),)))
        return
    warm_up()  # no deferred import between two steps (server/live/warm.py)
    settle_heap()  # start-up objects out of every later collection (server/sim/heap.py)
    commands.send(p.Reply(0, True, loop.view()))
    sender = TelemetrySender(telemetry)
    try:
        _run(loop, config, commands, sender)
    finally:
        sender.close()


def _run(loop: Loop, config: LoopConfig, commands: Connection, sender: TelemetrySender) -> None:
    """Step, answer and publish until stopped (or the API process is gone)."""
    period_pub = 1.0 / config.telemetry_rate
    now = time.perf_counter()
    next_step, next_pub = now, now
    while not loop.stopped:
        while commands.poll(0):
            try:
                cmd = commands.recv()
            except (EOFError, OSError):
                return
            commands.send(_answer(loop, cmd))
            if loop.stopped:
                return
        now = time.perf_counter()
        if loop.paused:
            next_step = now
        elif now >= next_step:
            loop.step_all()
            if loop.speed == 0.0:  # fast-forward: the next step at once
                next_step = time.perf_counter()
            else:
                next_step += loop.main.ts / loop.speed
                if next_step < now - 0.1:  # fell behind (a stall): no burst to catch up
                    next_step = now
        if sender.broken:
            return
        if now >= next_pub and not sender.idle:  # the last batch is not out: look again soon
            next_pub = now + SENDER_RETRY
        elif now >= next_pub:
            sender.offer(loop.batch())
            next_pub += period_pub
            if next_pub < now:
                next_pub = now + period_pub
        wait = (next_pub if loop.paused else min(next_pub, next_step)) - time.perf_counter()
        if wait > 0:
            commands.poll(wait)


def _answer(loop: Loop, cmd: p.Command) -> p.Reply:
    try:
        return p.Reply(cmd.id, True, loop.handle(cmd))
    except Refused as err:
        return p.Reply(cmd.id, False, err.value, err.kind, tuple(err.errors))
    except Exception as err:  # a bug: say so, keep stepping
        return p.Reply(cmd.id, False, None, "internal", (("", f"{type(err).__name__}: {err}"),))


__all__ = ["LoopConfig", "run_loop"]
