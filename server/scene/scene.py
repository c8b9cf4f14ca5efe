"""The Viser scene of the live session: the MuJoCo robot (``mjviser``) and the overlays.

:class:`LiveScene` runs its own thread at ``rate`` Hz (40 by default) in the API process: it
reads the latest robot pose and step record the loop process sent (no lock on the loop, never
a wait), runs ``mj_kinematics`` on a private ``MjData`` and sends every pose of the frame in one
``server.atomic()`` batch (mjviser batches the bodies' meshes). A preset switch (new
generation) rebuilds the robot; a new stack version rebuilds the overlays; while the ghost
robot runs it is drawn translucent over the first
(:mod:`taskstack.server.scene.ghost`). The page has
the simulation controls: the scene shows no panel of its own.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque

import mujoco
import viser
from mjviser import ViserMujocoScene
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.server.live import GHOST, LiveClient
from taskstack.server.scene.ghost import Ghost
from taskstack.server.scene.overlays import Overlays

log = logging.getLogger(__name__)

SCENE_RATE = 40.0  # [Hz] target; ≥ 30 Hz measured on a loaded 2-core machine
CAMERA_POSITION = (1.9, -1.3, 1.3)  # [m] world
CAMERA_LOOK_AT = (0.35, 0.15, 0.45)  # [m] between the two arms, at working height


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
        self.frames = 0
        self.errors = 0
        # Frame the robots (≈ 1 m workspace): viser's default camera shows them tiny.
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT
        # The page has the controls: Viser's own panel, logo and share button would be a
        # second, partial set covering the scene.
        server.gui.configure_theme(show_logo=False, show_share_button=False)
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
        if qpos is not None and qpos.shape == self._data.qpos.shape:
            self._data.qpos[:] = qpos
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
        self._model = mujoco.MjModel.from_xml_path(path)  # private copy: mjviser edits .vis
        self._data = mujoco.MjData(self._model)
        self._mj = ViserMujocoScene(self.server, self._model, num_envs=1)
        self._mj.camera_tracking_enabled = False  # world coordinates, as the paths
        self.overlays = Overlays(self.server, self.live, Robot.from_model_name(model_name))

    @property
    def update_rate(self) -> float | None:
        """Measured frames per second over the last ~3 s."""
        if len(self._times) < 2:
            return None
        return (len(self._times) - 1) / (self._times[-1] - self._times[0])

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
