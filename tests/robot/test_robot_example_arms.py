"""UR5 and Panda scenes built from example-robot-data: MuJoCo and Pinocchio agree, the URDF is
reproduced, every joint has a velocity actuator, and the files are written at first use."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from taskstack.robot import example_robot_data, models
from taskstack.robot.robot import Robot

FK_AGREEMENT = 1e-9  # positions [m], rotations [–], Jacobians [m/rad, 1]
N_CONFIGURATIONS = 100
ARMS = ("ur5", "panda")
# site of the scene → the URDF frame it stands for
URDF_FRAMES = {
    "ur5": {"flange": "tool0", "tool": "tool0"},
    "panda": {"flange": "panda_link8", "tool": "panda_hand_tcp"},
}
N_JOINTS = {"ur5": 6, "panda": 7}


def _mujoco_maps(m: mujoco.MjModel, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo qpos address and dof index of every Pinocchio coordinate."""
    qadr = np.zeros(robot.nq, dtype=int)
    cols = np.zeros(robot.nv, dtype=int)
    for name in robot.joint_names:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        qadr[robot.joint_position_index(name)] = m.jnt_qposadr[jid]
        cols[robot.joint_velocity_index(name)] = m.jnt_dofadr[jid]
    return qadr, cols


@pytest.mark.parametrize("arm", ARMS)
def test_pinocchio_matches_mujoco_at_random_configurations(arm: str) -> None:
    """The converted scene, read by Pinocchio and MuJoCo, reproduces the URDF frames."""
    path = models.model_path(arm)
    robot = Robot.from_mjcf(path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert m.nv == robot.nv == N_JOINTS[arm]
    qadr, cols = _mujoco_maps(m, robot)
    rng = np.random.default_rng(0)
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    worst = 0.0
    for _ in range(N_CONFIGURATIONS):
        q = robot.random_configuration(rng)
        robot.update(q)
        d.qpos[qadr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for site in ("flange", "tool"):
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
            mujoco.mj_jacSite(m, d, jacp, jacr, sid)
            errs = (
                np.abs(robot.frame_position(site) - d.site_xpos[sid]).max(),
                np.abs(robot.frame_rotation(site) - d.site_xmat[sid].reshape(3, 3)).max(),
                np.abs(robot.frame_jacobian(site) - np.vstack([jacp, jacr])[:, cols]).max(),
            )
            worst = max(worst, *errs)
    assert worst < FK_AGREEMENT, f"max disagreement {worst:.3e}"


@pytest.mark.parametrize("arm", ARMS)
def test_scene_reproduces_the_urdf_kinematics(arm: str) -> None:
    """The sites sit where example-robot-data's URDF (loaded by Pinocchio) puts its frames."""
    scene = Robot.from_mjcf(models.model_path(arm))
    urdf = Robot.from_example_robot_data(arm)
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(N_CONFIGURATIONS):
        q = scene.random_configuration(rng)
        scene.update(q)
        urdf.update(urdf.q_from_dict({j: q[scene.joint_position_index(j)]
                                      for j in scene.joint_names}))  # fmt: skip
        for site, frame in URDF_FRAMES[arm].items():
            worst = max(
                worst,
                np.abs(scene.frame_position(site) - urdf.frame_position(frame)).max(),
                np.abs(scene.frame_rotation(site) - urdf.frame_rotation(frame)).max(),
            )
    assert worst < FK_AGREEMENT, f"max disagreement {worst:.3e}"


@pytest.mark.parametrize("arm", ARMS)
def test_joints_limits_and_actuators_are_the_urdfs(arm: str) -> None:
    """Every joint is an arm joint with the URDF's limits and a velocity actuator."""
    path = models.model_path(arm)
    m = mujoco.MjModel.from_xml_path(str(path))
    scene = Robot.from_mjcf(path)
    urdf = pin.buildModelFromUrdf(
        str(example_robot_data.example_robot_data_dir() / example_robot_data.EXAMPLE_ARMS[arm].urdf)
    )
    assert len(scene.joint_names) == scene.nv == m.njnt == m.nu == N_JOINTS[arm]
    assert not [j for j in scene.joint_names if "finger" in j]  # Panda: fingers welded
    for a in range(m.nu):
        assert m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        assert m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE  # velocity servo
        jname = m.joint(int(m.actuator_trnid[a, 0])).name
        ju = urdf.joints[urdf.getJointId(jname)]
        v = urdf.velocityLimit[ju.idx_v]
        np.testing.assert_allclose(m.actuator_ctrlrange[a], [-v, v])
        iv = scene.joint_velocity_index(jname)
        assert scene.q_min[iv] == pytest.approx(urdf.lowerPositionLimit[ju.idx_q])
        assert scene.q_max[iv] == pytest.approx(urdf.upperPositionLimit[ju.idx_q])
    assert all(m.body_gravcomp[b] == 1.0 for b in range(m.nbody) if m.body_jntnum[b] > 0)
    assert not (m.geom_contype.any() or m.geom_conaffinity.any())


@pytest.mark.parametrize("arm", ARMS)
def test_velocity_actuators_track_commands(arm: str) -> None:
    """Gravity-compensated joints follow their velocity commands closely."""
    m = mujoco.MjModel.from_xml_path(str(models.model_path(arm)))
    d = mujoco.MjData(m)
    d.qpos[:] = 0.5 * (m.jnt_range[:, 0] + m.jnt_range[:, 1]).clip(-1.5, 1.5)
    mujoco.mj_forward(m, d)
    cmd = np.linspace(-0.6, 0.6, m.nu)  # [rad/s]
    d.ctrl[:] = cmd
    for _ in range(int(0.1 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    dofs = [m.jnt_dofadr[m.actuator_trnid[i, 0]] for i in range(m.nu)]
    np.testing.assert_allclose(d.qvel[dofs], cmd, atol=2e-2)


def test_example_arms_are_listed_but_not_written_to_the_repository(tmp_path: Path) -> None:
    """The example arms are scenes by name, but write_models keeps only the iiwa files."""
    assert {"dual_iiwa", "iiwa", "ur5", "panda"} <= set(models.MODEL_NAMES)
    written = models.write_models(tmp_path)
    assert sorted(p.name for p in written) == ["dual_iiwa.xml", "iiwa.xml"]
    assert not (models.MODELS_DIR / "ur5.xml").exists()
    assert not (models.MODELS_DIR / "panda.xml").exists()


@pytest.mark.parametrize("arm", ARMS)
def test_generated_file_is_written_once_with_absolute_mesh_paths(arm: str, tmp_path: Path) -> None:
    """A generated scene is written once, atomically, with absolute STL mesh paths."""
    path = example_robot_data.generated_model_path(arm, tmp_path)
    assert path.name == f"{arm}.xml" and path.parent.parent == tmp_path
    text = path.read_text()
    assert text == models.MODEL_NAMES[arm]()
    assert "package://" not in text and ".dae" not in text
    spec = mujoco.MjSpec.from_file(str(path))
    assert spec.meshes
    for mesh in spec.meshes:
        assert Path(mesh.file).is_absolute() and Path(mesh.file).is_file()
        assert mesh.file.endswith(".stl")
    stamp = path.stat().st_mtime_ns
    assert example_robot_data.generated_model_path(arm, tmp_path) == path
    assert path.stat().st_mtime_ns == stamp  # not rewritten
    assert not [p for p in path.parent.iterdir() if p.name != path.name]  # no temporary left


def _clean_env(**extra: str) -> dict[str, str]:
    drop = ("TASKSTACK_CACHE_DIR", "XDG_CACHE_HOME")
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(extra)
    return env


_LOAD = (
    "import mujoco, pinocchio as pin\n"
    "from taskstack.robot import models\n"
    "for name in ('ur5', 'panda'):\n"
    "    p = models.model_path(name)\n"
    "    mujoco.MjModel.from_xml_path(str(p)); pin.buildModelFromMJCF(str(p))\n"
    "    print(p)\n"
)


def test_fresh_home_generates_the_scenes_in_its_cache(tmp_path: Path) -> None:
    """A user who never ran Taskstack (empty HOME): the scenes appear in ~/.cache."""
    home = tmp_path / "home"
    home.mkdir()
    out = subprocess.run([sys.executable, "-c", _LOAD], env=_clean_env(HOME=str(home)),
                         capture_output=True, text=True, check=True, timeout=120)  # fmt: skip
    paths = [Path(line) for line in out.stdout.split()]
    assert len(paths) == 2
    for p in paths:
        assert p.is_relative_to(home / ".cache" / "taskstack" / "models") and p.is_file()


def test_unwritable_cache_falls_back_to_the_temporary_directory(tmp_path: Path) -> None:
    """An unwritable cache directory falls back to the temporary directory."""
    blocker = tmp_path / "not_a_directory"
    blocker.write_text("")
    env = _clean_env(TASKSTACK_CACHE_DIR=str(blocker), TMPDIR=str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    out = subprocess.run([sys.executable, "-c", _LOAD], env=env,
                         capture_output=True, text=True, check=True, timeout=120)  # fmt: skip
    for line in out.stdout.split():
        assert Path(line).is_relative_to(tmp_path / "tmp" / "taskstack" / "models")


def test_cache_dir_honours_the_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The cache directory follows TASKSTACK_CACHE_DIR, then XDG_CACHE_HOME."""
    monkeypatch.setenv("TASKSTACK_CACHE_DIR", str(tmp_path))
    assert example_robot_data.cache_dir() == tmp_path / "models"
    monkeypatch.delenv("TASKSTACK_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert example_robot_data.cache_dir() == tmp_path / "xdg" / "taskstack" / "models"
    with pytest.raises(KeyError, match="not a generated scene"):
        example_robot_data.generated_model_path("iiwa", tmp_path)
