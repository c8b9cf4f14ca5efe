"""The Viser scene of the live session: the MuJoCo robot (``mjviser``) and the overlays.

:class:`LiveScene` runs its own thread at ``rate`` Hz (40 by default) in the API process: it
reads the latest robot pose and step record the loop process sent (no lock on the loop, never
a wait), runs ``mj_kinematics`` on a private ``MjData`` and sends every pose of the frame in one
``server.atomic()`` batch (mjviser batches the bodies' meshes). A preset switch (new
generation) rebuilds the robot; a new stack version rebuilds the overlays; while the ghost
robot runs it is drawn translucent over the first
(:mod:`taskstack.server.scene.ghost`). Every tab's camera is framed on the robot and its tasks'
drawables (:mod:`taskstack.server.scene.camera`) on connect, on a preset switch and on
:meth:`LiveScene.reset_camera`. The page has the simulation controls: Viser's own panel is
folded into a corner. While a recording is replayed in the page the robot is drawn at the
replayed pose instead (:meth:`LiveScene.replay_pose`); the live robot and its loop go on.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Sequence

import mujoco
import numpy as np
import viser
from mjviser import ViserMujocoScene
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.server.live import GHOST, LiveClient
from taskstack.server.scene.camera import CameraDirector, ClientCamera
from taskstack.server.scene.framing import frame, robot_points
from taskstack.server.scene.ghost import Ghost
from taskstack.server.scene.overlays import Overlays

log = logging.getLogger(__name__)
_ONE_VALUE_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))

SCENE_RATE = 40.0  # [Hz] target; ≥ 30 Hz measured on a loaded 2-core machine
INITIAL_ASPECT = 2.0  # a tab's view before it reports its own (framed again then)
GIZMO_SHARE = 0.15  # a gizmo's arrows: this share of the robot's largest extent


class PoseError(ValueError):
    """A replayed pose that cannot be drawn: ``field`` names what is wrong (``joints.3``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field, self.message = field, message


class LiveScene:
    """Draws ``live`` in ``server`` until :meth:`stop`.

    Args:
        server: a running Viser server.
        live: the live session's handle.
        rate: scene updates per second.
    """

    def __init__(self, server: viser.ViserServer, live: LiveClient, *, rate: float = SCENE_RATE):
        self.server = server
        self.live = live
        self.rate = rate
        self._generation = -1
        self._mj: ViserMujocoScene | None = None
        self._model: mujoco.MjModel | None = None
        self._data: mujoco.MjData | None = None
        self.overlays: Overlays | None = None
        self.ghost: Ghost | None = None
        self._stop = threading.Event()
        self._times: deque[float] = deque(maxlen=120)
        self._frame_lock = threading.Lock()  # the framing's MjData: the scene's and API threads
        self._frame_data: mujoco.MjData | None = None
        self._reframe = False
        # (the model it was made for, qpos addresses, values) of the replayed pose
        self._replay: tuple[mujoco.MjModel, np.ndarray, np.ndarray] | None = None
        self.frames = 0
        self.errors = 0
        self.camera = CameraDirector(server, self.framing_points)
        # The page has the controls: Viser's own panel, logo and share button would be a
        # second, partial set covering the scene (docked right, folded to a thin strip).
        server.gui.configure_theme(show_logo=False, show_share_button=False)
        server.gui.main_panel.dock_right()
        server.gui.main_panel.minimize()
        self._thread = threading.Thread(target=self._run, name="taskstack-scene", daemon=True)
        self._thread.start()

    # ----------------------------------------------------------------- loop
    def _run(self) -> None:
        period = 1.0 / self.rate
        next_t = time.perf_counter()
        while not self._stop.is_set():
            try:
                self.update()
            except Exception:  # a drawing error must not end the scene
                self.errors += 1
                log.exception("scene update failed")
            next_t += period
            now = time.perf_counter()
            if next_t < now:
                next_t = now
            self._stop.wait(next_t - now)

    def update(self) -> None:
        """One frame: rebuild what changed, then push all poses in one batch."""
        status = self.live.status()
        qpos = self.live.qpos()
        rec = self.live.latest()
        view = self.live.stack()
        if status.generation != self._generation:
            self._rebuild_robot(status.model)
            self._generation = status.generation
        assert self._mj is not None and self._data is not None and self.overlays is not None
        if view.version != self.overlays.version:
            self.overlays.rebuild(view.document, view.version)
        fresh = qpos is not None and qpos.shape == self._data.qpos.shape  # the new robot's pose
        if self._reframe and fresh:  # a new robot and its drawables: every tab looks at it
            self._reframe = False
            self._set_initial_camera()
            self.camera.frame_all()
        if qpos is not None and qpos.shape == self._data.qpos.shape:
            self._data.qpos[:] = qpos
        self._apply_replay(self._data)
        mujoco.mj_kinematics(self._model, self._data)
        ghost_q = self.live.qpos(GHOST) if self.live.ghost is not None else None
        if (ghost_q is None) != (self.ghost is None):
            self._set_ghost(ghost_q is not None)
        with self.server.atomic():
            self._mj.update_from_mjdata(self._data)
            self.overlays.update(rec)
            if self.ghost is not None and ghost_q is not None:
                self.ghost.update(ghost_q)
        self.frames += 1
        self._times.append(time.perf_counter())

    # ----------------------------------------------------------------- replay
    def replay_pose(self, q: Sequence[float] | None, joints: Sequence[str] | None = None) -> None:
        """Draw the robot at ``q`` [rad, m] instead of the live pose; None: live again.

        Args:
            q: joint values, one per name of ``joints``.
            joints: their joint names; None: every 1-value joint of the model, in qpos order.
                Joints not named follow the live pose.

        Raises:
            PoseError: no robot yet, a name the model lacks, or ``q`` and ``joints`` of
                different lengths.
        """
        if q is None:
            self._replay = None
            return
        model = self._model
        if model is None:
            raise PoseError("q", "the scene has no robot yet")
        names = self.joint_names() if joints is None else list(joints)
        if len(q) != len(names):
            raise PoseError("q", f"{len(q)} values for {len(names)} joints")
        addr = []
        for i, name in enumerate(names):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0 or model.jnt_type[jid] not in _ONE_VALUE_JOINTS:
                raise PoseError(f"joints.{i}", f"unknown joint {name!r}; the robot has joints: "
                                f"{', '.join(self.joint_names())}")  # fmt: skip
            addr.append(int(model.jnt_qposadr[jid]))
        self._replay = (model, np.array(addr, dtype=int), np.array(q, dtype=float))

    def joint_names(self) -> list[str]:
        """The model's 1-value (hinge, slide) joints, in qpos order."""
        model = self._model
        if model is None:
            return []
        ids = [j for j in range(model.njnt) if model.jnt_type[j] in _ONE_VALUE_JOINTS]
        return [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in ids]

    def posed_q(self) -> tuple[list[str], list[float]] | None:
        """(joint names, values) the robot is drawn at: the replayed pose over the latest live
        one; None before the first robot."""
        model = self._model
        if model is None:
            return None
        qpos = self.live.qpos()
        data = np.array(qpos if qpos is not None and qpos.shape == (model.nq,) else model.qpos0)
        self._apply_replay(data)
        ids = [j for j in range(model.njnt) if model.jnt_type[j] in _ONE_VALUE_JOINTS]
        return self.joint_names(), [float(data[model.jnt_qposadr[j]]) for j in ids]

    @property
    def replaying(self) -> bool:
        """A replayed pose is drawn."""
        return self._replay is not None and self._replay[0] is self._model

    def _apply_replay(self, data: mujoco.MjData | np.ndarray) -> None:
        replay = self._replay
        if replay is None or replay[0] is not self._model:  # none, or the previous robot's
            return
        qpos = data.qpos if isinstance(data, mujoco.MjData) else data
        qpos[replay[1]] = replay[2]

    def _set_ghost(self, on: bool) -> None:
        if self.ghost is not None:
            self.ghost.remove()
            self.ghost = None
        if on and self._model is not None:
            self.ghost = Ghost(self.server, self._model)

    def _rebuild_robot(self, model_name: str) -> None:
        self._set_ghost(False)
        if self.overlays is not None:
            self.overlays.clear()
        if self._mj is not None:
            self.server.scene.reset()
        path = str(models.model_path(model_name))
        with self._frame_lock:
            self._model = mujoco.MjModel.from_xml_path(path)  # private copy: mjviser edits .vis
            self._data = mujoco.MjData(self._model)
            self._frame_data = mujoco.MjData(self._model)
            mujoco.mj_kinematics(self._model, self._frame_data)
            extent = np.ptp(robot_points(self._model, self._frame_data), axis=0).max()
        self._mj = ViserMujocoScene(self.server, self._model, num_envs=1)
        self._mj.camera_tracking_enabled = False  # world coordinates, as the paths
        self.overlays = Overlays(self.server, self.live, Robot.from_model_name(model_name),
                                 gizmo_scale=GIZMO_SHARE * float(extent))  # fmt: skip
        self._reframe = True

    # ----------------------------------------------------------------- camera
    def robot_points(self) -> np.ndarray | None:
        """The robot's bounding-box corners (N×3, world) at its latest pose; None before the
        first robot."""
        with self._frame_lock:
            if self._model is None or self._frame_data is None:
                return None
            data = self._frame_data
            qpos = self.live.qpos()
            if qpos is not None and qpos.shape == data.qpos.shape:
                data.qpos[:] = qpos
            self._apply_replay(data)
            mujoco.mj_kinematics(self._model, data)
            return robot_points(self._model, data)

    def framing_points(self) -> np.ndarray | None:
        """What a framed camera shows (N×3, world): the robot at its latest pose and its
        tasks' targets and path ends; None before the first robot."""
        pts = self.robot_points()
        if pts is None:
            return None
        extra = self.overlays.points() if self.overlays is not None else np.zeros((0, 3))
        return np.concatenate([pts, extra])

    def _set_initial_camera(self) -> None:
        """A new tab starts near its framing (it is framed for its own aspect right after)."""
        pts = self.framing_points()
        if pts is None or len(pts) == 0:
            return
        pose = frame(pts, INITIAL_ASPECT)
        cam = self.server.initial_camera
        cam.position, cam.look_at, cam.fov = pose.position, pose.look_at, pose.fov

    def reset_camera(self) -> int:
        """Frame every tab's camera on the robot again; how many tabs were framed."""
        return self.camera.frame_all()

    def cameras(self) -> list[ClientCamera]:
        """Every tab's camera as its browser last reported it."""
        return self.camera.cameras()

    @property
    def update_rate(self) -> float | None:
        """Measured frames per second over the last ~3 s."""
        if len(self._times) < 2:
            return None
        return (len(self._times) - 1) / (self._times[-1] - self._times[0])

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
