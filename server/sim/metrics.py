"""Metrics of a run (what ``taskstack run --metrics`` writes) from its telemetry records.

Timing vocabulary (all per control step, medians and 99th percentiles in µs):

* ``step_time_us`` — the whole control step: read q/q̇ from MuJoCo, kinematics, rows, solve,
  command, telemetry, and the physics (``mj_step`` × ts/timestep);
* ``control_time_us`` — the controller only: read q → command written (no physics);
* ``solve_wall_time_us`` — the whole ``Solver.solve`` call (elastic model build, every LP/QP
  solve of the step incl. verification/test solves, extraction);
* ``solve_time_us`` — time inside the HiGHS ``run`` / QP ``solve`` calls, or in the
  kept-basis check that answered an LP solve instead of a run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from taskstack.server.sim.session import EXCEPTION_STATUS
from taskstack.server.sim.telemetry import StepRecord
from taskstack.tolerances import HARD_LEVEL_APPLIED


@dataclass(frozen=True)
class Percentiles:
    """Median and 99th percentile [µs]."""

    median: float
    p99: float


@dataclass(frozen=True)
class LevelMetrics:
    """Violation of one level over the steps it was in the stack (task units)."""

    name: str
    violation_mean: float
    violation_max: float
    steps: int


@dataclass(frozen=True)
class Metrics:
    """The metrics JSON of one run (see the module docstring for the times)."""

    preset: str
    steps: int
    steps_planned: int  # steps asked for; more than ``steps`` when the run was cut short
    truncated: bool  # stopped early (wall-time budget)
    ts: float  # [s]
    duration_s: float  # simulated [s]
    wall_time_s: float  # whole run [s]
    real_time_factor: float  # simulated / wall (> 1: faster than real time)
    method: str
    regularization: str
    step_time_us: Percentiles
    control_time_us: Percentiles
    solve_wall_time_us: Percentiles
    solve_time_us: Percentiles  # steps where the solver answered (failed solves included)
    solves_mean: float  # LP/QP solves per step (adaptive test solves included)
    joints_actuated_mean: float  # arm joints with |q̇_cmd| ≥ JOINT_ACTUATED, mean over steps
    levels: tuple[LevelMetrics, ...]
    hard_violation_max: float  # hard rows at the applied command, solved steps (rad, rad/s, –)
    hard_violation_by_task: dict[str, float]  # the same per hard task
    hard_violation_max_failed_steps: float  # the same over failed (safe-stop) steps
    # per fallback (none / hard_level / brake): the steps that applied it and their max hard
    # violation (the solved steps' figure is hard_violation_max)
    fallback_steps: dict[str, int]
    hard_violation_max_by_fallback: dict[str, float]
    # applied commands off the hard level by more than HARD_LEVEL_APPLIED although it was not
    # known infeasible at that state (every step's; a safe stop that should have held it)
    hard_level_misses: int
    joint_limit_violation_max: float  # measured q outside the joint ranges [rad]
    velocity_command_max: float  # max |q̇_cmd| [rad/s]
    acceleration_command_max: float  # max |Δq̇_cmd|/ts [rad/s²] (first step from rest included)
    progress_final: dict[str, float]
    min_distance: float | None  # [m] over every collision pair and step
    min_distance_by_pair: dict[str, float]
    failures: int  # steps whose solve gave no x (safe stop applied)
    failure_statuses: dict[str, int]

    def to_json(self) -> dict[str, Any]:
        def clean(v: Any) -> Any:
            if isinstance(v, float):
                return v if np.isfinite(v) else None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, list | tuple):
                return [clean(x) for x in v]
            return v

        return clean(asdict(self))


def _pct(values: Sequence[float]) -> Percentiles:
    if not values:
        return Percentiles(float("nan"), float("nan"))
    a = np.asarray(values, dtype=float) * 1e6
    return Percentiles(float(np.median(a)), float(np.percentile(a, 99)))


def _max(values: Sequence[float]) -> float:
    return float(max(values)) if values else 0.0


def compute_metrics(
    records: Sequence[StepRecord],
    *,
    preset: str,
    method: str,
    regularization: str,
    ts: float,
    wall_time_s: float,
    steps_planned: int | None = None,
) -> Metrics:
    """Aggregate the records of one run.

    Args:
        records: telemetry, oldest first (the whole run).
        preset: a label of what was run.
        method, regularization: the solver used.
        ts: control period [s].
        wall_time_s: wall time of the whole run [s].
        steps_planned: steps the run should have had (default: ``len(records)``).
    """
    n = len(records)
    ok = [r for r in records if r.ok]
    failed = [r for r in records if not r.ok]
    timed = [r for r in records if r.status != EXCEPTION_STATUS]  # the solver answered
    per_level: dict[str, list[float]] = {}
    for r in ok:
        for name, v in zip(r.level_names, r.violations, strict=True):
            per_level.setdefault(name, []).append(v)
    levels = tuple(
        LevelMetrics(name, float(np.mean(vs)), float(np.max(vs)), len(vs))
        for name, vs in per_level.items()
    )
    by_task: dict[str, float] = {}
    for r in ok:
        for k, v in r.hard_violation_by_task.items():
            by_task[k] = max(by_task.get(k, 0.0), v)
    by_pair: dict[str, float] = {}
    for r in records:
        for k, d in r.distances.items():
            by_pair[k] = min(by_pair.get(k, np.inf), d)
    statuses: dict[str, int] = {}
    for r in failed:
        statuses[r.status] = statuses.get(r.status, 0) + 1
    kinds: dict[str, list[float]] = {}
    for r in records:
        kinds.setdefault(r.fallback, []).append(r.hard_violation)
    misses = sum(1 for r in records if r.hard_satisfiable is not False
                 and not r.hard_violation <= HARD_LEVEL_APPLIED)  # fmt: skip
    qd = np.array([r.qdot_cmd for r in records]) if n else np.zeros((0, 0))
    acc = 0.0
    if n:
        prev = np.vstack([np.zeros((1, qd.shape[1])), qd[:-1]])
        acc = float(np.abs(qd - prev).max() / ts)
    sim = n * ts
    last = records[-1] if n else None
    final = {}
    if last is not None:
        final = {k: s + ts * last.progress_rate.get(k, 0.0) for k, s in last.progress.items()}
    return Metrics(
        preset=preset,
        steps=n,
        steps_planned=n if steps_planned is None else steps_planned,
        truncated=steps_planned is not None and n < steps_planned,
        ts=ts,
        duration_s=sim,
        wall_time_s=wall_time_s,
        real_time_factor=sim / wall_time_s if wall_time_s > 0 else float("inf"),
        method=method,
        regularization=regularization,
        step_time_us=_pct([r.step_time_s for r in records]),
        control_time_us=_pct([r.control_time_s for r in records]),
        solve_wall_time_us=_pct([r.solve_wall_time_s for r in timed]),
        solve_time_us=_pct([r.solver_time_s for r in timed]),
        solves_mean=float(np.mean([r.solves for r in records])) if n else 0.0,
        joints_actuated_mean=float(np.mean([r.joints_actuated for r in records])) if n else 0.0,
        levels=levels,
        hard_violation_max=_max([r.hard_violation for r in ok]),
        hard_violation_by_task=by_task,
        hard_violation_max_failed_steps=_max([r.hard_violation for r in failed]),
        fallback_steps={k: len(v) for k, v in kinds.items()},
        hard_violation_max_by_fallback={k: _max(v) for k, v in kinds.items()},
        hard_level_misses=misses,
        joint_limit_violation_max=_max([r.joint_limit_violation for r in records]),
        velocity_command_max=float(np.abs(qd).max()) if n else 0.0,
        acceleration_command_max=acc,
        progress_final=final,
        min_distance=min(by_pair.values()) if by_pair else None,
        min_distance_by_pair=by_pair,
        failures=len(failed),
        failure_statuses=statuses,
    )
