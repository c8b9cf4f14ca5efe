"""The dual-arm assembly preset: the letter's Table II counts and the re-solved start pose."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.presets import load_preset
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.stack import StackState, compile_stack

START_POSE_TOL = 1e-6  # [m] and [–] (flange z vs −z)
PATH_STARTS = {"left_flange": (0.3, -0.24, 0.4), "right_flange": (0.3, 0.54, 0.4)}  # [m]

PRESET = load_preset("dual_arm_assembly")
ROBOT = PRESET.make_robot()
COMPILED = compile_stack(PRESET.stack, ROBOT)


def problem_at_start() -> HierarchicalProblem:
    return COMPILED.problem(PRESET.initial_state_for(ROBOT))


def is_equality(rows: Rows) -> np.ndarray:
    return np.isfinite(rows.lb) & (rows.lb == rows.ub)


def test_seventeen_variables_in_model_order() -> None:
    assert COMPILED.layout.n == 17
    assert ROBOT.joint_names[0] == "turntable"
    assert ROBOT.joint_names[1:8] == [f"left_joint{i}" for i in range(1, 8)]
    assert ROBOT.joint_names[8:] == [f"right_joint{i}" for i in range(1, 8)]
    assert COMPILED.layout.extra == ("s_left", "s_right")


def test_hard_level_has_46_inequality_rows() -> None:
    p = problem_at_start()
    assert p.hard.m == 46
    assert not is_equality(p.hard).any()
    counts = {t.name: t.m for t in COMPILED.hard.tasks}
    assert counts == {
        "velocity_limits": 15,
        "acceleration_limits": 15,
        "position_limits": 14,
        "progress_left_bounds": 1,
        "progress_right_bounds": 1,
    }


def test_five_levels_twelve_equalities_and_l1_regularisation() -> None:
    p = problem_at_start()
    assert 1 + len(p.levels) == 5
    assert p.level_names == [
        "vertical_tools_and_collision",
        "paths",
        "left_progress",
        "right_progress",
    ]
    assert [lvl.rows.m for lvl in p.levels] == [5, 6, 1, 1]
    eq = [int(is_equality(lvl.rows).sum()) for lvl in p.levels]
    assert eq == [4, 6, 1, 1] and sum(eq) == 12
    collision = p.levels[0].rows
    assert np.isneginf(collision.lb[4]) and np.isfinite(collision.ub[4])
    assert PRESET.stack.solver.regularization == "l1"
    assert PRESET.stack.solver.ts == 0.005


def test_start_pose_puts_both_flanges_down_at_the_path_starts() -> None:
    state = PRESET.initial_state_for(ROBOT)
    ROBOT.update(state.q)
    for frame, point in PATH_STARTS.items():
        np.testing.assert_allclose(ROBOT.frame_position(frame), point, atol=START_POSE_TOL)
        np.testing.assert_allclose(
            ROBOT.frame_rotation(frame)[:, 2], [0, 0, -1], atol=START_POSE_TOL
        )
    assert state.q[ROBOT.joint_position_index("turntable")] == 0.0
    # the start is inside the joint limits and zero velocity satisfies every hard row
    p = problem_at_start()
    assert p.hard_violation(np.zeros(17)) == 0.0
    # on the path at s = 0, the path rows are met by x = 0 (error ≈ 0)
    np.testing.assert_allclose(p.levels[1].rows.lb, 0.0, atol=START_POSE_TOL)


def elbow_angle_for(point: np.ndarray, frame_above_wrist: float) -> float:
    """|q4| [rad] that puts a frame ``frame_above_wrist`` below J6 at ``point``, pointing down."""
    shoulder = np.array([0.0, 0.0, models.IIWA_D1])  # left base at the origin
    wrist = point + np.array([0.0, 0.0, frame_above_wrist])
    dist = np.linalg.norm(wrist - shoulder)
    d3, d5 = models.IIWA_D3, models.IIWA_D5
    return float(np.pi - np.arccos((d3**2 + d5**2 - dist**2) / (2 * d3 * d5)))


def test_why_the_task_frame_is_the_mechanical_flange() -> None:
    """The joint-7 frame at A (tool down) needs |q4| beyond the limit; the flange at A does not."""
    a_left = np.array(PATH_STARTS["left_flange"])
    limit = models.IIWA_JOINT_LIMITS[3]
    assert elbow_angle_for(a_left, models.IIWA_J7) > limit + 0.02
    q4 = elbow_angle_for(a_left, models.IIWA_FLANGE)
    assert q4 < limit
    state = PRESET.initial_state_for(ROBOT)
    assert abs(state.q[ROBOT.joint_position_index("left_joint4")]) == pytest.approx(q4, abs=1e-9)


def test_clearance_conflict_is_built_in() -> None:
    """End points 0.1 m apart, clearance 0.3 m: both arms cannot finish."""
    ends = {t.name: np.array(t.end) for t in COMPILED.levels[1].tasks}  # type: ignore[attr-defined]
    assert np.linalg.norm(ends["left_path"] - ends["right_path"]) == pytest.approx(0.1)


def test_builds_at_random_states() -> None:
    rng = np.random.default_rng(7)
    robot = Robot.from_model_name("dual_iiwa")
    compiled = compile_stack(PRESET.stack, robot)
    for _ in range(20):
        state = StackState(
            robot.random_configuration(rng),
            rng.uniform(-0.8, 0.8, 15),
            {"s_left": rng.uniform(), "s_right": rng.uniform()},
        )
        p = compiled.problem(state)
        assert p.n == 17 and p.hard.m == 46
        for rows in [p.hard] + [lvl.rows for lvl in p.levels]:
            assert rows.A.shape == (rows.m, 17)
            assert np.all(np.isfinite(rows.A))
            assert not np.any(rows.lb > rows.ub)
        normalized = compiled.problem(state, normalize=True)
        norms = np.linalg.norm(normalized.levels[1].rows.A, axis=1)
        np.testing.assert_allclose(norms, 1.0)
