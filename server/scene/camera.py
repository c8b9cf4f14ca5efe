"""Each viewer's camera, framed on the robot: on connect, on a preset switch, on reset-camera.

Viser keeps one camera per browser tab (``client.camera``), known to the server only after the
tab's first camera message (which carries its aspect ratio). :class:`CameraDirector` frames a
tab then, again when its view changes shape while the user has not moved the camera (the page's
split was dragged), and on :meth:`CameraDirector.frame_all`. A camera the user orbited stays
where it is until reset-camera.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections.abc import Callable

import numpy as np
import viser
from taskstack.server.scene.framing import CameraPose, frame

log = logging.getLogger(__name__)

MOVED_TOLERANCE = 1e-2  # [m] a camera this far from its framing was moved by the user
ASPECT_TOLERANCE = 0.02  # a view whose aspect changed by more is framed again (if not moved)


@dataclasses.dataclass(frozen=True)
class ClientCamera:
    """A tab's camera as its browser last reported it."""

    client_id: int
    position: tuple[float, float, float]  # [m]
    look_at: tuple[float, float, float]  # [m]
    up: tuple[float, float, float]
    fov: float  # [rad] vertical
    width: int  # [px] the canvas
    height: int  # [px]


class CameraDirector:
    """Frames every tab of ``server`` on ``points()`` (N×3 world points, or None: no robot yet).

    Args:
        server: the Viser server.
        points: what to frame, read at each framing.
    """

    def __init__(self, server: viser.ViserServer, points: Callable[[], np.ndarray | None]) -> None:
        self.server = server
        self._points = points
        self._framed: dict[int, tuple[CameraPose, float]] = {}
        self._lock = threading.Lock()
        self.framings = 0
        server.on_client_connect(self._connected)
        server.on_client_disconnect(self._disconnected)

    def _connected(self, client: viser.ClientHandle) -> None:
        client.camera.on_update(self._camera_moved)

    def _disconnected(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._framed.pop(client.client_id, None)

    def _camera_moved(self, camera: viser.CameraHandle) -> None:
        client = camera.client
        with self._lock:
            last = self._framed.get(client.client_id)
        if last is None:
            self.frame(client)  # its first message: now its aspect is known
            return
        pose, aspect = last
        if abs(_aspect(camera) - aspect) > ASPECT_TOLERANCE and not _moved(camera, pose):
            self.frame(client)

    def frame(self, client: viser.ClientHandle) -> CameraPose | None:
        """Point ``client``'s camera at the robot (None: no robot or no camera message yet)."""
        pts = self._points()
        camera = client.camera
        if pts is None or len(pts) == 0 or camera._state.update_timestamp == 0.0:
            return None
        aspect = _aspect(camera)
        pose = frame(pts, aspect)
        with client.atomic():
            camera.up_direction = pose.up
            camera.fov = pose.fov
            camera.position = pose.position
            camera.look_at = pose.look_at  # after position, which moves look_at along
        with self._lock:
            self._framed[client.client_id] = (pose, aspect)
            self.framings += 1
        return pose

    def frame_all(self) -> int:
        """Frame every connected tab; how many were framed."""
        n = 0
        for client in list(self.server.get_clients().values()):
            try:
                n += self.frame(client) is not None
            except Exception:  # a tab closing meanwhile: the others are still framed
                log.exception("framing client %s failed", client.client_id)
        return n

    def cameras(self) -> list[ClientCamera]:
        """Every tab's camera that has reported itself."""
        out = []
        for client in list(self.server.get_clients().values()):
            c = client.camera
            if c._state.update_timestamp == 0.0:
                continue
            out.append(ClientCamera(client.client_id, _tuple(c.position), _tuple(c.look_at),
                                    _tuple(c.up_direction), float(c.fov), int(c.image_width),
                                    int(c.image_height)))  # fmt: skip
        return out


def _aspect(camera: viser.CameraHandle) -> float:
    h = camera.image_height
    return camera.image_width / h if h > 0 else 1.0


def _moved(camera: viser.CameraHandle, pose: CameraPose) -> bool:
    return bool(
        np.linalg.norm(np.asarray(camera.position) - pose.position) > MOVED_TOLERANCE
        or np.linalg.norm(np.asarray(camera.look_at) - pose.look_at) > MOVED_TOLERANCE
    )


def _tuple(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))
