"""The one-arm interactive presets (UR5, Panda): start pose, at rest until the target moves, and
the tool reaches a moved target — changed in the document, or installed mid-run."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.presets import Preset, list_presets, load_preset
from taskstack.robot import models
from taskstack.server.sim.headless import HeadlessRun, run_preset
from taskstack.server.sim.session import Session
from taskstack.stack import compile_stack
from taskstack.stack.edits import patch_task

PRESETS = ("interactive_ur5", "interactive_panda")
START_TOL = 1e-9  # [m] and [–]
REACH_TOL = 2e-3  # [m] tool to the moved target after REACH_TIME (measured ≤ 1e-3)
REACH_TIME = 3.0  # [s] simulated
TILT_TOL = 1e-2  # [–] |xy of the tool z axis|: vertical kept (velocity task: drift ≤ ~5e-3)
TOL_HARD = 1e-7
MOVE = np.array([0.1, 0.15, -0.1])  # [m] target moved in the document
MOVE_LIVE = np.array([-0.15, -0.2, 0.1])  # [m] target moved by Session.set_stack mid-run
LIVE_STEP = 40  # the new stack is set before this step (t = 0.2 s)


def _target(preset: Preset) -> np.ndarray:
    return np.array(preset.stack.levels[2].tasks[0].target)


def _moved(preset: Preset, offset: np.ndarray) -> tuple[Preset, np.ndarray]:
    target = _target(preset) + offset
    doc = patch_task(preset.stack, "reach", parameters={"target": target.tolist()})
    return preset.model_copy(update={"stack": doc}), target


def _tool_track(preset: Preset, run: HeadlessRun) -> tuple[np.ndarray, np.ndarray]:
    """Tool position [m] and |xy of its z axis| at each step's measured q."""
    robot = preset.make_robot()
    pos, tilt = [], []
    for r in run.records:
        robot.update(r.q)
        pos.append(robot.frame_position("tool"))
        tilt.append(np.linalg.norm(robot.frame_rotation("tool")[:2, 2]))
    return np.array(pos), np.array(tilt)


def _healthy(run: HeadlessRun) -> None:
    m = run.metrics
    assert m.failures == 0, m.failure_statuses
    assert m.hard_violation_max <= TOL_HARD
    assert m.joint_limit_violation_max == 0.0
    assert m.velocity_command_max <= models.VELOCITY_LIMIT + TOL_HARD


def test_listed_with_a_mujoco_scene() -> None:
    assert set(PRESETS) <= set(list_presets())
    for name in PRESETS:
        preset = load_preset(name)
        assert preset.model in models.MODEL_NAMES
        session = Session(preset, capacity=1)  # 1-DoF joints, each with a velocity actuator
        assert len(session.arm_joints) == session.robot.nv


@pytest.mark.parametrize("name", PRESETS)
def test_start_pose_tool_down_at_the_target_inside_the_limits(name: str) -> None:
    preset = load_preset(name)
    robot = preset.make_robot()
    state = preset.initial_state_for(robot)
    assert set(preset.initial_state.q) == set(robot.joint_names)
    robot.update(state.q)
    np.testing.assert_allclose(robot.frame_position("tool"), _target(preset), atol=START_TOL)
    np.testing.assert_allclose(robot.frame_rotation("tool")[:, 2], [0, 0, -1], atol=1e-10)
    assert np.all(state.q > robot.q_min + 0.05) and np.all(state.q < robot.q_max - 0.05)
    problem = compile_stack(preset.stack, robot).problem(state)
    assert problem.hard_violation(np.zeros(robot.nv)) == 0.0
    assert [lvl.name for lvl in preset.stack.levels] == ["limits", "safety", "target"]
    assert preset.stack.solver.regularization == "l1"


@pytest.mark.parametrize("name", PRESETS)
def test_at_rest_until_the_target_moves(name: str) -> None:
    preset = load_preset(name)
    run = run_preset(preset, duration=2.0)
    _healthy(run)
    q = np.array([r.q for r in run.records])
    assert np.abs(q - q[0]).max() < 1e-6


@pytest.mark.parametrize("name", PRESETS)
def test_tool_reaches_a_target_moved_in_the_document(name: str) -> None:
    preset, target = _moved(load_preset(name), MOVE)
    run = run_preset(preset, duration=REACH_TIME)
    _healthy(run)
    pos, tilt = _tool_track(preset, run)
    err = np.linalg.norm(pos - target, axis=1)
    assert err[0] == pytest.approx(np.linalg.norm(MOVE), abs=1e-6)
    assert err[-1] < REACH_TOL, f"reach error {err[-1]:.2e} m"
    assert tilt.max() < TILT_TOL


@pytest.mark.parametrize("name", PRESETS)
def test_tool_follows_a_target_installed_mid_run(name: str) -> None:
    preset = load_preset(name)
    moved, target = _moved(preset, MOVE_LIVE)

    def drag(session: Session, k: int) -> None:
        if k == LIVE_STEP:
            session.set_stack(moved.stack)

    run = run_preset(preset, duration=REACH_TIME + LIVE_STEP * 0.005, on_step=drag)
    _healthy(run)
    assert any(e.kind == "stack_changed" for e in run.events)
    pos, tilt = _tool_track(preset, run)
    np.testing.assert_allclose(pos[LIVE_STEP], _target(preset), atol=1e-6)  # at rest before
    err = np.linalg.norm(pos - target, axis=1)
    assert err[-1] < REACH_TOL, f"reach error {err[-1]:.2e} m"
    assert tilt.max() < TILT_TOL
