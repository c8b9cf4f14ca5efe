"""Pinocchio (from the MJCF) and MuJoCo agree on the flange sites; the files are up to date."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from taskstack.robot import models
from taskstack.robot.robot import Robot

FK_AGREEMENT = 1e-9  # positions [m], rotations [–], Jacobians [m/rad, 1]
N_CONFIGURATIONS = 100

SCENES = {
    "dual_iiwa": ["left_flange", "right_flange", "left_tool", "right_tool"],
    "iiwa": ["flange", "tool"],
}


def _mujoco_qpos(m: mujoco.MjModel, robot: Robot, q: np.ndarray) -> np.ndarray:
    qpos = np.zeros(m.nq)
    for name in robot.joint_names:
        adr = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)]
        qpos[adr] = q[robot.joint_position_index(name)]
    return qpos


def _mujoco_columns(m: mujoco.MjModel, robot: Robot) -> np.ndarray:
    """MuJoCo dof index of every Pinocchio velocity coordinate."""
    cols = np.zeros(robot.nv, dtype=int)
    for name in robot.joint_names:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        cols[robot.joint_velocity_index(name)] = m.jnt_dofadr[jid]
    return cols


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_pinocchio_matches_mujoco_at_random_configurations(scene: str) -> None:
    """Pinocchio and MuJoCo give the same site positions, rotations and Jacobians."""
    path = models.model_path(scene)
    robot = Robot.from_mjcf(path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert m.nv == robot.nv
    cols = _mujoco_columns(m, robot)
    rng = np.random.default_rng(0)
    jacp = np.zeros((3, m.nv))
    jacr = np.zeros((3, m.nv))
    worst = 0.0
    for _ in range(N_CONFIGURATIONS):
        q = robot.random_configuration(rng)
        robot.update(q)
        d.qpos[:] = _mujoco_qpos(m, robot, q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for site in SCENES[scene]:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
            mujoco.mj_jacSite(m, d, jacp, jacr, sid)
            J_mj = np.vstack([jacp, jacr])[:, cols]
            errs = (
                np.abs(robot.frame_position(site) - d.site_xpos[sid]).max(),
                np.abs(robot.frame_rotation(site) - d.site_xmat[sid].reshape(3, 3)).max(),
                np.abs(robot.frame_jacobian(site) - J_mj).max(),
            )
            worst = max(worst, *errs)
    assert worst < FK_AGREEMENT, f"max disagreement {worst:.3e}"


@pytest.mark.parametrize("scene", sorted(models.MODEL_NAMES))
def test_model_files_are_generated_from_the_generator(scene: str) -> None:
    """Each scene on disk is exactly what its generator writes now (none is stale)."""
    assert models.model_path(scene).read_text() == models.MODEL_NAMES[scene]()


def test_iiwa14_kinematics_at_zero() -> None:
    """At q = 0 the flange and tool sites sit straight up at the iiwa14 R820 heights."""
    robot = Robot.from_mjcf(models.iiwa_path())
    robot.update(np.zeros(7))
    height = models.IIWA_D1 + models.IIWA_D3 + models.IIWA_D5 + models.IIWA_FLANGE
    np.testing.assert_allclose(robot.frame_position("flange"), [0, 0, height], atol=1e-12)
    tool = height + models.IIWA_TOOL
    np.testing.assert_allclose(robot.frame_position("tool"), [0, 0, tool], atol=1e-12)
    np.testing.assert_allclose(robot.frame_rotation("flange"), np.eye(3), atol=1e-12)
    assert height == pytest.approx(1.306)  # the mechanical flange: 0.126 past joint 6
    flange_in_link7 = models.IIWA_FLANGE - models.IIWA_J7  # [m] past the joint-7 frame
    assert flange_in_link7 == pytest.approx(0.045)


def test_bases_rotate_with_the_turntable() -> None:
    """Bases at (0,0,0)/(0,0.3,0) for θ = 0; Rz(θ) moves their positions AND orientations."""
    robot = Robot.from_mjcf(models.dual_iiwa_path())
    h = 1.306  # [m] mechanical flange at q = 0
    robot.update(np.zeros(15))
    np.testing.assert_allclose(robot.frame_position("left_flange"), [0, 0, h], atol=1e-12)
    np.testing.assert_allclose(robot.frame_position("right_flange"), [0, 0.3, h], atol=1e-12)
    theta = 0.7
    q = np.zeros(15)
    q[robot.joint_position_index("turntable")] = theta
    robot.update(q)
    c, s = np.cos(theta), np.sin(theta)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    centre = np.array(models.TURNTABLE_CENTRE)
    for frame, side in (("left_flange", -1.0), ("right_flange", 1.0)):
        expected = centre + Rz @ np.array([0.0, side * models.ARM_OFFSET, h])
        np.testing.assert_allclose(robot.frame_position(frame), expected, atol=1e-12)
        np.testing.assert_allclose(robot.frame_rotation(frame), Rz, atol=1e-12)


def test_limits_are_the_letters() -> None:
    """Velocity, acceleration and position limits are the letter's."""
    robot = Robot.from_mjcf(models.dual_iiwa_path())
    assert robot.joint_names[0] == "turntable"
    np.testing.assert_allclose(robot.v_max, np.deg2rad(50.0))
    np.testing.assert_allclose(robot.a_max, np.deg2rad(150.0))
    arm = np.array([2.967, 2.094, 2.967, 2.094, 2.967, 2.094, 3.054])
    np.testing.assert_allclose(robot.q_max, np.concatenate([[3.054], arm, arm]))
    np.testing.assert_allclose(robot.q_min, -robot.q_max)


def test_velocity_actuators_track_commands() -> None:
    """Every joint has a velocity actuator; gravity-compensated links follow ctrl closely."""
    m = mujoco.MjModel.from_xml_path(str(models.dual_iiwa_path()))
    d = mujoco.MjData(m)
    assert m.nu == m.nv == 15
    assert m.opt.timestep <= 0.005
    d.qpos[:] = 0.3
    mujoco.mj_forward(m, d)
    cmd = np.linspace(-0.6, 0.6, m.nu)  # [rad/s]
    d.ctrl[:] = cmd
    for _ in range(int(0.1 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    # actuator i drives joint i (same order) — MuJoCo dof order equals ctrl order here
    dofs = [m.jnt_dofadr[m.actuator_trnid[i, 0]] for i in range(m.nu)]
    np.testing.assert_allclose(d.qvel[dofs], cmd, atol=2e-2)
