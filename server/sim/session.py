"""A simulation session: MuJoCo plant + task stack + persistent solver + telemetry.

Each control step (period ``ts`` from the stack's solver settings)::

    read q, q̇ from MuJoCo → kinematics + rows (compiled stack) → solve (persistent Solver)
    → command q̇ to the velocity actuators → mj_step × (ts / timestep)

**Why velocity actuators** (and not integrated position targets): the controller's decision
variable *is* the joint velocity (letter eq. 1, ``q ← q + Ts·q̇``), and every scene of
:mod:`taskstack.robot.models` has a MuJoCo ``velocity`` actuator per joint (``ctrl`` = desired q̇
[rad/s], torque ``kv·(ctrl − q̇)``, bodies gravity-compensated). Commanding q̇ directly is one
number per joint, with no integrator state in the session that could drift from the plant, and
an "all zeros" command is a well-defined stop (the safe state). A position servo fed with
``q + Ts·q̇`` would add a second, stiffer loop whose gains would have to be tuned per joint and
whose target would jump whenever the measured q drifts from the integrated one. The price is a
first-order tracking lag (≈ inertia/kv, ~1 ms); the controller closes the loop on the *measured*
q each step, so the task feedback (paths, clearance) absorbs it.

A session belongs to one thread (the headless runner, or the live loop's process). A new stack
is compiled once (:meth:`Session.compile`), may be checked against the current state
(:meth:`Session.check`: hard level feasible now) and is installed between two steps
(:meth:`Session.install`), which also solves it once at the current state so the first step
that counts starts hot. A failed solve (infeasible hard level, solver error, time limit,
exception) never stops the loop: the previous command is brought toward zero by at most the
rate bound (``|Δq̇| ≤ q̈_max·Ts``), progress is frozen, the event is recorded and counted, and
the next step tries again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from pydantic import ValidationError
from taskstack.hlp.diagnose import conflicting_set
from taskstack.hlp.methods.dt import dt_refusal
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.result import SolveResult
from taskstack.hlp.rows import Block
from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.hlp.solver import Solver
from taskstack.limits import MAX_MAGNITUDE, MAX_TS
from taskstack.presets import Preset
from taskstack.robot import models
from taskstack.server.sim.telemetry import StepRecord, TelemetryBuffer
from taskstack.stack import CompiledStack, StackDocument, StackState, compile_stack
from taskstack.stack.build import TaskRow
from taskstack.stack.edits import validation_errors
from taskstack.tolerances import JOINT_ACTUATED, ROW_TIGHT_TOL

EXCEPTION_STATUS = "exception"  # a solve (or row build) raised
DEFAULT_EXCLUDED_JOINTS = ("turntable",)  # not "arm joints" for the joints-actuated count
SOLVE_BUDGET = 0.4  # real time: the whole solve of a step may take this fraction of Ts
PRIME_BUDGET = 1.0  # real time: a new stack/solver is first solved cold within this × Ts


class SessionError(ValueError):
    """The preset cannot be simulated (no MuJoCo scene, joints without actuators)."""


class StackRefused(ValueError):
    """A stack this session cannot run; ``errors`` are ``(field, message)`` pairs of the
    document (``levels.0``, ``solver.ts``), ``conflict`` the hard rows that contradict each
    other at the current state (an irreducible set), if that is why."""

    def __init__(self, errors: list[tuple[str, str]], conflict: tuple[TaskRow, ...] = ()):
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.errors = errors
        self.conflict = conflict


@dataclass(frozen=True)
class SolverConfig:
    """Solver overrides; ``None`` = the stack document's own setting."""

    method: str | None = None
    regularization: str | None = None
    gamma: float | None = None  # γ of levels without one (adaptive: starting γ)
    qp_backend: str | None = None  # QP solver of hqp and the ℓ2 steps


@dataclass(frozen=True)
class SessionEvent:
    """Something the telemetry should not miss (failure, stack/solver change)."""

    step: int
    t: float  # [s]
    kind: str  # "solve_failed", "stack_changed", "solver_changed", "segment"
    message: str


@dataclass(frozen=True)
class Plan:
    """A compiled stack and what the session derives from it once."""

    stack: CompiledStack
    rate_limit: np.ndarray  # [rad/s²] per velocity coordinate, for the safe stop
    pairs: tuple[tuple[str, int, int], ...]  # clearances: (label, frame a, frame b)
    frames: tuple[tuple[str, int], ...]  # task frames for velocity telemetry
    substeps: int  # MuJoCo steps per control step

    @property
    def document(self) -> StackDocument:
        return self.stack.document


class Session:
    """One simulated robot controlled by one task stack (see the module docstring).

    Args:
        preset: scene, start state, stack (and optional timeline).
        solver: method / regularisation / γ / QP overrides of the stack's solver settings.
        capacity: telemetry ring size [steps].
        excluded_joints: joints not counted as "arm joints" when counting joints actuated.
        follow_timeline: follow the preset's priority timeline (until a stack is installed).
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
        self._config = solver or SolverConfig()
        self.measure_every_step = measure_every_step
        self.solve_budget = solve_budget
        self._pending: Plan | None = None
        self._step_events: list[SessionEvent] = []  # events of the step under way
        self._primed: tuple[Any, Any] | None = None
        self._last: tuple[StepRecord, np.ndarray, np.ndarray] | None = None
        self._segment_plans: dict[int, Plan] = {}
        self._follow_timeline = follow_timeline and bool(preset.timeline)
        self._timeline = self._follow_timeline
        self._solver_key: tuple[str, str, float | None, str] | None = None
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
        # Every joint is mapped (1-DoF each): iq, iv are permutations, so the state reads as
        # one gather per vector, in the robot's order.
        self._qpos_of_q = self._qadr[np.argsort(self._iq)]
        self._qvel_of_v = self._dadr[np.argsort(self._iv)]
        # Joint ranges with ±inf where a side is open (the joint-limit excess needs no mask).
        self._q_lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.inf)
        self._q_hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.inf)

    # ----------------------------------------------------------------- stacks
    def compile(self, doc: StackDocument | dict[str, Any]) -> Plan:
        """Compile ``doc`` for this robot, once.

        Raises:
            StackRefused: unknown frames or joints, a period that is not a multiple of the
                MuJoCo timestep (or over ``MAX_TS``), a task that cannot be built.
        """
        try:
            if isinstance(doc, dict):
                doc = StackDocument.model_validate(doc)
            if doc.start is None:  # the document says where it starts from
                doc = doc.model_copy(update={"start": self.preset.initial_state})
            stack = compile_stack(doc, self.robot)
        except ValidationError as err:
            raise StackRefused(validation_errors(err)) from None
        except (KeyError, ValueError) as err:
            raise StackRefused([("levels", f"cannot build the stack: {err}")]) from None
        ts, timestep = stack.ts, self.mj_model.opt.timestep
        if not ts <= MAX_TS:
            raise StackRefused([("solver.ts", f"{ts} s is too long (at most {MAX_TS} s)")])
        n_sub = round(ts / timestep)
        if n_sub < 1 or abs(n_sub * timestep - ts) > 1e-9:
            raise StackRefused([("solver.ts", f"{ts} s is not a multiple of the MuJoCo "
                                              f"timestep {timestep} s")])  # fmt: skip
        rate = np.full(self.robot.nv, np.inf)
        pairs, frames = [], {}
        names = self.robot.model.frames
        for task in (t for lvl in (stack.hard, *stack.levels) for t in lvl.tasks):
            limits = task.rate_limits()
            if limits is not None:
                rate[limits[0]] = np.minimum(rate[limits[0]], limits[1])
            for c in task.clearances():
                a, b = self.robot.frame_id(c.frame_a), self.robot.frame_id(c.frame_b)
                pairs.append((f"{names[a].name}–{names[b].name}", a, b))
            for f in task.frames():
                frames.setdefault(f, self.robot.frame_id(f))
        rate = np.where(np.isfinite(rate), rate, self.robot.a_max)
        return Plan(stack, rate, tuple(pairs), tuple(frames.items()), n_sub)

    def check(self, plan: Plan) -> None:
        """Can ``plan`` run from the current state? Its rows are finite and of a sane size,
        and its hard level is feasible now — unless the stack in force is infeasible too
        (then refusing would not help the robot).

        Raises:
            StackRefused: naming the level, the hard rows in conflict (irreducible set), or
                ``solver.method`` when DT would refuse the stack's folded LP.
        """
        with np.errstate(all="ignore"):  # huge numbers are reported, not warned about
            try:
                problem = plan.stack.problem(self._state())
            except Exception as err:
                msg = f"cannot build the rows: {type(err).__name__}: {err}"
                raise StackRefused([("levels", msg)]) from None
            blocks = [("levels.0", problem.hard)] + [
                (f"levels.{k + 1}", lv.rows) for k, lv in enumerate(problem.levels)
            ]
            for where, (A, lb, ub) in blocks:
                if not (np.isfinite(A).all() and not np.isnan(lb).any() and not np.isnan(ub).any()):
                    raise StackRefused([(where, "its rows are not finite at the current state")])
                big = max(np.abs(A).max(initial=0.0), _finite_max(lb), _finite_max(ub))
                if big > MAX_MAGNITUDE:
                    raise StackRefused([(where, f"row entries up to {big:.3g}, at most "
                                                f"{MAX_MAGNITUDE:g}")])  # fmt: skip
        method, reg, _, _ = self._effective(plan.document)
        if method == Method.DT:  # its folded LP doubles per level: refused, not run
            why = dt_refusal(problem, regularization=reg)
            if why is not None:
                raise StackRefused([("solver.method", why)])
        conflict = hard_conflict(plan.stack, problem)
        if conflict and not hard_conflict(
            self._plan.stack, self._plan.stack.problem(self._state())
        ):
            names = ", ".join(str(r) for r in conflict)
            raise StackRefused([("levels.0", f"the hard level is infeasible now: {names}")],
                               conflict)  # fmt: skip

    def install(self, plan: Plan) -> None:
        """Run ``plan`` from now on (call between two steps); leaves the timeline."""
        self._timeline = False
        self._set_plan(plan)
        self._event("stack_changed", plan.document.name)

    def set_stack(self, doc: StackDocument | dict[str, Any]) -> StackDocument:
        """Compile ``doc`` now and install it at the start of the next step (no check).

        Raises:
            StackRefused: as :meth:`compile`.
        """
        self._pending = self.compile(doc)
        return self._pending.document

    def set_solver(
        self,
        method: str | None = None,
        regularization: str | None = None,
        gamma: float | None = None,
        qp_backend: str | None = None,
    ) -> SolverConfig:
        """Override method / regularisation / γ / QP backend (None = the stack's)."""
        self._config = SolverConfig(
            None if method is None else Method(method).value,
            None if regularization is None else Regularization(regularization).value,
            gamma,
            None if qp_backend is None else QPBackend(qp_backend).value,
        )
        self._event("solver_changed", str(self._config))
        self._make_solver()
        return self._config

    def _set_plan(self, plan: Plan) -> None:
        self._plan = plan
        start = self.preset.initial_state.s
        self._s = {k: self._s.get(k, float(start.get(k, 0.0))) for k in plan.stack.layout.extra}
        self._make_solver()

    def _effective(self, doc: StackDocument) -> tuple[str, str, float | None, str]:
        cfg, s = self._config, doc.solver
        return (
            Method(cfg.method or s.method).value,
            Regularization(cfg.regularization or s.regularization).value,
            cfg.gamma,
            QPBackend(cfg.qp_backend or s.qp_backend).value,
        )

    def _make_solver(self) -> None:
        key = self._effective(self._plan.document)
        if self._solver_key != key:
            method, reg, gamma, qp = key
            self.solver = Solver(method, regularization=reg, gamma=gamma, qp_backend=qp)
            self._solver_key = key
        budget = self.solve_budget
        self.solver.time_limit_s = None if budget is None else budget * self._plan.stack.ts
        if self._primed != (self._plan, self.solver):
            self._prime()

    def _prime(self) -> None:
        """Solve once at the current state, unapplied: the compiled LP and the solver's hot
        start exist before the first step that counts (a cold solve takes ~1 ms)."""
        self._primed = (self._plan, self.solver)
        limit = None if self.solve_budget is None else PRIME_BUDGET * self._plan.stack.ts
        with contextlib.suppress(Exception):  # the step itself will report it
            self.solver.solve(self._plan.stack.fill(self._state()), time_limit_s=limit)

    def _follow(self) -> None:
        """The pending stack, or the timeline's next segment (at the start of a step)."""
        if self._pending is not None:
            plan, self._pending = self._pending, None
            self.install(plan)
        if not self._timeline:
            return
        seg = self.preset.segment_index(self._t + 1e-9)
        if seg != self._segment:
            self._segment = seg
            plan = self._segment_plans.get(seg)
            if plan is None:
                plan = self._segment_plans[seg] = self.compile(self.preset.segments[seg])
            self._set_plan(plan)
            self._event("segment", f"segment {seg} from t = {self._t:.3f} s")

    def reset(self, *, keep_stack: bool = False) -> None:
        """Back to the preset's start state (MuJoCo data, q̇, progress, time) and — unless
        ``keep_stack`` — its stack and timeline. Solver overrides stay."""
        mujoco.mj_resetData(self.mj_model, self.mj_data)
        start = self._plan.document.start if keep_stack else None
        state = StackState(self.robot.q_from_dict((start or self.preset.initial_state).q),
                           None, dict((start or self.preset.initial_state).s))  # fmt: skip
        self.mj_data.qpos[self._qadr] = state.q[self._iq]
        self.mj_data.qvel[:] = 0.0
        self.mj_data.ctrl[:] = 0.0
        mujoco.mj_forward(self.mj_model, self.mj_data)
        self._t = 0.0
        self._step_index = 0
        self._qdot_prev = np.zeros(self.robot.nv)
        self._s = {k: float(v) for k, v in state.s.items()}
        self._last = None
        if keep_stack:
            self._primed = None
            self._set_plan(self._plan)
            return
        self._timeline = self._follow_timeline
        self._segment = self.preset.segment_index(0.0) if self._timeline else 0
        doc = self.preset.segments[self._segment] if self._timeline else self.preset.stack
        plan = self.compile(doc)
        if self._timeline:
            self._segment_plans = {self._segment: plan}
        self._s = {k: float(state.s.get(k, 0.0)) for k in plan.stack.layout.extra}
        self._set_plan(plan)

    def set_state(self, q: np.ndarray, qdot: np.ndarray, s: dict[str, float], t: float) -> None:
        """Put the plant at ``q`` [rad] moving at ``qdot`` [rad/s] (also the previous command),
        with progress ``s`` at time ``t`` [s]: replaying a recorded run, or syncing a second
        robot onto another one's state."""
        q = np.asarray(q, dtype=float)
        qdot = np.asarray(qdot, dtype=float)
        self.mj_data.qpos[self._qadr] = q[self._iq]
        self.mj_data.qvel[self._dadr] = qdot[self._iv]
        self.mj_data.ctrl[self._act] = qdot[self._iv]
        mujoco.mj_forward(self.mj_model, self.mj_data)
        self._qdot_prev = qdot.copy()
        self._s = {k: float(s.get(k, 0.0)) for k in self._plan.stack.layout.extra}
        self._t = float(t)
        self._last = None

    def _event(self, kind: str, message: str) -> SessionEvent:
        ev = SessionEvent(self._step_index, self._t, kind, message)
        self.events.append(ev)
        self._step_events.append(ev)
        return ev

    # ----------------------------------------------------------------- the control step
    @property
    def ts(self) -> float:
        """Control period of the stack in force [s]."""
        return self._plan.stack.ts

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self._t

    @property
    def step_index(self) -> int:
        return self._step_index

    @property
    def segment(self) -> int:
        """Timeline segment in force (0 without a timeline)."""
        return self._segment if self._timeline else 0

    @property
    def following_timeline(self) -> bool:
        return self._timeline

    @property
    def progress(self) -> dict[str, float]:
        return dict(self._s)

    @property
    def qdot_prev(self) -> np.ndarray:
        """The last command [rad/s]."""
        return self._qdot_prev.copy()

    @property
    def solver_settings(self) -> tuple[str, str, float | None, str]:
        """``(method, regularization, γ override, QP backend)`` of the solver in use."""
        assert self._solver_key is not None
        return self._solver_key

    @property
    def arm_joints(self) -> list[str]:
        """Joints counted for "joints actuated" (robot order)."""
        arm = set(self._arm_v.tolist())
        return [n for n in self.robot.joint_names if self.robot.joint_velocity_index(n) in arm]

    @property
    def plan(self) -> Plan:
        return self._plan

    @property
    def compiled(self) -> CompiledStack:
        return self._plan.stack

    @property
    def document(self) -> StackDocument:
        return self._plan.document

    def read_state(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q [rad], q̇ [rad/s])`` from MuJoCo, in the robot's order."""
        return self.mj_data.qpos.take(self._qpos_of_q), self.mj_data.qvel.take(self._qvel_of_v)

    def _state(self) -> StackState:
        q, _ = self.read_state()
        return StackState(q, self._qdot_prev, self._s, self._t)

    def safe_command(self, qdot_prev: np.ndarray) -> np.ndarray:
        """The previous command brought toward zero by at most ``q̈_max·Ts`` per joint [rad/s]."""
        step = self._plan.rate_limit * self.ts
        return np.sign(qdot_prev) * np.maximum(np.abs(qdot_prev) - step, 0.0)

    def step(self) -> StepRecord:
        """One control step (see the module docstring); returns its telemetry record."""
        t0 = time.perf_counter()
        self._follow()
        plan = self._plan
        layout, ts = plan.stack.layout, plan.stack.ts
        q, v = self.read_state()
        q.setflags(write=False)  # the record keeps them as they are (no frozen copies)
        v.setflags(write=False)
        problem, res, message = None, None, ""
        try:
            problem = plan.stack.fill(StackState(q, self._qdot_prev, self._s, self._t))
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
            self._event("solve_failed", f"{status}: {message}")
        events, self._step_events = self._step_events, []
        qdot = x[: layout.nv]
        self.mj_data.ctrl[self._act] = qdot[self._iv]
        t_control = time.perf_counter() - t0
        # Headless runs measure every step: the derived figures go into the one record (the
        # hard violation is then the largest per task; the state they read is the step's).
        derived = self._derived(q, x, qdot, v) if self.measure_every_step and problem else {}
        if derived:
            hard = max(derived["hard_violation_by_task"].values(), default=0.0)
        else:
            hard = plan.stack.hard_violation(x) if problem is not None else 0.0
        for _ in range(plan.substeps):
            mujoco.mj_step(self.mj_model, self.mj_data)
        rec = self._record(res, q, v, x, t_control, t0, events, hard, message, derived)
        if problem is not None:
            self._last = (rec, q, x)
        self.telemetry.append(rec)
        s = self._s
        for i, k in enumerate(layout.extra):
            s[k] = s.get(k, 0.0) + ts * float(x[layout.nv + i])
        self._qdot_prev = qdot
        self._t = round(self._t + ts, 12)  # [s] no drift: 200 steps of 0.005 = 1.0
        self._step_index += 1
        return rec

    def lp_pattern(self) -> dict[str, Any] | None:
        """The compiled LP of the last step: shape, non-zeros, the level of each row and
        whether it is active at the applied answer (None before the first solve, or when the
        method has no compiled LP).

        ``row_level``: −1 for a hard row, ``k`` for a row of LP level ``k``, ``p + k`` for the
        sum row of level ``k``. ``row_state``: ``violated`` (outside its bounds), ``tight`` (at
        a bound) or ``free``.
        """
        el = getattr(self.solver, "_plan", None)
        if el is None or self._last is None:
            return None
        _, _, x = self._last
        m = el.model
        nrow, ncol = m.A.shape
        n = el.n
        p = el.p
        row_level = np.full(nrow, -1, dtype=int)
        for k, b in enumerate(el.blocks):
            row_level[b.rows] = k
            row_level[b.sum_row] = p + k
        ax = m.A[:, :n] @ x
        tol = ROW_TIGHT_TOL
        with np.errstate(invalid="ignore"):
            out = (ax < m.row_lb - tol) | (ax > m.row_ub + tol)
            tight = (np.abs(ax - m.row_lb) <= tol) | (np.abs(ax - m.row_ub) <= tol)
        state = np.where(out, "violated", np.where(tight, "tight", "free"))
        state[row_level >= p] = "free"  # sum rows: no bound set between calls
        rows, cols = np.nonzero(m.A)
        return {
            "rows": int(nrow), "cols": int(ncol), "x_cols": int(n), "nnz": int(rows.size),
            "levels": el.level_names, "row_level": row_level.tolist(),
            "row_state": state.tolist(), "entries": np.stack([rows, cols], 1).tolist(),
        }  # fmt: skip

    def measured(self, rec: StepRecord) -> StepRecord:
        """``rec`` with its derived figures (distances, frame velocities, hard violation per
        task, joint-limit excess), if ``rec`` is the latest step; otherwise ``rec`` as it is.
        """
        if rec.measured or self._last is None or self._last[0] is not rec:
            return rec
        _, q, x = self._last
        return dataclasses.replace(rec, **self._derived(q, x, rec.qdot_cmd, rec.qdot_meas))

    def _derived(
        self, q: np.ndarray, x: np.ndarray, qdot: np.ndarray, v: np.ndarray
    ) -> dict[str, Any]:
        """The derived fields of the latest step's record (at ``q``, answer ``x``, command
        ``qdot``, measured ``v``), for the step of the last fill."""
        plan = self._plan
        robot = self.robot
        robot.update(q)  # (a no-op when the step's kinematics are still in place)
        dist = {}
        for label, a, b in plan.pairs:
            d = robot.frame_position(a) - robot.frame_position(b)
            dist[label] = math.sqrt(float(d @ d))
        v_cmd, v_meas = {}, {}
        for name, fid in plan.frames:
            J = robot.frame_jacobian(fid)[:3]
            v_cmd[name] = tuple((J @ qdot).tolist())
            v_meas[name] = tuple((J @ v).tolist())
        jl = max(0.0, float(np.maximum.reduce(np.maximum(self._q_lo - q, q - self._q_hi),
                                              initial=0.0)))  # fmt: skip
        return {
            "distances": dist, "frame_velocity_cmd": v_cmd, "frame_velocity_meas": v_meas,
            "hard_violation_by_task": plan.stack.hard_violation_by_task(x),
            "joint_limit_violation": jl, "measured": True,
        }  # fmt: skip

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
        derived: dict[str, Any],
    ) -> StepRecord:
        ok = res is not None and res.x is not None
        layout = self._plan.stack.layout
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
            segment=self.segment,
            event=event if event else ("" if ok else message),
            solves=res.solves if res is not None else 0,
            verification=None
            if res is None or res.verification is None
            else res.verification.value,
            **derived,
        )

    def run(self, steps: int) -> list[StepRecord]:
        """``steps`` control steps back to back (as fast as possible)."""
        return [self.step() for _ in range(steps)]


def hard_conflict(stack: CompiledStack, problem: HierarchicalProblem) -> tuple[TaskRow, ...]:
    """The hard rows of ``problem`` (every hard task as rows) that contradict each other, as
    task rows — an irreducible set; () when the hard level is feasible."""
    hard_only = HierarchicalProblem(n=problem.n, levels=(), hard=problem.hard)
    found = conflicting_set(hard_only)
    if found is None or not found.rows:
        return ()
    return tuple(stack.hard_row_owner(r.index) for r in found.rows if r.block == Block.HARD)


def _finite_max(v: np.ndarray) -> float:
    a = np.abs(v[np.isfinite(v)])
    return float(a.max(initial=0.0))
