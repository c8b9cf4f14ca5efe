"""Per-step telemetry of a simulation session and its ring buffer.

One :class:`StepRecord` per control step (frozen, numpy arrays made read-only). Units:
time [s], joint positions [rad], joint velocities [rad/s], task-frame velocities [m/s],
distances [m], progress [–], violations in the task's own units (as the core reports them:
m/s for Cartesian rows, rad/s for joint-velocity rows, 1/s for progress-rate rows; the
regularisation entry is ``‖x‖₁`` for ℓ1 or ``½‖x‖²`` for ℓ2).
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from taskstack.tolerances import HARD_LEVEL_APPLIED


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class StepRecord:
    """What happened in one control step.

    Attributes:
        step: index of the control step (0 = first).
        t: simulated time at the start of the step [s].
        q: joint positions read from MuJoCo, robot (Pinocchio) order [rad].
        qdot_meas: joint velocities read from MuJoCo [rad/s].
        qdot_cmd: joint velocities commanded for this step [rad/s].
        progress: progress values at the start of the step ``{name: s}`` [–].
        progress_rate: progress rates commanded ``{name: ṡ}`` [1/s].
        level_names: names of the relaxable levels (+ ``regularization``).
        violations: ℓ1 violation per level at the solution, task units (NaN if no solution).
        joints_actuated: arm joints with ``|q̇_cmd| ≥ JOINT_ACTUATED``.
        status: the solve status (``optimal``, ``infeasible_hard``, …, ``exception``).
        ok: True when the solver's ``x`` was applied; False when the safe stop was.
        solver_time_s: time inside the LP/QP solver calls [s].
        solve_wall_time_s: whole ``Solver.solve`` call [s].
        control_time_s: read q → kinematics → rows → solve → command written [s].
        step_time_s: the whole step, physics (``mj_step`` × substeps) and telemetry included
            (the derived figures too when every step is measured, as headless) [s].
        distances: ``{"a–b": ‖p_a − p_b‖}`` of every collision pair of the stack [m].
        frame_velocity_cmd: linear velocity of each task frame implied by ``q̇_cmd``, world
            axes [m/s].
        frame_velocity_meas: the same from the measured ``q̇`` [m/s].
        hard_violation: max violation of the hard level at the applied command: joint and
            progress limits as bounds on x (rad/s, 1/s), other hard rows in their units.
        hard_violation_by_task: the same per hard task (a derived figure).
        joint_limit_violation: how far the measured ``q`` lies outside the joint ranges [rad].
        segment: timeline segment index (0 without a timeline).
        event: what else happened (stack/solver change, failure message), or ``""``.
        solves: LP/QP solves of the step (adaptive WLP's test solves included).
        verification: how adaptive WLP knows the step is lexicographically optimal
            (``verified``, ``corrected``, ``slp_fallback``); None for other methods.
        measured: the derived figures (``distances``, ``frame_velocity_*``,
            ``hard_violation_by_task``, ``joint_limit_violation``) are filled in; a live loop
            computes them only for the records it publishes (``Session.measured``).
        fallback: which command was applied: ``none`` (the solver's), ``hard_level`` (a
            failed step's hard level solved alone, closest to the brake) or ``brake``
            (:mod:`taskstack.server.sim.safe_stop`).
        hard_satisfiable: the hard level could be met at this step's state (True when
            solved or when the hard-level fallback found a command; False when infeasible;
            None when unknown: the rows could not be built or the fallback's LP failed).
        conflict: an infeasible hard level's members, ``{task, row, joint, message}``
            (named by task and joint; the same for every step of a failure streak).
        failure: why the solve failed — status, message, the safe stop that acted — as its
            ``solve_failed`` event says it (``""`` when solved).
        stack_version: the version of the stack this step ran (the session's count of the
            stacks that came into force; the live loop's stack version).
    """

    step: int
    t: float
    q: np.ndarray
    qdot_meas: np.ndarray
    qdot_cmd: np.ndarray
    progress: dict[str, float]
    progress_rate: dict[str, float]
    level_names: tuple[str, ...]
    violations: tuple[float, ...]
    joints_actuated: int
    status: str
    ok: bool
    solver_time_s: float
    solve_wall_time_s: float
    control_time_s: float
    step_time_s: float
    distances: dict[str, float] = field(default_factory=dict)
    frame_velocity_cmd: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    frame_velocity_meas: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    hard_violation: float = 0.0
    hard_violation_by_task: dict[str, float] = field(default_factory=dict)
    joint_limit_violation: float = 0.0
    segment: int = 0
    event: str = ""
    solves: int = 0  # LP/QP solves of the step (adaptive test solves included)
    verification: str | None = None  # adaptive WLP: verified / corrected / slp_fallback
    measured: bool = False
    fallback: str = "none"
    hard_satisfiable: bool | None = None
    conflict: tuple[dict[str, Any], ...] = ()
    failure: str = ""
    stack_version: int = 0

    def __post_init__(self) -> None:
        for name in ("q", "qdot_meas", "qdot_cmd"):
            a = getattr(self, name)
            if a.flags.writeable:
                object.__setattr__(self, name, _frozen(a))

    @property
    def min_distance(self) -> float | None:
        """Smallest collision-pair distance of the step [m] (None without a pair)."""
        return min(self.distances.values()) if self.distances else None

    def to_json(self) -> dict:
        """JSON-ready dict (NaN → None)."""

        def num(v: float) -> float | None:
            return float(v) if np.isfinite(v) else None

        return {
            "step": self.step,
            "t": self.t,
            "q": [float(v) for v in self.q],
            "qdot_meas": [float(v) for v in self.qdot_meas],
            "qdot_cmd": [float(v) for v in self.qdot_cmd],
            "progress": dict(self.progress),
            "progress_rate": dict(self.progress_rate),
            "levels": list(self.level_names),
            "violations": [num(v) for v in self.violations],
            "joints_actuated": self.joints_actuated,
            "status": self.status,
            "ok": self.ok,
            "solver_time_s": self.solver_time_s,
            "solve_wall_time_s": self.solve_wall_time_s,
            "control_time_s": self.control_time_s,
            "step_time_s": self.step_time_s,
            "distances": dict(self.distances),
            "frame_velocity_cmd": {k: list(v) for k, v in self.frame_velocity_cmd.items()},
            "frame_velocity_meas": {k: list(v) for k, v in self.frame_velocity_meas.items()},
            "hard_violation": num(self.hard_violation),
            "hard_violation_by_task": {k: num(v) for k, v in self.hard_violation_by_task.items()},
            "joint_limit_violation": self.joint_limit_violation,
            "segment": self.segment,
            "event": self.event,
            "solves": self.solves,
            "verification": self.verification,
            "measured": self.measured,
            "fallback": self.fallback,
            "hard_satisfiable": self.hard_satisfiable,
            "conflict": [dict(c) for c in self.conflict],
            "failure": self.failure,
            "stack_version": self.stack_version,
        }


@dataclass(frozen=True)
class AppliedFigures:
    """The commands applied with one fallback (``none``, ``hard_level``, ``brake``)."""

    steps: int
    hard_violation_max: float  # max hard violation at the applied command (StepRecord's)
    misses: int  # off the hard level by > HARD_LEVEL_APPLIED, not known infeasible there


class AppliedTally:
    """Every applied command counted by fallback (what the soak holds to its target)."""

    def __init__(self) -> None:
        self._figures: dict[str, list[float]] = {}  # fallback → [steps, max violation, misses]

    def add(self, rec: StepRecord) -> None:
        f = self._figures.setdefault(rec.fallback, [0, 0.0, 0])
        f[0] += 1
        v = rec.hard_violation
        f[1] = max(f[1], v) if v == v else f[1]  # (NaN: no x to measure)
        f[2] += rec.hard_satisfiable is not False and not v <= HARD_LEVEL_APPLIED

    def figures(self) -> dict[str, AppliedFigures]:
        return {k: AppliedFigures(int(n), float(v), int(m))
                for k, (n, v, m) in self._figures.items()}  # fmt: skip


class TelemetryBuffer:
    """Thread-safe ring buffer of the last ``capacity`` step records.

    ``total`` counts every record ever appended (also those the ring has dropped).
    """

    def __init__(self, capacity: int = 10_000) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be ≥ 1, got {capacity}")
        self._ring: deque[StepRecord] = deque(maxlen=capacity)
        self._lock = threading.Lock()
        self.total = 0

    @property
    def capacity(self) -> int:
        return int(self._ring.maxlen or 0)

    def append(self, record: StepRecord) -> None:
        with self._lock:
            self._ring.append(record)
            self.total += 1

    def snapshot(self, last: int | None = None) -> list[StepRecord]:
        """A copy of the buffered records, oldest first (only the ``last`` ones if given)."""
        with self._lock:
            items = list(self._ring)
        return items if last is None else items[-last:]

    def latest(self) -> StepRecord | None:
        with self._lock:
            return self._ring[-1] if self._ring else None

    def clear(self) -> None:
        with self._lock:
            self._ring.clear()

    def __len__(self) -> int:
        with self._lock:
            return len(self._ring)
