"""Telemetry glue of a :class:`~taskstack.server.sim.session.Session`: step records, the
derived figures of a step (distances, frame velocities, hard violation per task, joint-limit
excess) and the sparsity pattern of the last step's LP — plain functions of what a step read
and decided, so the session's step stays the control loop and nothing else.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.result import SolveResult
from taskstack.server.sim.plan import Plan
from taskstack.server.sim.telemetry import StepRecord
from taskstack.tolerances import JOINT_ACTUATED, ROW_TIGHT_TOL

if TYPE_CHECKING:
    from taskstack.robot import Robot
    from taskstack.server.sim.plant import Plant

EXCEPTION_STATUS = "exception"  # a solve (or row build) raised


def derived_figures(
    robot: Robot, plant: Plant, plan: Plan, q: np.ndarray, x: np.ndarray, qdot: np.ndarray,
    v: np.ndarray,
) -> dict[str, Any]:  # fmt: skip
    """The derived fields of a step's record at ``q`` [rad], answer ``x``, command ``qdot``
    and measured ``v`` [rad/s] (the robot's kinematics are brought to ``q``)."""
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
    return {
        "distances": dist, "frame_velocity_cmd": v_cmd, "frame_velocity_meas": v_meas,
        "hard_violation_by_task": plan.stack.hard_violation_by_task(x),
        "joint_limit_violation": plant.joint_limit_excess(q), "measured": True,
    }  # fmt: skip


def step_record(
    *,
    res: SolveResult | None,
    plan: Plan,
    step: int,
    t: float,
    progress: dict[str, float],
    q: np.ndarray,
    v: np.ndarray,
    x: np.ndarray,
    arm_v: np.ndarray,
    segment: int,
    t_control: float,
    t0: float,
    events: str,
    hard: float,
    message: str,
    derived: dict[str, Any],
) -> StepRecord:
    """The record of one step (``t0``: its ``perf_counter`` start; ``events`` joined)."""
    ok = res is not None and res.x is not None
    layout = plan.stack.layout
    nv = layout.nv
    qdot = x[:nv]
    names = res.level_names if res is not None else tuple(plan.stack.level_names)
    viol = res.violations if res is not None else tuple(float("nan") for _ in names)
    return StepRecord(
        step=step,
        t=t,
        q=q,
        qdot_meas=v,
        qdot_cmd=qdot,
        progress=dict(progress),
        progress_rate=dict(zip(layout.extra, x[nv:].tolist(), strict=True)),
        level_names=names,
        violations=viol,
        joints_actuated=int(np.count_nonzero(np.abs(qdot[arm_v]) >= JOINT_ACTUATED)),
        status=res.status.value if res is not None else EXCEPTION_STATUS,
        ok=ok,
        solver_time_s=res.solver_time_s if res is not None else 0.0,
        solve_wall_time_s=res.wall_time_s if res is not None else 0.0,
        control_time_s=t_control,
        step_time_s=time.perf_counter() - t0,
        hard_violation=hard,
        segment=segment,
        event=events if events else ("" if ok else message),
        solves=res.solves if res is not None else 0,
        verification=None if res is None or res.verification is None else res.verification.value,
        **derived,
    )


def lp_pattern(el: ElasticLP, x: np.ndarray) -> dict[str, Any]:
    """The compiled LP ``el``: shape, non-zeros, the level of each row and whether it is
    active at the answer ``x`` (see ``Session.lp_pattern``)."""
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
