"""Dual-arm assembly, 5 s headless with WLP-ℓ1: the letter's behaviour, from the metrics."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.server.sim.headless import run_preset

from tests.server.sim.conftest import A_MAX, CLEARANCE, TOL_HARD, V_MAX, max_rate


@pytest.fixture(scope="module")
def run(dual_arm):
    return run_preset(dual_arm, solver=SolverSettings(Method.WLP, Regularization.L1))


def test_runs_the_whole_duration_without_failure(run):
    m = run.metrics
    assert m.steps == 1000 and m.ts == pytest.approx(0.005)
    assert m.failures == 0, m.failure_statuses
    assert m.method == "wlp" and m.regularization == "l1"


def test_no_hard_limit_violation(run):
    m = run.metrics
    assert m.hard_violation_max <= TOL_HARD, m.hard_violation_by_task
    assert set(m.hard_violation_by_task) >= {"velocity_limits", "acceleration_limits",
                                             "position_limits"}  # fmt: skip
    assert m.joint_limit_violation_max <= 1e-9  # measured q inside the MuJoCo/robot ranges
    assert m.velocity_command_max <= V_MAX + TOL_HARD
    qdot = np.array([r.qdot_cmd for r in run.records])
    assert max_rate(qdot, m.ts) <= A_MAX * (1 + 1e-6)
    assert m.acceleration_command_max <= A_MAX * (1 + 1e-6)  # from rest included


def test_clearance_kept(run):
    assert run.metrics.min_distance is not None
    assert run.metrics.min_distance >= CLEARANCE - 1e-3


def test_left_arm_reaches_its_goal(run):
    s_left = np.array([r.progress["s_left"] for r in run.records])
    assert run.metrics.progress_final["s_left"] == pytest.approx(1.0, abs=1e-3)
    t_goal = run.records[int(np.argmax(s_left >= 0.999))].t
    assert 3.5 <= t_goal <= 4.5  # letter: about 4 s (rate 0.25/s)


def test_right_arm_yields_backs_off_and_waits(run):
    s_right = np.array([r.progress["s_right"] for r in run.records])
    d = np.array([r.min_distance for r in run.records])
    peak = s_right.max()
    final = run.metrics.progress_final["s_right"]
    assert 0.4 <= peak <= 0.8  # letter ≈ 0.6
    assert final <= peak - 0.1  # backed off (letter ≈ 0.33)
    assert 0.2 <= final <= 0.45
    assert np.all(np.abs(d[-100:] - CLEARANCE) <= 1e-3)  # waits at the clearance


def test_sparse_joint_use(run):
    assert run.metrics.joints_actuated_mean <= 10.5  # letter WLP-ℓ1 9.83


def test_telemetry_fields(run):
    r = run.records[10]
    assert r.q.shape == r.qdot_cmd.shape == r.qdot_meas.shape == (15,)
    assert r.level_names[-1] == "regularization"
    assert len(r.violations) == len(r.level_names)
    assert set(r.distances) == {"left_flange–right_flange"}
    assert set(r.frame_velocity_cmd) >= {"left_flange", "right_flange"}
    assert 0 <= r.joints_actuated <= 14
    assert r.solver_time_s <= r.solve_wall_time_s <= r.control_time_s <= r.step_time_s
    assert len(run.arm_joints) == 14 and "turntable" not in run.arm_joints
