"""The one-arm interactive presets (UR5, Panda): start pose, the target's figure-eight followed,
a target set by hand reached (changed in the document, or installed mid-run) and an
unreachable one settled at the closest reachable pose."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.presets import Preset, list_presets, load_preset
from taskstack.robot import models
from taskstack.server.sim.headless import HeadlessRun, run_preset
from taskstack.server.sim.session import Session
from taskstack.stack import compile_stack
from taskstack.stack.edits import patch_task, remove_task

PRESETS = ("interactive_ur5", "interactive_panda")
START_TOL = 1e-9  # [m] and [–]
REACH_TOL = 2e-3  # [m] tool to the moved target after REACH_TIME (measured ≤ 1e-3)
REACH_TIME = 3.0  # [s] simulated
TILT_TOL = 1e-2  # [–] |xy of the tool z axis|: vertical kept (velocity task: drift ≤ ~5e-3)
TOL_HARD = 1e-7
MOVE = np.array([0.1, 0.15, -0.1])  # [m] target moved in the document
MOVE_LIVE = np.array([-0.15, -0.2, 0.1])  # [m] target moved by Session.set_stack mid-run
LIVE_STEP = 40  # the new stack is set before this step (t = 0.2 s)
FOLLOW_AFTER = 2.0  # [s] time the tool is given to catch up with the moving target
FOLLOW_TOL = 2e-3  # [m] tool to the moving target, its velocity fed forward
UNREACHABLE = np.array([0.9, 0.0, 0.0])  # [m] target moved out of reach
UNREACHABLE_RUN = 8.0  # [s] simulated
ARRIVED = 5e-3  # [m] the tool within this of where it ends: it stopped approaching
SETTLE_TIME = 2.0  # [s]
SETTLED = 1e-3  # [rad/s] every joint
# [m] the damped arm's final distance vs the closest the undamped one gets: the level's ℓ1
# closest point lies ~2 mm from the Euclidean one (Panda)
CLOSEST_TOL = 5e-3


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
def test_the_target_moves_on_a_figure_eight_and_the_tool_follows(name: str) -> None:
    """Left alone, the target runs its figure-eight (one period, width × height around the
    start) and the tool follows it within ``FOLLOW_TOL`` after ``FOLLOW_AFTER``."""
    preset = load_preset(name)
    motion = preset.stack.levels[2].tasks[0].motion
    assert motion is not None
    run = run_preset(preset, duration=motion.period)
    _healthy(run)
    pos, tilt = _tool_track(preset, run)
    wanted = np.array([motion.at(_target(preset), r.t)[0] for r in run.records])
    settled = round(FOLLOW_AFTER / preset.stack.solver.ts)
    err = np.linalg.norm(pos - wanted, axis=1)[settled:]
    assert err.max() < FOLLOW_TOL, f"follow error {err.max():.2e} m"
    span = pos.max(axis=0) - pos.min(axis=0)
    assert span[1] == pytest.approx(motion.width, abs=0.01)  # plane yz
    assert span[2] == pytest.approx(motion.height, abs=0.01)
    assert tilt.max() < TILT_TOL


@pytest.mark.parametrize("name", PRESETS)
def test_setting_the_target_stops_its_motion(name: str) -> None:
    """A target set by hand (what a drag and PUT /api/targets do) drops the motion: the
    tool then comes to rest at the new target."""
    preset, target = _moved(load_preset(name), MOVE)
    assert preset.stack.levels[2].tasks[0].motion is None
    run = run_preset(preset, duration=REACH_TIME + SETTLE_TIME)
    pos, _ = _tool_track(preset, run)
    assert np.linalg.norm(pos[-1] - target) < REACH_TOL
    assert np.abs(run.records[-1].qdot_meas).max() < SETTLED


@pytest.mark.parametrize("name", PRESETS)
def test_an_unreachable_target_settles_at_the_closest_reachable_pose(name: str) -> None:
    """A target far out of reach (the tool kept vertical): the arm stretches toward it, and
    from ``SETTLE_TIME`` after the tool stops approaching every joint is below ``SETTLED``
    rad/s — as close to the target as the undamped stack ever gets (which never settles)."""
    far, target = _moved(load_preset(name), UNREACHABLE)
    run = run_preset(far, duration=UNREACHABLE_RUN)
    _healthy(run)
    pos, _ = _tool_track(far, run)
    dist = np.linalg.norm(pos - target, axis=1)
    arrived = int(np.argmax(np.linalg.norm(pos - pos[-1], axis=1) < ARRIVED))
    after = round(SETTLE_TIME / far.stack.solver.ts)
    speed = np.array([np.abs(r.qdot_meas).max() for r in run.records])
    assert arrived + after < len(speed), "the tool never stopped approaching"
    late = speed[arrived + after :]
    assert late.max() < SETTLED, f"{late.max():.2e} rad/s"
    undamped = far.model_copy(update={"stack": remove_task(far.stack, "damping")})
    free = run_preset(undamped, duration=UNREACHABLE_RUN)
    free_pos, _ = _tool_track(undamped, free)
    assert np.abs(free.records[-1].qdot_meas).max() > 0.1  # it swings: damping is the cause
    assert dist[-1] <= np.linalg.norm(free_pos - target, axis=1).min() + CLOSEST_TOL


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
    assert np.linalg.norm(pos[LIVE_STEP] - _target(preset)) > 1e-3  # on its figure-eight
    assert moved.stack.levels[2].tasks[0].motion is None
    err = np.linalg.norm(pos - target, axis=1)
    assert err[-1] < REACH_TOL, f"reach error {err[-1]:.2e} m"
    assert tilt.max() < TILT_TOL
