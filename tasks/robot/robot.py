"""A thin wrapper around a Pinocchio model: kinematics once per control step.

Conventions:
    * ``q`` has ``nq`` entries, velocities ``nv`` (equal for the iiwa scenes, which have only
      revolute joints). Integration ``q ← q ⊕ v·dt`` is :meth:`Robot.integrate`.
    * :meth:`Robot.update` runs forward kinematics and the joint Jacobians once; every frame query
      afterwards reads that state (frame Jacobians are cached until the next update).
    * Frame Jacobians are 6×nv, ``LOCAL_WORLD_ALIGNED``: rows 0–2 map q̇ to the linear velocity
      of the frame origin in world axes [m/s], rows 3–5 to the angular velocity in world axes
      [rad/s].
"""

from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np
import pinocchio as pin
from taskstack.robot.example_robot_data import EXAMPLE_ROBOTS, example_robot_data_dir
from taskstack.robot.models import MODEL_NAMES, model_path
from taskstack.robot.scene_defaults import ACCELERATION_LIMIT, VELOCITY_LIMIT

_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def name_hint(name: str, known: list[str], preferred: list[str] | None = None) -> str:
    """``"did you mean ...? known: ..."`` for an unknown name."""
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    listed = preferred if preferred else known
    shown = ", ".join(listed[:16]) + (" ..." if len(listed) > 16 else "")
    hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
    return f"{hint}{'sites' if preferred else 'known'}: {shown}"


class UnknownFrameError(KeyError):
    """A frame name that the robot model does not have."""

    def __init__(self, name: str, known: list[str], sites: list[str] | None = None) -> None:
        self.name = name
        self.known = known
        self.sites = sites or []
        super().__init__(name)

    def __str__(self) -> str:
        return f"unknown frame {self.name!r} ({name_hint(self.name, self.known, self.sites)})"


class UnknownJointError(KeyError):
    """A joint name that the robot model does not have."""

    def __init__(self, name: str, known: list[str]) -> None:
        self.name = name
        self.known = known
        super().__init__(name)

    def __str__(self) -> str:
        return f"unknown joint {self.name!r}; the robot has joints: {', '.join(self.known)}"


class Robot:
    """Pinocchio model + data with per-step kinematics.

    Attributes:
        model: the Pinocchio model.
        data: its data, updated by :meth:`update`.
        q_min, q_max: joint position limits, one per velocity coordinate [rad] (±inf when a
            joint has none or is not a 1-DoF joint).
        v_max: joint velocity limits [rad/s].
        a_max: joint acceleration limits [rad/s²].
        joint_names: names of the 1-DoF joints, in velocity order.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        velocity_limit: float | np.ndarray | None = None,
        acceleration_limit: float | np.ndarray = ACCELERATION_LIMIT,
        name: str = "robot",
    ) -> None:
        """Wrap a Pinocchio model.

        Args:
            model: the model.
            velocity_limit: scalar or per-velocity-coordinate limit [rad/s]; None keeps the
                model's own (Pinocchio gives inf from MJCF; finite URDF limits are kept).
            acceleration_limit: scalar or per-coordinate limit [rad/s²].
            name: a label.
        """
        self.name = name
        self.model = model
        self.data = model.createData()
        self._q_data: bytes | None = None  # the bits of the configuration data hold (update)
        nv = model.nv
        self.joint_names: list[str] = []
        self._joint_v: dict[str, int] = {}
        self._joint_q: dict[str, int] = {}
        q_min = np.full(nv, -np.inf)
        q_max = np.full(nv, np.inf)
        for jid in range(1, model.njoints):
            j = model.joints[jid]
            jname = model.names[jid]
            if j.nv == 1 and j.nq == 1:
                self.joint_names.append(jname)
                self._joint_v[jname] = j.idx_v
                self._joint_q[jname] = j.idx_q
                q_min[j.idx_v] = model.lowerPositionLimit[j.idx_q]
                q_max[j.idx_v] = model.upperPositionLimit[j.idx_q]
        # Pinocchio stores ±max-float for "no limit": report those as ±inf.
        q_min[q_min <= -1e300] = -np.inf
        q_max[q_max >= 1e300] = np.inf
        self.q_min: np.ndarray = q_min  # [rad]
        self.q_max: np.ndarray = q_max  # [rad]
        if velocity_limit is None:
            v = np.array(model.velocityLimit, dtype=float)
        else:
            v = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (nv,)).copy()
            model.velocityLimit = v
        self.v_max: np.ndarray = v  # [rad/s]
        self.a_max: np.ndarray = np.broadcast_to(
            np.asarray(acceleration_limit, dtype=float), (nv,)
        ).copy()  # [rad/s²]
        self._frame_names = [f.name for f in model.frames]
        self.site_names: list[str] = [
            f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME
        ]  # MJCF sites (and URDF operational frames): the usual task frames
        self._jac_cache: dict[int, np.ndarray] = {}
        self._pos_cache: dict[int, np.ndarray] = {}
        self._oMf = self.data.oMf  # the placements' vector, kept (its lookup is a bound call)
        self._q_shape = (int(model.nq),)
        self.q: np.ndarray = pin.neutral(model)
        self.update(self.q)

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_mjcf(
        cls,
        path: str | Path,
        *,
        velocity_limit: float | np.ndarray = VELOCITY_LIMIT,
        acceleration_limit: float | np.ndarray = ACCELERATION_LIMIT,
    ) -> Robot:
        """Load an MJCF file (e.g. :func:`taskstack.robot.models.dual_iiwa_path`).

        Pinocchio reads no velocity limits from MJCF, so they are set here (default 50 °/s).
        """
        path = Path(path)
        model = pin.buildModelFromMJCF(str(path))
        return cls(
            model,
            velocity_limit=velocity_limit,
            acceleration_limit=acceleration_limit,
            name=path.stem,
        )

    @classmethod
    def from_model_name(cls, name: str) -> Robot:
        """Load a Taskstack scene by name (``"dual_iiwa"``, ``"iiwa"``) or an example robot."""
        if name in MODEL_NAMES:
            return cls.from_mjcf(model_path(name))
        return cls.from_example_robot_data(name)

    @classmethod
    def from_example_robot_data(
        cls,
        name: str,
        *,
        acceleration_limit: float | np.ndarray = ACCELERATION_LIMIT,
    ) -> Robot:
        """Load a robot of example-robot-data (kinematics only; velocity limits from its URDF).

        Args:
            name: one of :data:`EXAMPLE_ROBOTS` (``"panda"``, ``"ur5"``, ...).
        """
        if name not in EXAMPLE_ROBOTS:
            raise KeyError(
                f"unknown example-robot-data robot {name!r}; known: {sorted(EXAMPLE_ROBOTS)}"
            )
        urdf = example_robot_data_dir() / EXAMPLE_ROBOTS[name]
        model = pin.buildModelFromUrdf(str(urdf))
        return cls(model, velocity_limit=None, acceleration_limit=acceleration_limit, name=name)

    # ----------------------------------------------------------------- sizes and names
    @property
    def nq(self) -> int:
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        return int(self.model.nv)

    @property
    def frame_names(self) -> list[str]:
        return list(self._frame_names)

    def has_frame(self, name: str) -> bool:
        return bool(self.model.existFrame(name))

    def frame_id(self, name: str) -> int:
        """Index of a frame; raises :class:`UnknownFrameError` (a KeyError) if it is missing.

        (``model.getFrameId`` silently returns ``nframes`` for a missing name.)
        """
        if not self.model.existFrame(name):
            raise UnknownFrameError(name, self._frame_names, self.site_names)
        return int(self.model.getFrameId(name))

    def joint_velocity_index(self, name: str) -> int:
        """Index of a 1-DoF joint in the velocity vector."""
        try:
            return self._joint_v[name]
        except KeyError:
            raise UnknownJointError(name, self.joint_names) from None

    def joint_position_index(self, name: str) -> int:
        """Index of a 1-DoF joint in the configuration vector."""
        try:
            return self._joint_q[name]
        except KeyError:
            raise UnknownJointError(name, self.joint_names) from None

    def q_from_dict(
        self, values: dict[str, float], default: np.ndarray | None = None
    ) -> np.ndarray:
        """Configuration vector from ``{joint name: value}`` (others: ``default`` or neutral)."""
        q = pin.neutral(self.model) if default is None else np.array(default, dtype=float)
        for name, value in values.items():
            q[self.joint_position_index(name)] = float(value)
        return q

    # ----------------------------------------------------------------- kinematics
    def update(self, q: np.ndarray) -> None:
        """Forward kinematics, joint Jacobians and frame placements at ``q`` (once per step)."""
        q = np.asarray(q, dtype=float)
        if q.shape != self._q_shape:  # (kept: the model's nq is a bound attribute)
            raise ValueError(f"q has shape {q.shape}, expected ({self.model.nq},)")
        self.q = q = q.copy()
        # The same bits: the data already hold this configuration (only update writes them).
        # (A bytes comparison: np.array_equal costs 2.6 µs, twice a step.)
        bits = q.tobytes()
        if bits == self._q_data:
            return
        self._q_data = bits  # private: robot.q may be written by a caller
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)  # includes forward kinematics
        pin.updateFramePlacements(model, data)
        self._jac_cache.clear()
        self._pos_cache.clear()

    def frame_position(self, name: str | int) -> np.ndarray:
        """Origin of a frame in world coordinates [m], at the last :meth:`update` (read-only,
        cached per update: tasks read the same tool frames several times a step)."""
        fid = name if isinstance(name, int) else self.frame_id(name)
        p = self._pos_cache.get(fid)
        if p is None:
            p = self._oMf[fid].translation.copy()
            p.setflags(write=False)
            self._pos_cache[fid] = p
        return p

    def frame_position_view(self, name: str | int) -> np.ndarray:
        """Origin of a frame [m] as a read-only view into Pinocchio's data: it follows every
        :meth:`update` with no copy (what a compiled fill keeps and reads each step)."""
        fid = name if isinstance(name, int) else self.frame_id(name)
        view = self._oMf[fid].translation.view()  # data.oMf is never reallocated
        view.setflags(write=False)
        return view

    def joint_jacobians_view(self) -> np.ndarray:
        """Pinocchio's joint Jacobians (6×nv, world frame at the origin, linear rows first) as
        a read-only view into its data: they follow every :meth:`update` with no copy."""
        view = self.data.J.view()
        view.setflags(write=False)
        return view

    def frame_support(self, name: str | int) -> np.ndarray:
        """1 on the velocity columns that move a frame (its parent joint and the joints
        before it), 0 on the others (nv,)."""
        fid = name if isinstance(name, int) else self.frame_id(name)
        mask = np.zeros(self.nv, dtype=np.intp)
        for jid in self.model.supports[self.model.frames[fid].parentJoint]:
            joint = self.model.joints[jid]
            if jid > 0:
                mask[joint.idx_v : joint.idx_v + joint.nv] = 1
        return mask

    def frame_rotation(self, name: str | int) -> np.ndarray:
        """Rotation world ← frame (3×3), at the last :meth:`update`."""
        fid = name if isinstance(name, int) else self.frame_id(name)
        return self._oMf[fid].rotation.copy()

    def frame_jacobian(self, name: str | int) -> np.ndarray:
        """6×nv Jacobian, LOCAL_WORLD_ALIGNED, linear rows first (read-only, cached per update)."""
        fid = name if isinstance(name, int) else self.frame_id(name)
        J = self._jac_cache.get(fid)
        if J is None:
            J = pin.getFrameJacobian(self.model, self.data, fid, _WORLD)
            J.setflags(write=False)
            self._jac_cache[fid] = J
        return J

    def integrate(self, q: np.ndarray, v: np.ndarray, dt: float = 1.0) -> np.ndarray:
        """``q ⊕ v·dt`` (explicit Euler on the configuration manifold)."""
        return pin.integrate(self.model, np.asarray(q, float), np.asarray(v, float) * dt)

    def random_configuration(self, rng: np.random.Generator, margin: float = 0.0) -> np.ndarray:
        """Uniform random configuration inside the (finite) position limits shrunk by ``margin``.

        Joints without finite limits draw from [−π, π].
        """
        q = pin.neutral(self.model)
        for name in self.joint_names:
            iv, iq = self._joint_v[name], self._joint_q[name]
            lo, hi = self.q_min[iv], self.q_max[iv]
            lo = -np.pi if not np.isfinite(lo) else lo + margin
            hi = np.pi if not np.isfinite(hi) else hi - margin
            q[iq] = rng.uniform(lo, hi)
        return q

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, nq={self.nq}, nv={self.nv})"
