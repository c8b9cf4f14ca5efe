"""Joint position limits with braking: a joint racing toward its limit stops in time."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, StackState, VariableLayout
from taskstack.stack.joint_position_limit import JointPositionLimitSpec

ROBOT = Robot.from_mjcf(models.dual_iiwa_path())
LAYOUT = VariableLayout(ROBOT.nv, ())
TS = 0.005  # [s]
A_MAX = 2.618  # [rad/s²]
JOINT = "left_joint4"


def drive_at_the_limit(brake: float | None, v0: float) -> tuple[int, float]:
    """Command the largest q̇ the hard rows allow, rate-limited by A_MAX, toward q_max.

    Returns:
        The number of steps whose box (position rows ∩ rate bound) was empty, and the
        largest overshoot past q_max [rad].
    """
    spec = JointPositionLimitSpec(name="pos", type="joint_position_limit", joints=[JOINT],
                                  brake_acceleration=brake)  # fmt: skip
    task = spec.make(ROBOT, LAYOUT)
    i = ROBOT.joint_velocity_index(JOINT)
    q = np.zeros(ROBOT.nq)
    q[i] = ROBOT.q_max[i] - 0.5  # [rad] from the limit
    v = v0
    empty, overshoot = 0, 0.0
    for _ in range(2000):
        rows = task.compute_rows(Context.create(ROBOT, LAYOUT, StackState(q=q), TS))
        hi = rows.ub[0] / TS  # [rad/s] from Ts·q̇ ≤ ub
        lo = rows.lb[0] / TS
        lo_rate, hi_rate = v - A_MAX * TS, v + A_MAX * TS
        if max(lo, lo_rate) > min(hi, hi_rate) + 1e-12:
            empty += 1
            v = max(lo_rate, min(v, hi_rate))  # safe stop: decelerate as hard as allowed
        else:
            v = min(hi, hi_rate)
        q[i] += TS * v
        overshoot = max(overshoot, q[i] - ROBOT.q_max[i])
    return empty, overshoot


@pytest.mark.parametrize("v0", [0.5, 0.87])  # [rad/s], 0.87 ≈ 50°/s
def test_braking_rows_stay_feasible_and_stop_at_the_limit(v0: float) -> None:
    empty, overshoot = drive_at_the_limit(A_MAX, v0)
    assert empty == 0
    assert overshoot <= 1e-9


def test_without_braking_the_one_step_rows_run_into_the_rate_bound() -> None:
    """The letter's rows alone: infeasible steps before the limit (why braking exists)."""
    empty, _ = drive_at_the_limit(None, 0.87)
    assert empty > 0
