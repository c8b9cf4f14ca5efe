"""A simulation session: MuJoCo plant + task stack + persistent solver + telemetry.

Each control step (period ``Ts`` from the stack's solver settings)::

    read q, q̇ from MuJoCo → kinematics + rows (compiled stack) → solve (persistent Solver)
    → command q̇ to the velocity actuators → mj_step × (Ts / timestep)

**Why velocity actuators** (and not integrated position targets): the controller's decision
variable *is* the joint velocity (letter eq. 1, ``q ← q + Ts·q̇``), and every scene of
:mod:`tasks.robot.models` has a MuJoCo ``velocity`` actuator per joint (``ctrl`` = desired q̇
[rad/s], torque ``kv·(ctrl − q̇)``, bodies gravity-compensated). Commanding q̇ directly is one
number per joint, with no integrator state in the session that could drift from the plant, and
an "all zeros" command is a well-defined stop (the safe state). A position servo fed with
``q + Ts·q̇`` would add a second, stiffer loop whose gains would have to be tuned per joint and
whose target would jump whenever the measured q drifts from the integrated one. The price is a
first-order tracking lag (≈ inertia/kv, ~1 ms); the controller closes the loop on the *measured*
q each step, so the task feedback (paths, clearance) absorbs it.

Changes (:meth:`Session.set_stack`, :meth:`Session.set_solver`) may come from any thread; they
are stored under a lock and applied together at the start of the next step, never in the middle
of one. A failed solve (infeasible hard level, solver error, exception) never stops the loop:
the previous command is brought toward zero by at most the rate bound (``|Δq̇| ≤ q̈_max·Ts``),
progress is frozen, the event is recorded and counted, and the next step tries again.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from server.sim.telemetry import StepRecord, TelemetryBuffer
from tasks.hlp.result import SolveResult
from tasks.hlp.settings import Method, Regularization
from tasks.hlp.solver import Solver
from tasks.presets import Preset
from tasks.robot import models
from tasks.stack import CompiledStack, StackDocument, StackState, compile_stack
from tasks.stack.collision import CollisionAvoidanceTask
from tasks.stack.joint_acceleration_limit import JointAccelerationLimitTask
from tasks.tolerances import JOINT_ACTUATED

EXCEPTION_STATUS = "exception"  # a solve (or row build) raised
DEFAULT_EXCLUDED_JOINTS = ("turntable",)  # not "arm joints" for the joints-actuated count
SOLVE_BUDGET = 0.4  # real time: the whole solve of a step may take this fraction of Ts
PRIME_BUDGET = 1.0  # real time: a new stack/solver is first solved cold within this × Ts


class SessionError(ValueError):
    """The preset or stack cannot be simulated (no MuJoCo scene, wrong Ts, ...)."""


@dataclass(frozen=True)
class SolverConfig:
    """Solver overrides; ``None`` = the stack document's own setting."""

    method: str | None = None
    regularization: str | None = None
    gamma: float | None = None  # γ of levels without one (adaptive: starting γ)


@dataclass(frozen=True)
class SessionEvent:
    """Something the telemetry should not miss (failure, stack/solver change)."""

    step: int
    t: float  # [s]
    kind: str  # "solve_failed", "stack_changed", "solver_changed", "segment", "compile_failed"
    message: str


@dataclass(frozen=True)
class _Compiled:
    """A compiled stack and what the session derives from it once."""

    stack: CompiledStack
    rate_limit: np.ndarray  # [rad/s²] per velocity coordinate, for the safe stop
    pairs: tuple[tuple[str, int, int], ...]  # collision pairs: (label, frame a, frame b)
    frames: tuple[tuple[str, int], ...]  # task frames for velocity telemetry
    substeps: int  # MuJoCo steps per control step


class Session:
    """One simulated robot controlled by one task stack (see the module docstring).

    Args:
        preset: scene, start state, stack (and optional timeline).
        solver: method / regularisation / γ overrides of the stack's solver settings.
        capacity: telemetry ring size [steps].
        excluded_joints: joints not counted as "arm joints" when counting joints actuated.
        follow_timeline: follow the preset's priority timeline (until :meth:`set_stack`).
        measure_every_step: compute the derived figures (distances, frame velocities, hard
            violation per task, joint-limit excess) of every step, as headless metrics need;
            otherwise only when asked for (:meth:`measured`), as a live loop publishing at
            30 Hz does.
        solve_budget: wall-time budget of each step's solve as a fraction of Ts (a real-time
            loop: ``SOLVE_BUDGET``); an overrun is the status ``time_limit`` and the safe stop
            acts. None: no wall-time limit, so a run's answers do not depend on machine load
            (every solve is still bounded by its solver's iteration limits).
    """

    def __init__(
        self,
        preset: Preset,
        *,
        solver: SolverConfig | None = None,
        capacity: int = 10_000,
        excluded_joints: tuple[str, ...] = DEFAULT_EXCLUDED_JOINTS,
        follow_timeline: bool = True,
        measure_every_step: bool = True,
        solve_budget: float | None = None,
    ) -> None:
        if preset.model not in models.MODEL_NAMES:
            raise SessionError(
                f"model {preset.model!r} has no MuJoCo scene; scenes: {sorted(models.MODEL_NAMES)}"
            )
        self.preset = preset
        self.robot = preset.make_robot()
        self.mj_model = mujoco.MjModel.from_xml_path(str(models.model_path(preset.model)))
        self.mj_data = mujoco.MjData(self.mj_model)
        self._map_joints()
        self._arm_v = np.array(
            [self.robot.joint_velocity_index(j) for j in self.robot.joint_names
             if j not in excluded_joints], dtype=int,
        )  # fmt: skip
        self.telemetry = TelemetryBuffer(capacity)
        self.events: deque[SessionEvent] = deque(maxlen=1000)
        self.failures = 0
        self._lock = threading.Lock()  # guards _pending
        self._step_lock = threading.Lock()  # one step at a time
        self._pending: dict[str, Any] = {}
        self._config = solver or SolverConfig()
        self.measure_every_step = measure_every_step
        self.solve_budget = solve_budget
        self._primed: tuple[Any, Any] | None = None
        self._last: tuple[StepRecord, np.ndarray, np.ndarray] | None = None
        self._follow_timeline = follow_timeline and bool(preset.timeline)
        self._timeline = self._follow_timeline
        self.reset()

    # ----------------------------------------------------------------- setup
    def _map_joints(self) -> None:
        m, robot = self.mj_model, self.robot
        if robot.nq != robot.nv or len(robot.joint_names) != robot.nv:
            raise SessionError("only scenes of 1-DoF joints are supported")
        act_of_joint = {
            int(m.actuator_trnid[a, 0]): a
            for a in range(m.nu)
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        }
        qadr, dadr, act, iq, iv = [], [], [], [], []
        for name in robot.joint_names:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0 or jid not in act_of_joint:
                raise SessionError(f"joint {name!r}: no MuJoCo joint with a velocity actuator")
            qadr.append(int(m.jnt_qposadr[jid]))
            dadr.append(int(m.jnt_dofadr[jid]))
            act.append(act_of_joint[jid])
            iq.append(robot.joint_position_index(name))
            iv.append(robot.joint_velocity_index(name))
        self._qadr, self._dadr, self._act = (np.array(a, dtype=int) for a in (qadr, dadr, act))
        self._iq, self._iv = np.array(iq, dtype=int), np.array(iv, dtype=int)
        self._finite_lo = np.isfinite(robot.q_min)
        self._finite_hi = np.isfinite(robot.q_max)

    def _compile(self, doc: StackDocument) -> _Compiled:
        stack = compile_stack(doc, self.robot)
        Ts = stack.dt
        n_sub = round(Ts / self.mj_model.opt.timestep)
        if n_sub < 1 or abs(n_sub * self.mj_model.opt.timestep - Ts) > 1e-9:
            raise SessionError(
                f"Ts = {Ts} s is not a multiple of the MuJoCo timestep "
                f"{self.mj_model.opt.timestep} s"
            )
        rate = np.full(self.robot.nv, np.inf)
        for task in stack.hard.tasks:
            if isinstance(task, JointAccelerationLimitTask):
                rate[task.iv] = np.minimum(rate[task.iv], task.limit)
        rate = np.where(np.isfinite(rate), rate, self.robot.a_max)
        tasks = [t for lvl in (stack.hard, *stack.levels) for t in lvl.tasks]
        names = self.robot.model.frames
        pairs = tuple(
            (f"{names[t.fa].name}–{names[t.fb].name}", t.fa, t.fb)
            for t in tasks
            if isinstance(t, CollisionAvoidanceTask)
        )
        frames: dict[str, int] = {}
        for lvl in stack.document.levels:
            for spec in lvl.tasks:
                for attr in ("frame", "frame_a", "frame_b"):
                    f = getattr(spec, attr, None)
                    if isinstance(f, str) and f not in frames:
                        frames[f] = self.robot.frame_id(f)
        return _Compiled(stack, rate, pairs, tuple(frames.items()), n_sub)

    def _effective(self, doc: StackDocument, cfg: SolverConfig) -> tuple[str, str, float | None]:
        method = Method(cfg.method or doc.solver.method).value
        reg = Regularization(cfg.regularization or doc.solver.regularization).value
        return method, reg, cfg.gamma

    def _make_solver(self) -> None:
        key = self._effective(self._compiled.stack.document, self._config)
        if getattr(self, "_solver_key", None) != key:
            method, reg, gamma = key
            self.solver = Solver(method, regularization=reg, gamma=gamma)
            self._solver_key = key
        budget = self.solve_budget
        self.solver.time_limit_s = None if budget is None else budget * self._compiled.stack.dt
        if self._primed != (self._compiled, self.solver):
            self._prime()

    def _prime(self) -> None:
        """Solve once at the current state, unapplied: the compiled LP and the solver's hot
        start exist before the first step that counts (a cold solve takes ~1 ms)."""
        self._primed = (self._compiled, self.solver)
        q, _ = self.read_state()
        try:
            problem = self._compiled.stack.fill(StackState(q, self._qdot_prev, self._s, self._t))
            limit = None if self.solve_budget is None else PRIME_BUDGET * self._compiled.stack.dt
            self.solver.solve(problem, time_limit_s=limit)
        except Exception:
            pass

    def reset(self) -> None:
        """Back to the preset's start: state (MuJoCo data, q̇, progress, time), the preset's
        stack (and timeline), a fresh solver. Solver overrides and pending changes stay."""
        with self._step_lock:
            self._timeline = self._follow_timeline
            mujoco.mj_resetData(self.mj_model, self.mj_data)
            state = self.preset.initial_state_for(self.robot)
            self.mj_data.qpos[self._qadr] = state.q[self._iq]
            self.mj_data.qvel[:] = 0.0
            self.mj_data.ctrl[:] = 0.0
            mujoco.mj_forward(self.mj_model, self.mj_data)
            self._t = 0.0
            self._step_index = 0
            self._qdot_prev = np.zeros(self.robot.nv)
            self._segment = self.preset.segment_index(0.0) if self._timeline else 0
            doc = self.preset.segments[self._segment] if self._timeline else self.preset.stack
            self._compiled = self._compile(doc)
            self._s = {k: float(state.s.get(k, 0.0)) for k in self._compiled.stack.layout.extra}
            self._solver_key = None
            self._make_solver()

    # ----------------------------------------------------------------- thread-safe changes
    def set_stack(self, doc: StackDocument | dict[str, Any]) -> StackDocument:
        """Replace the stack from the next step on (also stops following the timeline).

        The document is validated against the robot here (raises ``pydantic.ValidationError``
        on unknown frames/joints), compiled at the next step. γ, rate bounds, Ts, method and
        regularisation travel in the document (``solver``); overrides of
        :meth:`set_solver` stay in force.
        """
        if isinstance(doc, dict):
            doc = StackDocument.parse(doc, self.robot)
        else:
            doc = doc.for_robot(self.robot)
        with self._lock:
            self._pending["stack"] = doc
        return doc

    def set_solver(
        self,
        method: str | None = None,
        regularization: str | None = None,
        gamma: float | None = None,
    ) -> SolverConfig:
        """Override method / regularisation / γ from the next step on (None = the stack's)."""
        cfg = SolverConfig(
            None if method is None else Method(method).value,
            None if regularization is None else Regularization(regularization).value,
            gamma,
        )
        with self._lock:
            self._pending["solver"] = cfg
        return cfg

    def _apply_pending(self) -> list[SessionEvent]:
        with self._lock:
            pending, self._pending = self._pending, {}
        events: list[SessionEvent] = []
        if "solver" in pending:
            self._config = pending["solver"]
            events.append(self._event("solver_changed", str(self._config)))
        if "stack" in pending:
            try:
                self._compiled = self._compile(pending["stack"])
            except Exception as err:  # validated already; keep the old stack
                events.append(self._event("compile_failed", f"{type(err).__name__}: {err}"))
            else:
                self._timeline = False
                self._rebase_progress()
                events.append(self._event("stack_changed", pending["stack"].name))
        if self._timeline:
            seg = self.preset.segment_index(self._t + 1e-9)
            if seg != self._segment:
                self._segment = seg
                self._compiled = self._compile(self.preset.segments[seg])
                self._rebase_progress()
                events.append(self._event("segment", f"segment {seg} from t = {self._t:.3f} s"))
        self._make_solver()
        return events

    def _rebase_progress(self) -> None:
        start = self.preset.initial_state.s
        self._s = {
            k: self._s.get(k, float(start.get(k, 0.0))) for k in self._compiled.stack.layout.extra
        }

    def _event(self, kind: str, message: str) -> SessionEvent:
        ev = SessionEvent(self._step_index, self._t, kind, message)
        self.events.append(ev)
        return ev

    # ----------------------------------------------------------------- the control step
    @property
    def Ts(self) -> float:
        """Control period of the stack in force [s]."""
        return self._compiled.stack.dt

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self._t

    @property
    def progress(self) -> dict[str, float]:
        return dict(self._s)

    @property
    def solver_settings(self) -> tuple[str, str, float | None]:
        """``(method, regularization, γ override)`` of the solver in use."""
        return self._solver_key

    @property
    def arm_joints(self) -> list[str]:
        """Joints counted for "joints actuated" (robot order)."""
        names = self.robot.joint_names
        return [n for n in names if self.robot.joint_velocity_index(n) in set(self._arm_v)]

    @property
    def compiled(self) -> CompiledStack:
        return self._compiled.stack

    def read_state(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q [rad], q̇ [rad/s])`` from MuJoCo, in the robot's order."""
        q = np.zeros(self.robot.nq)
        v = np.zeros(self.robot.nv)
        q[self._iq] = self.mj_data.qpos[self._qadr]
        v[self._iv] = self.mj_data.qvel[self._dadr]
        return q, v

    def safe_command(self, qdot_prev: np.ndarray) -> np.ndarray:
        """The previous command brought toward zero by at most ``q̈_max·Ts`` per joint [rad/s]."""
        step = self._compiled.rate_limit * self.Ts
        return np.sign(qdot_prev) * np.maximum(np.abs(qdot_prev) - step, 0.0)

    def step(self) -> StepRecord:
        """One control step (see the module docstring); returns its telemetry record."""
        with self._step_lock:
            t0 = time.perf_counter()
            events = self._apply_pending()
            c = self._compiled
            layout, Ts = c.stack.layout, c.stack.dt
            q, v = self.read_state()
            state = StackState(q, self._qdot_prev, self._s, self._t)
            problem, res, message = None, None, ""
            try:
                problem = c.stack.fill(state)
                res = self.solver.solve(problem)
            except Exception as err:  # never let the loop die
                message = f"{type(err).__name__}: {err}"
            ok = res is not None and res.x is not None
            if ok:
                x = res.x
            else:
                x = np.zeros(layout.n)
                x[: layout.nv] = self.safe_command(self._qdot_prev)
                message = message or (res.message if res is not None else "")
                self.failures += 1
                status = res.status.value if res is not None else EXCEPTION_STATUS
                events.append(self._event("solve_failed", f"{status}: {message}"))
            qdot = x[: layout.nv]
            self.mj_data.ctrl[self._act] = qdot[self._iv]
            t_control = time.perf_counter() - t0
            hard = self._hard_violation(problem, x)
            for _ in range(c.substeps):
                mujoco.mj_step(self.mj_model, self.mj_data)
            rec = self._record(res, q, v, x, t_control, t0, events, hard, message)
            if problem is not None:
                self._last = (rec, q, x)
            if self.measure_every_step:
                rec = self.measured(rec)
            self.telemetry.append(rec)
            s = self._s
            for i, k in enumerate(layout.extra):
                s[k] = s.get(k, 0.0) + Ts * float(x[layout.nv + i])
            self._qdot_prev = qdot
            self._t = round(self._t + Ts, 12)  # [s] no drift: 200 steps of 0.005 = 1.0
            self._step_index += 1
            return rec

    def _hard_violation(self, problem: Any, x: np.ndarray) -> float:
        """Largest hard-row violation of the applied command (0 when the rows failed)."""
        if problem is None:
            return 0.0
        return self._compiled.stack.hard_violation(x)

    def measured(self, rec: StepRecord) -> StepRecord:
        """``rec`` with its derived figures (distances, frame velocities, hard violation per
        task, joint-limit excess), if ``rec`` is the latest step; otherwise ``rec`` as it is.

        Called between two steps (the loop's thread, or with the step lock held).
        """
        if rec.measured or self._last is None or self._last[0] is not rec:
            return rec
        _, q, x = self._last
        c = self._compiled
        robot = self.robot
        robot.update(q)
        dist = {
            label: float(np.linalg.norm(robot.frame_position(a) - robot.frame_position(b)))
            for label, a, b in c.pairs
        }
        v_cmd, v_meas = {}, {}
        qdot, v = rec.qdot_cmd, rec.qdot_meas
        for name, fid in c.frames:
            J = robot.frame_jacobian(fid)[:3]
            v_cmd[name] = tuple((J @ qdot).tolist())
            v_meas[name] = tuple((J @ v).tolist())
        lo = np.where(self._finite_lo, robot.q_min - q, 0.0)
        hi = np.where(self._finite_hi, q - robot.q_max, 0.0)
        jl = float(max(0.0, lo.max(initial=0.0), hi.max(initial=0.0)))
        return dataclasses.replace(
            rec, distances=dist, frame_velocity_cmd=v_cmd, frame_velocity_meas=v_meas,
            hard_violation_by_task=c.stack.hard_violation_by_task(x), joint_limit_violation=jl,
            measured=True,
        )  # fmt: skip

    def _record(
        self,
        res: SolveResult | None,
        q: np.ndarray,
        v: np.ndarray,
        x: np.ndarray,
        t_control: float,
        t0: float,
        events: list[SessionEvent],
        hard: float,
        message: str,
    ) -> StepRecord:
        ok = res is not None and res.x is not None
        layout = self._compiled.stack.layout
        nv = layout.nv
        qdot = x[:nv]
        names = res.level_names if res is not None else tuple(self.compiled.level_names)
        viol = res.violations if res is not None else tuple(float("nan") for _ in names)
        event = "; ".join(f"{e.kind}: {e.message}" for e in events)
        return StepRecord(
            step=self._step_index,
            t=self._t,
            q=q,
            qdot_meas=v,
            qdot_cmd=qdot,
            progress=dict(self._s),
            progress_rate=dict(zip(layout.extra, x[nv:].tolist(), strict=True)),
            level_names=names,
            violations=viol,
            joints_actuated=int(np.count_nonzero(np.abs(qdot[self._arm_v]) >= JOINT_ACTUATED)),
            status=res.status.value if res is not None else EXCEPTION_STATUS,
            ok=ok,
            solver_time_s=res.solver_time_s if res is not None else 0.0,
            solve_wall_time_s=res.wall_time_s if res is not None else 0.0,
            control_time_s=t_control,
            step_time_s=time.perf_counter() - t0,
            hard_violation=hard,
            segment=self._segment,
            event=event if event else ("" if ok else message),
            solves=res.solves if res is not None else 0,
            verification=None
            if res is None or res.verification is None
            else res.verification.value,
        )

    def run(self, steps: int) -> list[StepRecord]:
        """``steps`` control steps back to back (as fast as possible)."""
        return [self.step() for _ in range(steps)]
