"""The Viser scene of the live session: the MuJoCo robot (``mjviser``), overlays and a GUI.

:class:`LiveScene` runs its own thread at ``rate`` Hz (40 by default, ≥ 30 measured): it copies
the MuJoCo ``qpos`` and the latest telemetry record out of the live session (under its lock, a
few µs), runs ``mj_kinematics`` on a private ``MjData`` and sends every pose of the frame in one
``server.atomic()`` batch (mjviser batches the bodies' meshes). A preset switch (new
generation) rebuilds the robot; a new stack version rebuilds the overlays.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque

import mujoco
import numpy as np
import viser
from mjviser import ViserMujocoScene

from server.live import LiveError, LiveSession, scene_model_path
from server.scene.overlays import Overlays

log = logging.getLogger(__name__)

SCENE_RATE = 40.0  # [Hz] target; ≥ 30 Hz measured on a loaded 2-core machine
STATUS_PERIOD = 0.25  # [s] the GUI status line


CAMERA_POSITION = (1.9, -1.3, 1.3)  # [m] world
CAMERA_LOOK_AT = (0.35, 0.15, 0.45)  # [m] between the two arms, at working height


class LiveScene:
    """Draws ``live`` in ``server`` until :meth:`stop`.

    Args:
        server: a running Viser server.
        live: the live session.
        rate: scene updates per second.
        gui: add the play/pause/step/reset panel.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        live: LiveSession,
        *,
        rate: float = SCENE_RATE,
        gui: bool = True,
    ) -> None:
        self.server = server
        self.live = live
        self.rate = rate
        self._generation = -1
        self._mj: ViserMujocoScene | None = None
        self._model: mujoco.MjModel | None = None
        self._data: mujoco.MjData | None = None
        self.overlays: Overlays | None = None
        self._stop = threading.Event()
        self._times: deque[float] = deque(maxlen=120)
        self.frames = 0
        self.errors = 0
        self._status = None
        self._play = None
        self._status_t = 0.0
        # Frame the robots (≈ 1 m workspace): viser's default camera shows them tiny.
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT
        if gui:
            self._build_gui()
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
        with self.live.locked() as session:
            generation = self.live.generation
            qpos = np.array(session.mj_data.qpos, copy=True)
            rec = session.telemetry.latest()
            view = self.live.stack()
            status = self.live.status()
        if generation != self._generation:
            self._rebuild_robot()
            self._generation = generation
        assert self._mj is not None and self._data is not None and self.overlays is not None
        if view.version != self.overlays.version:
            self.overlays.rebuild(view.document, view.disabled, view.version)
        self._data.qpos[:] = qpos
        mujoco.mj_kinematics(self._model, self._data)
        with self.server.atomic():
            self._mj.update_from_mjdata(self._data)
            self.overlays.update(rec)
        now = time.perf_counter()
        if self._status is not None and now - self._status_t >= STATUS_PERIOD:
            self._status_t = now
            state = "paused" if status.paused else "running"
            self._sync_play_button(status.paused)
            self._status.content = (
                f"**{status.preset}** · {state} · t = {status.t:.2f} s · stack v{status.version}"
                + (f" · {rec.status}" if rec is not None else "")
            )
        self.frames += 1
        self._times.append(now)

    def _rebuild_robot(self) -> None:
        if self.overlays is not None:
            self.overlays.clear()
        if self._mj is not None:
            self.server.scene.reset()
        path = scene_model_path(self.live.preset)
        self._model = mujoco.MjModel.from_xml_path(path)  # private copy: mjviser edits .vis
        self._data = mujoco.MjData(self._model)
        self._mj = ViserMujocoScene(self.server, self._model, num_envs=1)
        self._mj.camera_tracking_enabled = False  # world coordinates, as the paths
        self.overlays = Overlays(self.server, self.live, self.live.preset.make_robot())

    @property
    def update_rate(self) -> float | None:
        """Measured frames per second over the last ~4 s."""
        if len(self._times) < 2:
            return None
        return (len(self._times) - 1) / (self._times[-1] - self._times[0])

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)

    # ----------------------------------------------------------------- GUI
    def _sync_play_button(self, paused: bool) -> None:
        """Show Play when paused (also after a pause through the API); no callback fires."""
        play = self._play
        if play is not None and (play.label == "Play") != paused:
            play.label = "Play" if paused else "Pause"
            play.icon = viser.Icon.PLAYER_PLAY if paused else viser.Icon.PLAYER_PAUSE

    def _build_gui(self) -> None:
        gui = self.server.gui
        with gui.add_folder("Simulation"):
            self._status = gui.add_markdown("starting…")
            play = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
            step = gui.add_button("Step", icon=viser.Icon.PLAYER_TRACK_NEXT)
            reset = gui.add_button("Reset", icon=viser.Icon.REFRESH)
        self._play = play

        @play.on_click
        def _(_: viser.GuiEvent) -> None:
            if self.live.paused:
                self.live.resume()
            else:
                self.live.pause()
            self._sync_play_button(self.live.paused)

        @step.on_click
        def _(_: viser.GuiEvent) -> None:
            try:
                self.live.step(1)
            except LiveError as err:
                log.warning("step: %s", err)
            self._sync_play_button(True)

        @reset.on_click
        def _(_: viser.GuiEvent) -> None:
            self.live.reset()
