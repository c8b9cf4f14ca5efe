"""The live session: one simulation running in real time, edited by many clients at once.

:class:`LiveSession` owns a :class:`server.sim.session.Session` and steps it every ``Ts`` in a
background thread (real time, no catch-up bursts after a stall). Every edit — stack, solver
settings, preset switch, reset — holds one edit lock (edits run one at a time), is validated
completely *before* anything is changed (names against the robot, compilation, Ts against the
MuJoCo timestep, feasibility of the hard level at the current state) and is then applied whole;
a rejected change raises :class:`LiveError` and leaves the stack in force untouched. The
validation runs on a robot model of its own; the simulation lock is only taken to read the
state and to apply the change between two steps, so that editors do not starve the loop. Every
accepted stack change increments :attr:`LiveSession.version`.

The editable stack is a :class:`~tasks.stack.StackDocument` plus a set of *disabled* task names
(the document format has no ``enabled`` flag): the session runs the document with the disabled
tasks left out.

Telemetry: the loop publishes a compact, JSON-encoded message at ``telemetry_rate`` Hz (the
latest step plus the events since the previous message) to a :class:`TelemetryHub`; each
WebSocket client holds a small queue of its own (a slow client loses old messages, a vanished
one is dropped on the next publish).
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import ValidationError

from server.sim.session import SOLVE_BUDGET, Session, SessionError
from server.sim.telemetry import StepRecord
from tasks.hlp.problem import HierarchicalProblem
from tasks.hlp.rows import Block
from tasks.hlp.solver import Solver
from tasks.presets import Preset, list_presets, load_preset
from tasks.robot import models
from tasks.stack import StackDocument, StackState, compile_stack

DEFAULT_PRESET = "dual_arm_assembly"
TELEMETRY_RATE = 30.0  # [Hz] WebSocket messages (≥ 20 Hz with margin)
MAX_LEVELS = 64
MAX_TASKS = 256
MAX_STEPS_PER_CALL = 1000
MAX_TS = 1.0  # [s] longest control period
MAX_ROW_MAGNITUDE = 1e9  # rows beyond this are a typo, not a task (HiGHS: ≥ 1e20 = ∞)
PROTECTED_TASK_FIELDS = ("name", "type")


class LiveError(Exception):
    """A rejected request; ``errors`` are ``(field, message)`` pairs, ``status`` the HTTP code."""

    def __init__(self, status: int, errors: list[tuple[str, str]]) -> None:
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.status = status
        self.errors = errors


def invalid(field: str, message: str) -> LiveError:
    """A 422 naming ``field``."""
    return LiveError(422, [(field, message)])


def not_found(field: str, message: str) -> LiveError:
    """A 404 naming ``field``."""
    return LiveError(404, [(field, message)])


def validation_errors(err: ValidationError, prefix: str = "") -> list[tuple[str, str]]:
    """``(field, message)`` pairs of a pydantic error (model-level messages carry the field)."""
    out = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"])
        msg = str(e["msg"]).removeprefix("Value error, ")
        if not loc and ": " in msg and " " not in msg.split(": ", 1)[0]:
            loc, msg = msg.split(": ", 1)
        out.append((".".join(p for p in (prefix, loc) if p) or "body", msg))
    return out


def finite_json(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_json(v) for v in value]
    return value


@dataclass(frozen=True)
class StackView:
    """The editable stack: the whole document, the disabled tasks and the version."""

    version: int
    document: StackDocument
    disabled: tuple[str, ...]


@dataclass(frozen=True)
class SimStatus:
    """Where the live simulation is."""

    preset: str
    model: str
    paused: bool
    running: bool
    step: int
    t: float  # [s] simulated
    Ts: float  # [s]
    version: int
    generation: int  # increments when the session is replaced (preset switch)
    failures: int
    realtime_factor: float | None  # simulated / wall time over the last second


class TelemetryHub:
    """Thread-safe fan-out of encoded messages to asyncio subscribers (WebSocket clients)."""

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


class LiveSession:
    """The real-time session of ``taskstack serve`` (see the module docstring).

    Args:
        preset: preset to start with.
        telemetry_rate: WebSocket message rate [Hz].
        autostart: start the background loop now (else call :meth:`start`).
        paused: start paused.
    """

    def __init__(
        self,
        preset: str = DEFAULT_PRESET,
        *,
        telemetry_rate: float = TELEMETRY_RATE,
        autostart: bool = True,
        paused: bool = False,
    ) -> None:
        self._lock = threading.RLock()  # the simulation: steps, swaps, state reads (short)
        self._edit_lock = threading.RLock()  # edits, one at a time (validation runs here)
        self.hub = TelemetryHub()
        self.telemetry_rate = telemetry_rate
        self._paused = paused
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None
        self._version = 0
        self._generation = 0
        self._events: deque[str] = deque(maxlen=64)
        self._steps_since_pub = 0
        self._rt: deque[tuple[float, float]] = deque(maxlen=256)  # (wall, sim t)
        self._install(self._new_session(preset))
        if autostart:
            self.start()

    # ----------------------------------------------------------------- lifecycle
    def _new_session(self, name: str) -> tuple[Preset, Session, Any]:
        if name not in list_presets():
            raise not_found("body.name", f"unknown preset {name!r}; presets: {list_presets()}")
        preset = load_preset(name)
        try:
            session = Session(preset, measure_every_step=False, solve_budget=SOLVE_BUDGET)
        except SessionError as err:
            raise invalid("body.name", str(err)) from None
        return preset, session, preset.make_robot()

    def _install(self, parts: tuple[Preset, Session, Any]) -> None:
        with self._lock:
            self._preset, self._session, self._checker = parts
            self._doc: StackDocument = self._session.compiled.document
            self._disabled: frozenset[str] = frozenset()
            self._custom = False  # True once the stack was edited (timeline left)
            self._version += 1
            self._generation += 1
            self._rt.clear()

    def start(self) -> None:
        """Start the real-time loop thread (idempotent)."""
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="taskstack-live", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the loop thread and wait for it."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
        self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _loop(self) -> None:
        now = time.perf_counter()
        next_step, next_pub = now, now
        period_pub = 1.0 / self.telemetry_rate
        while not self._stop.is_set():
            now = time.perf_counter()
            if self._paused:
                next_step = now
            elif now >= next_step:
                with self._lock:
                    if not self._paused:
                        self._step_once()
                    Ts = self._session.Ts
                next_step += Ts
                if next_step < now - 0.1:  # fell behind (a stall): no burst to catch up
                    next_step = now
            if now >= next_pub:
                self._publish()
                next_pub += period_pub
                if next_pub < now:
                    next_pub = now + period_pub
            deadline = next_pub if self._paused else min(next_pub, next_step)
            wait = deadline - time.perf_counter()
            if wait > 0:
                self._wake.wait(wait)
                self._wake.clear()

    def _step_once(self) -> StepRecord:
        rec = self._session.step()
        self._steps_since_pub += 1
        if rec.event:
            self._events.append(f"t={rec.t:.3f}: {rec.event}")
        self._rt.append((time.perf_counter(), rec.t))
        return rec

    # ----------------------------------------------------------------- telemetry
    def _realtime_factor(self) -> float | None:
        if len(self._rt) < 2:
            return None
        (w0, t0), (w1, t1) = self._rt[0], self._rt[-1]
        return (t1 - t0) / (w1 - w0) if w1 > w0 else None

    def message(self) -> dict[str, Any]:
        """The downsampled telemetry message (latest step + events since the last message)."""
        with self._lock:
            rec = self._session.telemetry.latest()
            if rec is not None:
                rec = self._session.measured(rec)
            events, self._events = list(self._events), deque(maxlen=64)
            steps, self._steps_since_pub = self._steps_since_pub, 0
            status = self.status()
        msg: dict[str, Any] = {
            "type": "telemetry",
            "preset": status.preset,
            "version": status.version,
            "generation": status.generation,
            "paused": status.paused,
            "steps_since_last": steps,
            "failures": status.failures,
            "realtime_factor": status.realtime_factor,
            "events": events,
            "step": status.step,
            "t": status.t,
        }
        if rec is not None:
            msg.update(
                step=rec.step,
                t=rec.t,
                levels=list(rec.level_names),
                violations=list(rec.violations),
                joints_actuated=rec.joints_actuated,
                status=rec.status,
                ok=rec.ok,
                solver_time_s=rec.solver_time_s,
                solves=rec.solves,
                verification=rec.verification,
                joints_actuated_optimum=self._session.preset.joints_actuated_optimum,
                control_time_s=rec.control_time_s,
                step_time_s=rec.step_time_s,
                progress=dict(rec.progress),
                progress_rate=dict(rec.progress_rate),
                distances=dict(rec.distances),
                hard_violation=rec.hard_violation,
                q=[float(v) for v in rec.q],
                qdot_cmd=[float(v) for v in rec.qdot_cmd],
                qdot_meas=[float(v) for v in rec.qdot_meas],
            )
        return finite_json(msg)

    def _publish(self) -> None:
        self.hub.publish(json.dumps(self.message(), allow_nan=False))

    def telemetry(self, last: int) -> list[dict[str, Any]]:
        """The last ``last`` step records (oldest first) as JSON dicts; the derived figures
        (``measured``) are computed for the latest one."""
        with self._lock:
            recs = self._session.telemetry.snapshot(last)
            if recs:
                recs[-1] = self._session.measured(recs[-1])
        return [finite_json(r.to_json()) for r in recs]

    @property
    def telemetry_capacity(self) -> int:
        return self._session.telemetry.capacity

    # ----------------------------------------------------------------- state
    @property
    def version(self) -> int:
        return self._version

    @property
    def generation(self) -> int:
        return self._generation

    @property
    def preset(self) -> Preset:
        return self._preset

    @property
    def paused(self) -> bool:
        return self._paused

    def status(self) -> SimStatus:
        with self._lock:
            s = self._session
            return SimStatus(
                preset=self._preset.name,
                model=self._preset.model,
                paused=self._paused,
                running=self.running,
                step=s.telemetry.total,
                t=s.t,
                Ts=s.Ts,
                version=self._version,
                generation=self._generation,
                failures=s.failures,
                realtime_factor=None if self._paused else self._realtime_factor(),
            )

    def snapshot_qpos(self) -> tuple[int, np.ndarray]:
        """``(generation, MuJoCo qpos copy)`` for the scene, read between steps."""
        with self._lock:
            return self._generation, np.array(self._session.mj_data.qpos, copy=True)

    @contextmanager
    def locked(self) -> Iterator[Session]:
        """The session, with the live lock held (tests and the scene; keep it short)."""
        with self._lock:
            yield self._session

    # ----------------------------------------------------------------- sim control
    def pause(self) -> SimStatus:
        with self._lock:
            self._paused = True
        return self.status()

    def resume(self) -> SimStatus:
        with self._lock:
            self._paused = False
            self._rt.clear()
        self._wake.set()
        return self.status()

    def step(self, n: int = 1) -> SimStatus:
        """Pause and advance ``n`` control steps now."""
        if not 1 <= n <= MAX_STEPS_PER_CALL:
            raise invalid("body.n", f"must be between 1 and {MAX_STEPS_PER_CALL}, got {n}")
        with self._lock:
            self._paused = True
            for _ in range(n):
                self._step_once()
        self._wake.set()
        return self.status()

    def reset(self) -> SimStatus:
        """Back to the preset's start state, keeping the edited stack (if any)."""
        with self._edit_lock, self._lock:
            self._session.reset()
            self._session.telemetry.clear()
            if self._custom:
                self._session.set_stack(self._effective(self._doc, self._disabled))
            self._events.append("reset")
            self._rt.clear()
        return self.status()

    def load_preset(self, name: str) -> SimStatus:
        """Replace the session by a fresh one of preset ``name`` (stack and state reset)."""
        parts = self._new_session(name)  # the slow part, outside the locks
        with self._edit_lock:
            self._install(parts)
        self._events.append(f"preset {name}")
        return self.status()

    # ----------------------------------------------------------------- the stack
    def stack(self) -> StackView:
        """The editable stack in force (the timeline's segment until the first edit)."""
        with self._lock:
            doc = self._doc if self._custom else self._session.compiled.document
            return StackView(self._version, doc, tuple(sorted(self._disabled)))

    def put_stack(
        self, data: dict[str, Any] | StackDocument, disabled: list[str] | None = None
    ) -> StackView:
        """Replace the whole stack (all tasks enabled unless ``disabled`` names some)."""
        if isinstance(data, StackDocument):
            data = data.model_dump(mode="python")
        with self._edit_lock:
            return self._commit(data, frozenset(disabled or ()), prefix="body")

    def move_task(self, task: str, level: int, index: int | None = None) -> StackView:
        """Move ``task`` to position ``index`` of ``level`` (``level == len`` → a new last level).

        ``index`` counts in the target level after the task has left its own (None = at the
        end). A relaxable level left empty disappears; the hard level (0) always stays.
        """
        with self._edit_lock:
            data = self._current_data()
            levels = data["levels"]
            src = self._find_task(levels, task, "body.task")
            if not 0 <= level <= len(levels):
                raise invalid("body.level", f"must be between 0 and {len(levels)}, got {level}")
            li, ti = src
            spec = levels[li]["tasks"].pop(ti)
            if level == len(levels):
                levels.append({"name": _new_level_name(levels), "tasks": []})
            target = levels[level]["tasks"]
            index = len(target) if index is None else index
            if not 0 <= index <= len(target):
                raise invalid("body.index", f"must be between 0 and {len(target)}, got {index}")
            target.insert(index, spec)
            data["levels"] = [lv for k, lv in enumerate(levels) if k == 0 or lv["tasks"]]
            return self._commit(data, self._disabled)

    def move_level(self, src: int, dst: int) -> StackView:
        """Move relaxable level ``src`` to position ``dst`` (the hard level 0 stays first)."""
        with self._edit_lock:
            data = self._current_data()
            levels = data["levels"]
            for field, k in (("body.from", src), ("body.to", dst)):
                if not 1 <= k < len(levels):
                    raise invalid(
                        field, f"must be a relaxable level, 1 to {len(levels) - 1}, got {k}"
                    )
            levels.insert(dst, levels.pop(src))
            return self._commit(data, self._disabled)

    def patch_level(self, k: int, fields: dict[str, Any]) -> StackView:
        """Change ``gamma`` (and/or ``name``) of level ``k``."""
        with self._edit_lock:
            data = self._current_data()
            if not 0 <= k < len(data["levels"]):
                raise not_found("path.k", f"no level {k}; levels 0 to {len(data['levels']) - 1}")
            if k == 0 and fields.get("gamma") is not None:
                raise invalid("body.gamma", "level 0 is the hard level: it has no γ")
            data["levels"][k].update(fields)
            return self._commit(data, self._disabled)

    def patch_task(
        self, name: str, enabled: bool | None = None, parameters: dict[str, Any] | None = None
    ) -> StackView:
        """Enable/disable task ``name`` and/or change its parameters (not its name or type)."""
        with self._edit_lock:
            data = self._current_data()
            li, ti = self._find_task(data["levels"], name)
            if parameters:
                bad = [k for k in PROTECTED_TASK_FIELDS if k in parameters]
                if bad:
                    raise invalid(f"body.parameters.{bad[0]}", "cannot be changed by a patch")
                data["levels"][li]["tasks"][ti].update(parameters)
            disabled = set(self._disabled)
            if enabled is not None:
                (disabled.discard if enabled else disabled.add)(name)
            return self._commit(data, frozenset(disabled))

    # ----------------------------------------------------------------- solver settings
    def solver(self) -> dict[str, Any]:
        """The document's solver settings and the solver actually in use."""
        with self._lock:
            doc = self._doc if self._custom else self._session.compiled.document
            method, reg, _ = self._session.solver_settings
            s = doc.solver
            return {
                "method": s.method,
                "regularization": s.regularization,
                "gamma": s.gamma,
                "rate_bounds": s.rate_bound,
                "Ts": s.ts,
                "version": self._version,
                "active_method": method,
                "active_regularization": reg,
            }

    def put_solver(self, fields: dict[str, Any]) -> dict[str, Any]:
        """Change solver settings (keys: method, regularization, gamma, rate_bounds, Ts)."""
        rename = {"rate_bounds": "rate_bound", "Ts": "ts"}
        with self._edit_lock:
            data = self._current_data()
            for key, value in fields.items():
                data["solver"][rename.get(key, key)] = value
            try:
                self._commit(data, self._disabled)
            except LiveError as err:
                back = {f"stack.solver.{v}": f"body.{k}" for k, v in rename.items()}
                back.update({f"stack.solver.{k}": f"body.{k}" for k in fields})
                err.errors = [(back.get(f, f), m) for f, m in err.errors]
                raise
            return self.solver()

    # ----------------------------------------------------------------- validation
    def _current_data(self) -> dict[str, Any]:
        doc = self._doc if self._custom else self._session.compiled.document
        return doc.model_dump(mode="python")

    @staticmethod
    def _find_task(
        levels: list[dict[str, Any]], name: str, field: str = "path.name"
    ) -> tuple[int, int]:
        for li, lv in enumerate(levels):
            for ti, spec in enumerate(lv["tasks"]):
                if spec["name"] == name:
                    return li, ti
        raise not_found(field, f"no task {name!r} in the stack")

    @staticmethod
    def _effective(doc: StackDocument, disabled: frozenset[str]) -> StackDocument:
        if not disabled:
            return doc
        data = doc.model_dump(mode="python")
        for lv in data["levels"]:
            lv["tasks"] = [t for t in lv["tasks"] if t["name"] not in disabled]
        return StackDocument.model_validate(data)

    def _commit(
        self, data: dict[str, Any], disabled: frozenset[str], prefix: str = "stack"
    ) -> StackView:
        """Validate everything, then apply whole (caller holds the lock).

        Errors name fields of the resulting document under ``prefix`` (``stack.levels.1…``;
        ``body.…`` when the document is the request body).
        """
        try:
            return self._commit_checked(data, disabled)
        except LiveError as err:
            err.errors = [(f"{prefix}.{f}" if f != "body" else prefix, m) for f, m in err.errors]
            raise
        except Exception as err:  # nothing was changed: reject, never a 500
            raise invalid(prefix, f"cannot use this stack: {type(err).__name__}: {err}") from None

    def _commit_checked(self, data: dict[str, Any], disabled: frozenset[str]) -> StackView:
        levels = data.get("levels") or []
        if len(levels) > MAX_LEVELS:
            raise invalid("levels", f"{len(levels)} levels, at most {MAX_LEVELS}")
        n_tasks = sum(len(lv.get("tasks") or []) for lv in levels if isinstance(lv, dict))
        if n_tasks > MAX_TASKS:
            raise invalid("levels", f"{n_tasks} tasks, at most {MAX_TASKS}")
        try:
            doc = StackDocument.parse(data, self._checker)
        except ValidationError as err:
            raise LiveError(422, validation_errors(err)) from None
        names = {t.name for lv in doc.levels for t in lv.tasks}
        unknown = sorted(disabled - names)
        if unknown:
            raise invalid("disabled", f"no task {unknown[0]!r} in the stack")
        effective = self._effective(doc, disabled)
        with np.errstate(all="ignore"):  # huge numbers are reported, not warned about
            self._check_runnable(effective)
        with self._lock:  # applied whole, between two steps
            self._session.set_stack(effective)
            self._doc, self._disabled, self._custom = doc, disabled, True
            self._version += 1
            self._events.append(f"stack v{self._version}")
            return StackView(self._version, doc, tuple(sorted(disabled)))

    def _check_runnable(self, doc: StackDocument) -> None:
        """Compile ``doc``, check Ts, finite rows and a feasible hard level at the state now."""
        timestep = self._session.mj_model.opt.timestep
        ts = doc.solver.ts
        if not ts <= MAX_TS:
            raise invalid("solver.ts", f"{ts} s is too long (at most {MAX_TS} s)")
        n_sub = round(ts / timestep)
        if n_sub < 1 or abs(n_sub * timestep - ts) > 1e-9:
            raise invalid("solver.ts", f"{ts} s is not a multiple of {timestep} s")
        try:
            compiled = compile_stack(doc, self._checker)
        except ValidationError as err:
            raise LiveError(422, validation_errors(err)) from None
        except Exception as err:
            raise invalid("levels", f"cannot compile the stack: {err}") from None
        try:
            problem = self._problem_now(compiled)
        except Exception as err:
            raise invalid("levels", f"cannot build the rows: {type(err).__name__}: {err}") from None
        blocks = [("levels.0", problem.hard)] + [
            (f"levels.{k + 1}", lv.rows) for k, lv in enumerate(problem.levels)
        ]
        for where, rows in blocks:
            if not (np.isfinite(rows.A).all() and not np.isnan(rows.lb).any()
                    and not np.isnan(rows.ub).any()):  # fmt: skip
                raise invalid(where, "its rows are not finite at the current state")
            big = max(np.abs(rows.A).max(initial=0.0), _finite_max(rows.lb), _finite_max(rows.ub))
            if big > MAX_ROW_MAGNITUDE:
                raise invalid(where, f"row entries up to {big:.3g}, at most {MAX_ROW_MAGNITUDE:g}")
        rows = self._infeasible_hard_rows(compiled, problem)
        if rows:
            current = compile_stack(self._session.compiled.document, self._checker)
            if not self._infeasible_hard_rows(current, self._problem_now(current)):
                raise invalid("levels.0", f"the hard level is infeasible now: {', '.join(rows)}")

    def _problem_now(self, compiled: Any) -> HierarchicalProblem:
        with self._lock:  # a consistent state between two steps
            q, _ = self._session.read_state()
            rec = self._session.telemetry.latest()
            progress = self._session.progress
            t = self._session.t
        qdot_prev = rec.qdot_cmd if rec is not None else None
        start = self._preset.initial_state.s
        s = {k: progress.get(k, float(start.get(k, 0.0))) for k in compiled.layout.extra}
        return compiled.problem(StackState(q, qdot_prev, s, t))

    @staticmethod
    def _infeasible_hard_rows(compiled: Any, problem: HierarchicalProblem) -> list[str]:
        hard_only = HierarchicalProblem(n=problem.n, levels=(), hard=problem.hard)
        res = Solver("slp").solve(hard_only)
        if res.status.value != "infeasible_hard":
            return []
        labels = compiled.row_labels()[0]
        out = [
            labels[row.index] if row.block == Block.HARD else str(row)
            for row in res.infeasible_rows
        ]
        return out or ["(unknown rows)"]


def _finite_max(v: np.ndarray) -> float:
    a = np.abs(v[np.isfinite(v)])
    return float(a.max(initial=0.0))


def _new_level_name(levels: list[dict[str, Any]]) -> str:
    names = {lv["name"] for lv in levels}
    k = len(levels)
    while f"level{k}" in names:
        k += 1
    return f"level{k}"


def scene_model_path(preset: Preset) -> str:
    """The MJCF file of a preset's scene."""
    return str(models.model_path(preset.model))
