"""A scene cell: the headless run of ``taskstack run --headless`` and its metrics as one row.

The run goes through :func:`taskstack.server.sim.headless.run_preset` with the solver that
:func:`taskstack.server.sim.session.stack_settings` chooses from the document and the
overrides — the CLI's own path. The row flattens :class:`taskstack.server.sim.metrics.Metrics`
and adds what a sweep compares and the metrics JSON leaves out: per-level violation p95 and
solve-time p95. Column names: ``<metric>`` or ``<metric>.<level|task|status|variable>``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from taskstack.server.sim.headless import HeadlessRun, run_preset
from taskstack.server.sim.session import EXCEPTION_STATUS, stack_settings
from taskstack.server.sweep.perturb import cell_preset

OVERRIDES = ("method", "regularization", "qp_backend", "gamma")  # solver axes (as the CLI's)


def _us(values: list[float], q: float) -> float | None:
    return float(np.percentile(np.asarray(values) * 1e6, q)) if values else None


def metrics_row(run: HeadlessRun) -> dict[str, Any]:
    """The flat metrics of one run (floats, ints, strings; None where undefined)."""
    m = run.metrics
    timed = [r for r in run.records if r.status != EXCEPTION_STATUS]
    solve = [r.solver_time_s for r in timed]
    row: dict[str, Any] = {
        "method": m.method, "regularization": m.regularization,
        "steps": m.steps, "truncated": m.truncated, "duration_s": m.duration_s,
        "wall_time_s": m.wall_time_s, "real_time_factor": m.real_time_factor,
        "step_time_us_p50": m.step_time_us.median, "step_time_us_p99": m.step_time_us.p99,
        "solve_time_us_p50": _us(solve, 50), "solve_time_us_p95": _us(solve, 95),
        "solve_time_us_p99": _us(solve, 99),
        "solve_wall_time_us_p50": m.solve_wall_time_us.median,
        "solve_wall_time_us_p99": m.solve_wall_time_us.p99,
        "solves_mean": m.solves_mean, "joints_actuated_mean": m.joints_actuated_mean,
        "hard_violation_max": m.hard_violation_max,
        "hard_violation_max_failed_steps": m.hard_violation_max_failed_steps,
        "hard_level_misses": m.hard_level_misses,
        "joint_limit_violation_max": m.joint_limit_violation_max,
        "velocity_command_max": m.velocity_command_max,
        "acceleration_command_max": m.acceleration_command_max,
        "min_distance": m.min_distance,
        "failures": m.failures,
    }  # fmt: skip
    per_level: dict[str, list[float]] = {}
    for r in run.records:
        if r.ok:
            for name, v in zip(r.level_names, r.violations, strict=True):
                per_level.setdefault(name, []).append(v)
    for lvl in m.levels:
        row[f"violation_mean.{lvl.name}"] = lvl.violation_mean
        row[f"violation_p95.{lvl.name}"] = float(np.percentile(per_level[lvl.name], 95))
        row[f"violation_max.{lvl.name}"] = lvl.violation_max
    for var, s in m.progress_final.items():
        row[f"progress.{var}"] = s
    for status, n in m.failure_statuses.items():
        row[f"failures.{status}"] = n
    for kind, n in m.fallback_steps.items():
        row[f"fallback_steps.{kind}"] = n
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in row.items()}


def run_scene_cell(cell: dict[str, Any]) -> dict[str, Any]:
    """Run one scene cell; its metrics (``status`` timeout when the cell's budget cut it).

    Raises:
        SessionError, StackRefused, ValueError: the cell cannot run (recorded as ``error``).
    """
    axes, job = cell["axes"], cell["job"]
    preset = cell_preset(job, axes)
    solver = stack_settings(preset.stack, **{k: axes.get(k) for k in OVERRIDES})
    run = run_preset(preset, duration=axes.get("duration"), solver=solver,
                     label=str(axes["target"]), max_wall_s=float(job["timeout_s"]))  # fmt: skip
    row = metrics_row(run)
    if run.metrics.truncated:
        row["status"] = "timeout"
        row["message"] = f"cut at {run.metrics.steps}/{run.metrics.steps_planned} steps"
    return row


__all__ = ["metrics_row", "run_scene_cell"]
