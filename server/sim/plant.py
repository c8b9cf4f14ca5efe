"""The simulated plant of a :class:`~taskstack.server.sim.session.Session`: MuJoCo, joint-mapped.

Velocity actuators: the controller's decision variable is the joint velocity (letter eq. 1,
``q ← q + Ts·q̇``), so each joint's MuJoCo ``velocity`` actuator takes the commanded q̇
[rad/s] directly: no integrator state that could drift from the plant, and "all zeros" is a
well-defined stop. A position servo fed ``q + Ts·q̇`` would add a second, stiffer loop to tune
per joint. The price is a first-order lag (≈ inertia/kv); the controller closes the loop on the
*measured* q each step.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from taskstack.robot import Robot


class SessionError(ValueError):
    """The preset cannot be simulated (no MuJoCo scene, joints without actuators)."""


class Plant:
    """A MuJoCo scene whose joints are those of ``robot``, each with a velocity actuator.

    Args:
        scene: the MJCF file.
        robot: the kinematic model whose joint order every vector here uses.

    Raises:
        SessionError: a joint that is not 1-DoF or has no velocity actuator.
    """

    def __init__(self, scene: Path, robot: Robot) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(scene))
        self.data = mujoco.MjData(self.model)
        m = self.model
        if robot.nq != robot.nv or len(robot.joint_names) != robot.nv:
            raise SessionError("only scenes of 1-DoF joints are supported")
        act_of_joint = {
            int(m.actuator_trnid[a, 0]): a
            for a in range(m.nu)
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        }
        qadr, dadr, act, iq, iv = [], [], [], [], []
        for name in robot.joint_names:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0 or jid not in act_of_joint:
                raise SessionError(f"joint {name!r}: no MuJoCo joint with a velocity actuator")
            qadr.append(int(m.jnt_qposadr[jid]))
            dadr.append(int(m.jnt_dofadr[jid]))
            act.append(act_of_joint[jid])
            iq.append(robot.joint_position_index(name))
            iv.append(robot.joint_velocity_index(name))
        self._qadr, self._dadr, self._act = (np.array(a, dtype=int) for a in (qadr, dadr, act))
        self._iq, self._iv = np.array(iq, dtype=int), np.array(iv, dtype=int)
        # Every joint is mapped (1-DoF each): iq, iv are permutations, so the state reads as
        # one gather per vector, in the robot's order.
        self._qpos_of_q = self._qadr[np.argsort(self._iq)]
        self._qvel_of_v = self._dadr[np.argsort(self._iv)]
        # Joint ranges with ±inf where a side is open (the joint-limit excess needs no mask).
        self.q_lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.inf)
        self.q_hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.inf)

    @property
    def timestep(self) -> float:
        """MuJoCo's integration step [s]."""
        return float(self.model.opt.timestep)

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q [rad], q̇ [rad/s])``, in the robot's order."""
        return self.data.qpos.take(self._qpos_of_q), self.data.qvel.take(self._qvel_of_v)

    def reset(self, q: np.ndarray) -> None:
        """At rest at ``q`` [rad], every command zero."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qadr] = q[self._iq]
        self.data.qvel[:] = 0.0
        self.data.ctrl[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def put(self, q: np.ndarray, qdot: np.ndarray) -> None:
        """At ``q`` [rad] moving at ``qdot`` [rad/s], which is also the command."""
        self.data.qpos[self._qadr] = q[self._iq]
        self.data.qvel[self._dadr] = qdot[self._iv]
        self.data.ctrl[self._act] = qdot[self._iv]
        mujoco.mj_forward(self.model, self.data)

    def command(self, qdot: np.ndarray) -> None:
        """Command the joint velocities ``qdot`` [rad/s] (robot order)."""
        self.data.ctrl[self._act] = qdot[self._iv]

    def advance(self, substeps: int) -> None:
        """``substeps`` MuJoCo steps."""
        for _ in range(substeps):
            mujoco.mj_step(self.model, self.data)

    def joint_limit_excess(self, q: np.ndarray) -> float:
        """How far ``q`` is outside the joint ranges, the largest joint [rad] (0 inside)."""
        worst = np.maximum.reduce(np.maximum(self.q_lo - q, q - self.q_hi), initial=0.0)
        return max(0.0, float(worst))
