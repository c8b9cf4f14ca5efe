"""A simulation session: MuJoCo plant + task stack + persistent solver + telemetry.

Each control step (period ``ts`` from the stack's solver settings)::

    read q, q̇ from MuJoCo → kinematics + rows (compiled stack) → solve (persistent Solver)
    → command q̇ to the velocity actuators → mj_step × (ts / timestep)

A session belongs to one thread. A stack is compiled once (:meth:`Session.compile`), checked
(:meth:`Session.check`) and installed between two steps, primed by one solve. A failed solve
never stops the loop: the step applies its hard level's command nearest to braking, or brakes
when the hard level is infeasible (:mod:`.safe_stop`), and the next step tries again. Parts:
:mod:`.plant` (MuJoCo), :mod:`.plan` (compile and check), :mod:`.records` (telemetry glue).
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from taskstack.hlp.result import SolveResult, Status
from taskstack.hlp.settings import SolverSettings
from taskstack.hlp.solver import Solver
from taskstack.presets import Preset
from taskstack.robot import models
from taskstack.server.sim import records
from taskstack.server.sim.plan import (
    Plan,
    StackRefused,
    check_plan,
    compile_plan,
    fit_progress,
    hard_conflict,
    stack_settings,
)
from taskstack.server.sim.plant import Plant, SessionError
from taskstack.server.sim.records import EXCEPTION_STATUS
from taskstack.server.sim.safe_stop import (
    Fallback,
    HardLevelAnswer,
    HardLevelLP,
    brake,
    name_conflict,
)
from taskstack.server.sim.telemetry import StepRecord, TelemetryBuffer
from taskstack.stack import CompiledStack, StackDocument, StackState

DEFAULT_EXCLUDED_JOINTS = ("turntable",)  # not "arm joints" for the joints-actuated count
SOLVE_BUDGET = 0.4  # real time: the whole solve of a step may take this fraction of Ts
PRIME_BUDGET = 1.0  # real time: a new stack/solver is first solved cold within this × Ts
# [s] the solve budget's floor: at Ts = 1 ms, 0.4·Ts is below a cold step's pivots; a step's
# physics and telemetry are a small share of Ts, so with the safe stop's the step fits in Ts
MIN_SOLVE_TIME = 5e-4
# real time: a failed step's hard-level LP may take this × Ts more (with the solve's, within Ts)
SAFE_STOP_BUDGET = 0.4

__all__ = [
    "DEFAULT_EXCLUDED_JOINTS", "EXCEPTION_STATUS", "MIN_SOLVE_TIME", "PRIME_BUDGET",
    "SAFE_STOP_BUDGET", "SOLVE_BUDGET", "Fallback", "Plan", "Session", "SessionError",
    "SessionEvent", "StackRefused", "hard_conflict", "stack_settings",
]  # fmt: skip


@dataclass(frozen=True)
class SessionEvent:
    """Something the telemetry should not miss (failure, stack/solver change)."""

    step: int
    t: float  # [s]
    kind: str  # "solve_failed", "stack_changed", "solver_changed", "segment"
    message: str


class Session:
    """One simulated robot controlled by one task stack (see the module docstring).

    Args:
        preset: scene, start state, stack (and optional timeline).
        solver: the solver to run instead of the one each stack document chooses (None:
            the document's).
        capacity: telemetry ring size [steps].
        excluded_joints: joints not counted as "arm joints" when counting joints actuated.
        follow_timeline: follow the preset's priority timeline (until a stack is installed).
        measure_every_step: compute the derived figures (distances, frame velocities, hard
            violation per task, joint-limit excess) of every step, as headless metrics need;
            otherwise only when asked for (:meth:`measured`), as a live loop publishing at
            30 Hz does.
        solve_budget: wall-time budget of each step's solve as a fraction of Ts (a real-time
            loop: ``SOLVE_BUDGET``); an overrun is the status ``time_limit`` and the safe stop
            acts (its hard-level LP within ``SAFE_STOP_BUDGET``·Ts more). None: no wall-time
            limit, so a run's answers do not depend on machine load (every solve is still
            bounded by its solver's iteration limits).
        first_version: the :attr:`version` of the first stack in force.

    ``version`` counts the stacks that came into force (an install, a timeline segment, a
    reset back to the preset's stack): each step's record carries the version it ran.
    """

    def __init__(
        self,
        preset: Preset,
        *,
        solver: SolverSettings | None = None,
        capacity: int = 10_000,
        excluded_joints: tuple[str, ...] = DEFAULT_EXCLUDED_JOINTS,
        follow_timeline: bool = True,
        measure_every_step: bool = True,
        solve_budget: float | None = None,
        first_version: int = 1,
    ) -> None:
        if preset.model not in models.MODEL_NAMES:
            raise SessionError(
                f"model {preset.model!r} has no MuJoCo scene; scenes: {sorted(models.MODEL_NAMES)}"
            )
        self.preset = preset
        self.robot = preset.make_robot()
        self.plant = Plant(models.model_path(preset.model), self.robot)
        self._arm_v = np.array(
            [self.robot.joint_velocity_index(j) for j in self.robot.joint_names
             if j not in excluded_joints], dtype=int,
        )  # fmt: skip
        self.telemetry = TelemetryBuffer(capacity)
        self.events: deque[SessionEvent] = deque(maxlen=1000)
        self.failures = 0
        self._override = solver
        self.measure_every_step = measure_every_step
        self.solve_budget = solve_budget
        self._solve_floor = MIN_SOLVE_TIME  # [s] none once a budget is set by hand
        self._pending: Plan | None = None
        self._step_events: list[SessionEvent] = []  # events of the step under way
        self._primed: tuple[Any, Any] | None = None
        self._last: tuple[StepRecord, np.ndarray, np.ndarray] | None = None
        self._segment_plans: dict[int, Plan] = {}
        self._hard_lp: tuple[Plan, HardLevelLP] | None = None  # the safe stop's, per plan
        self._conflict: tuple[Plan, str, tuple[dict[str, Any], ...]] | None = None  # this streak's
        self._follow_timeline = follow_timeline and bool(preset.timeline)
        self._timeline = self._follow_timeline
        self._settings: SolverSettings | None = None
        self.version = first_version - 1
        self._versioned: Plan | None = None  # the plan ``version`` counts last
        self.reset()

    @property
    def mj_model(self) -> mujoco.MjModel:
        return self.plant.model

    @property
    def mj_data(self) -> mujoco.MjData:
        return self.plant.data

    # ----------------------------------------------------------------- stacks
    def compile(self, doc: StackDocument | dict[str, Any]) -> Plan:
        """Compile ``doc`` for this robot, once (see :func:`.plan.compile_plan`).

        Raises:
            StackRefused: unknown frames or joints, a period that is not a multiple of the
                MuJoCo timestep (or over ``MAX_TS``), a task that cannot be built.
        """
        return compile_plan(doc, self.robot, self.preset.initial_state, self.plant.timestep,
                            model=self.preset.model)  # fmt: skip

    def check(self, plan: Plan) -> None:
        """Can ``plan`` run from the current state (its progress variables fitted to
        ``plan``)? See :func:`.plan.check_plan`.

        Raises:
            StackRefused: naming the level, the hard rows in conflict, or ``solver.method``.
        """
        now = self.stack_state()
        s = fit_progress(self._s, plan, self.preset.initial_state.s)
        fitted = StackState(now.q, now.qdot_prev, s, now.t)
        check_plan(plan, fitted, self._effective(plan.document), self._plan, now)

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

    def set_solver(self, settings: SolverSettings | None) -> SolverSettings:
        """Run ``settings`` from now on (None: the stack document's); the settings in use."""
        self._override = settings
        self._event("solver_changed", str(settings.to_json() if settings else "the stack's"))
        self._make_solver()
        return self.solver_settings

    def set_solve_budget(self, fraction: float | None) -> None:
        """Each step's solve may take exactly ``fraction`` × Ts of wall time, no floor (None:
        no limit); a hook to force time limits."""
        self.solve_budget, self._solve_floor = fraction, 0.0
        self._make_solver()

    def _set_plan(self, plan: Plan) -> None:
        if plan is not self._versioned:
            self._versioned = plan
            self.version += 1
        self._plan = plan
        self._s = fit_progress(self._s, plan, self.preset.initial_state.s)
        self._make_solver()

    def _effective(self, doc: StackDocument) -> SolverSettings:
        return self._override if self._override is not None else stack_settings(doc)

    def _make_solver(self) -> None:
        settings = self._effective(self._plan.document)
        if self._settings != settings:
            self.solver = Solver.from_settings(settings)
            self._settings = settings
        budget = self.solve_budget
        ts = self._plan.stack.ts
        self.solver.time_limit_s = None if budget is None else max(budget * ts, self._solve_floor)
        primed = self._primed
        if primed is None or primed[0] is not self._plan or primed[1] is not self.solver:
            self.prime()

    def prime(self) -> None:
        """Solve once at the current state, unapplied: the compiled LP and the solver's hot
        start exist before the first step that counts (a cold solve takes ~1 ms)."""
        self._primed = (self._plan, self.solver)
        limit = None if self.solve_budget is None else PRIME_BUDGET * self._plan.stack.ts
        with contextlib.suppress(Exception):  # the step itself will report it
            self.solver.solve(self._plan.stack.fill(self.stack_state()), time_limit_s=limit)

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
        ``keep_stack`` — its stack and timeline. The solver choice stays."""
        start = (self._plan.document.start if keep_stack else None) or self.preset.initial_state
        state = StackState(self.robot.q_from_dict(start.q), None, dict(start.s))
        self.plant.reset(state.q)
        self._t = 0.0
        self._step_index = 0
        self._qdot_prev = np.zeros(self.robot.nv)
        self._s = {k: float(v) for k, v in state.s.items()}
        self._last = None
        self.telemetry.clear()  # no record of before the reset (``total`` keeps counting)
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
        qdot = np.asarray(qdot, dtype=float)
        self.plant.put(np.asarray(q, dtype=float), qdot)
        self._qdot_prev = qdot.copy()
        self._s = {k: float(s.get(k, 0.0)) for k in self._plan.stack.layout.extra}
        self._t = float(t)
        self._last = None

    def _event(self, kind: str, message: str) -> SessionEvent:
        ev = SessionEvent(self._step_index, self._t, kind, message)
        self.events.append(ev)
        self._step_events.append(ev)
        return ev

    # ----------------------------------------------------------------- state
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
    def solver_settings(self) -> SolverSettings:
        """The settings of the solver in use."""
        assert self._settings is not None
        return self._settings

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
        return self.plant.read()

    def stack_state(self) -> StackState:
        """What the stack's rows are built from now: measured q, the last command, progress
        and time."""
        q, _ = self.read_state()
        return StackState(q, self._qdot_prev, self._s, self._t)

    def safe_command(self, qdot_prev: np.ndarray) -> np.ndarray:
        """The previous command brought toward zero by at most ``q̈_max·Ts`` per joint [rad/s]."""
        return brake(qdot_prev, self._plan.rate_limit, self.ts)

    def _safe_stop(
        self, problem: Any, res: SolveResult | None
    ) -> tuple[np.ndarray, HardLevelAnswer | None]:
        """A failed step's x: its hard level closest to the brake, else the brake (and the
        hard-level LP's answer; None when it was not run)."""
        layout = self._plan.stack.layout
        target = np.zeros(layout.n)
        target[: layout.nv] = self.safe_command(self._qdot_prev)
        if problem is None:  # the rows could not be built
            return target, None
        if res is not None and res.status == Status.INFEASIBLE_HARD and res.infeasible_rows:
            # the solver proved it (a conflicting set): no LP can meet the hard level
            return target, HardLevelAnswer(None, False, "the hard level is infeasible", 0.0)
        kept = self._hard_lp
        if kept is None or kept[0] is not self._plan:
            kept = self._hard_lp = (self._plan, HardLevelLP())
        budget = None if self.solve_budget is None else SAFE_STOP_BUDGET * self.ts
        try:
            answer = kept[1].solve(problem, target, time_limit_s=budget)
        except Exception as err:  # never let the loop die
            answer = HardLevelAnswer(None, None, f"{type(err).__name__}: {err}", 0.0)
        return (target if answer.x is None else answer.x), answer

    def _conflict_names(self, res: SolveResult) -> tuple[str, tuple[dict[str, Any], ...]]:
        """The message and named members of an infeasible hard level, once per failure
        streak of a plan (:func:`.safe_stop.name_conflict`)."""
        kept = self._conflict
        if kept is None or kept[0] is not self._plan:
            kept = self._conflict = (self._plan, *name_conflict(self._plan, res))
        return kept[1], kept[2]

    # ----------------------------------------------------------------- the control step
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
            problem = plan.stack.fill_at(q, self._qdot_prev, self._s, self._t)
            res = self.solver.solve(problem)
        except Exception as err:  # never let the loop die
            message = f"{type(err).__name__}: {err}"
        ok = res is not None and res.x is not None
        conflict: tuple[dict[str, Any], ...] = ()
        failure = ""
        if ok:
            x, fallback, satisfiable = res.x, Fallback.NONE, True
            self._conflict = None
        else:
            x, answer = self._safe_stop(problem, res)
            fallback = Fallback.BRAKE if answer is None or answer.x is None else Fallback.HARD_LEVEL
            satisfiable = None if answer is None else answer.feasible
            message = message or (res.message if res is not None else "")
            if res is not None and res.status == Status.INFEASIBLE_HARD:
                message, conflict = self._conflict_names(res)
            self.failures += 1
            status = res.status.value if res is not None else EXCEPTION_STATUS
            why = f": {answer.message}" if answer is not None and answer.x is None else ""
            failure = f"{status}: {message} (safe stop: {fallback.value}{why})"
            self._event("solve_failed", failure)
        events, self._step_events = self._step_events, []
        qdot = x[: layout.nv]
        self.plant.command(qdot)
        t_control = time.perf_counter() - t0
        # Headless runs measure every step: the derived figures go into the one record (the
        # hard violation is then the largest per task; the state they read is the step's).
        derived = self._derived(q, x, qdot, v) if self.measure_every_step and problem else {}
        if derived:
            hard = max(derived["hard_violation_by_task"].values(), default=0.0)
        else:
            hard = plan.stack.hard_violation(x) if problem is not None else 0.0
        self.plant.advance(plan.substeps)
        safe = {"fallback": fallback.value, "hard_satisfiable": satisfiable, "conflict": conflict,
                "failure": failure, "stack_version": self.version}  # fmt: skip
        rec = self._record(res, q, v, x, t_control, t0, events, hard, message, {**derived, **safe})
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

    def _record(
        self, res: SolveResult | None, q: np.ndarray, v: np.ndarray, x: np.ndarray,
        t_control: float, t0: float, events: list[SessionEvent], hard: float, message: str,
        derived: dict[str, Any],
    ) -> StepRecord:  # fmt: skip
        return records.step_record(
            res=res, plan=self._plan, step=self._step_index, t=self._t, progress=self._s,
            q=q, v=v, x=x, arm_v=self._arm_v, segment=self.segment, t_control=t_control,
            t0=t0, events="; ".join(f"{e.kind}: {e.message}" for e in events), hard=hard,
            message=message, derived=derived,
        )  # fmt: skip

    def lp_pattern(self) -> dict[str, Any] | None:
        """The compiled LP of the last step: shape, non-zeros, the level of each row and
        whether it is active at the applied answer (None before the first solve, or when the
        method has no compiled LP).

        ``row_level``: −1 for a hard row, ``k`` for a row of LP level ``k``, ``p + k`` for the
        sum row of level ``k``. ``row_state``: ``violated`` (outside its bounds), ``tight`` (at
        a bound) or ``free``.
        """
        el = self.solver.compiled_lp
        if el is None or self._last is None:
            return None
        return records.lp_pattern(el, self._last[2])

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
        return records.derived_figures(self.robot, self.plant, self._plan, q, x, qdot, v)

    def run(self, steps: int) -> list[StepRecord]:
        """``steps`` control steps back to back (as fast as possible)."""
        return [self.step() for _ in range(steps)]
