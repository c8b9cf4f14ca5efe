"""Collision avoidance: sign conventions and the zero-distance case."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.stack.collision import ZERO_DISTANCE, CollisionAvoidanceTask, distance_normal
from taskstack.stack.context import Context, StackState, VariableLayout

ROBOT = Robot.from_mjcf(models.dual_iiwa_path())
LAYOUT = VariableLayout(ROBOT.nv)


def test_zero_distance_uses_the_fallback_normal() -> None:
    p = np.array([0.1, 0.2, 0.3])
    fallback = np.array([0.0, 1.0, 0.0])
    dist, n = distance_normal(p, p + 0.1 * ZERO_DISTANCE, fallback)
    assert dist < ZERO_DISTANCE
    np.testing.assert_array_equal(n, fallback)
    dist, n = distance_normal(p, p - np.array([0.0, 0.0, 0.5]), fallback)
    assert dist == 0.5
    np.testing.assert_allclose(n, [0, 0, 1])


def test_row_pushes_apart_when_too_close() -> None:
    """At q = 0 the flanges are 0.3 m apart along y; with d_min = 0.4, d = +0.1 > 0 (violated)."""
    task = CollisionAvoidanceTask("c", ROBOT, LAYOUT, "left_flange", "right_flange", 0.4, 5.0)
    ctx = Context.create(ROBOT, LAYOUT, StackState(np.zeros(15)), 0.005)
    np.testing.assert_allclose(task.compute_error(ctx), [0.1])
    rows = task.compute_rows(ctx)
    assert rows.ub[0] == pytest.approx(-0.5) and rows.lb[0] == -np.inf
    # x = 0 violates the row (the frames must separate); separating motion satisfies it
    assert rows.A @ np.zeros(LAYOUT.n) > rows.ub
    iv = ROBOT.joint_velocity_index("left_joint1")
    x = np.zeros(LAYOUT.n)
    x[iv] = 1.0  # rotating left joint 1 at q = 0 does not move the flange (on the axis)
    assert abs((rows.A @ x)[0]) < 1e-12
    # with joints 1 at π/2, joint 2 tilts each arm along ±y: away from the other arm
    q = np.zeros(15)
    q[ROBOT.joint_position_index("left_joint1")] = np.pi / 2
    q[ROBOT.joint_position_index("right_joint1")] = np.pi / 2
    rows = task.compute_rows(Context.create(ROBOT, LAYOUT, StackState(q), 0.005))
    x = np.zeros(LAYOUT.n)
    x[ROBOT.joint_velocity_index("left_joint2")] = -1.0  # left flange towards −y
    x[ROBOT.joint_velocity_index("right_joint2")] = 1.0  # right flange towards +y
    height = 1.306 - 0.36  # [m] lever arm of joint 2 (J2 → mechanical flange at q = 0)
    assert (rows.A @ x)[0] == pytest.approx(-2 * height)  # ḋ = −(ḋist) < 0: separating
