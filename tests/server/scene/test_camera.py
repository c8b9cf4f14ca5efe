"""Each tab's camera is framed on its first report, again when its view changes shape while
untouched, never after the user moved it (until reset), and on frame_all."""

from __future__ import annotations

import contextlib
from types import SimpleNamespace

import numpy as np
import pytest
from taskstack.server.scene.camera import CameraDirector

BOX = np.array([[x, y, z] for x in (0, 0.6) for y in (-0.2, 0.2) for z in (0, 1.0)])


class FakeCamera:
    """What CameraDirector reads and writes of viser's CameraHandle."""

    def __init__(self, client: FakeClient) -> None:
        self.client = client
        self._state = SimpleNamespace(update_timestamp=0.0)
        self.position = np.zeros(3)
        self.look_at = np.zeros(3)
        self.up_direction = np.zeros(3)
        self.fov = 1.0
        self.image_width, self.image_height = 0, 0
        self.callbacks: list = []
        self.sets = 0

    def __setattr__(self, name, value):  # count the director's writes of the pose
        if name == "look_at" and hasattr(self, "sets"):
            object.__setattr__(self, "sets", self.sets + 1)
        vector = name in ("position", "look_at", "up_direction")
        object.__setattr__(self, name, np.asarray(value, dtype=float) if vector else value)

    def on_update(self, cb):
        self.callbacks.append(cb)

    def report(self, width: int, height: int, position=None) -> None:
        """A camera message from the browser."""
        self._state.update_timestamp = 1.0
        self.image_width, self.image_height = width, height
        if position is not None:
            object.__setattr__(self, "position", np.asarray(position, dtype=float))
        for cb in self.callbacks:
            cb(self)


class FakeClient:
    def __init__(self, client_id: int) -> None:
        self.client_id = client_id
        self.camera = FakeCamera(self)

    def atomic(self):
        return contextlib.nullcontext()


class FakeServer:
    def __init__(self) -> None:
        self.clients: dict[int, FakeClient] = {}
        self.connect: list = []

    def on_client_connect(self, cb):
        self.connect.append(cb)

    def on_client_disconnect(self, cb):
        pass

    def get_clients(self):
        return self.clients

    def join(self, client_id: int) -> FakeClient:
        c = FakeClient(client_id)
        self.clients[client_id] = c
        for cb in self.connect:
            cb(c)
        return c


@pytest.fixture
def setup():
    server = FakeServer()
    director = CameraDirector(server, lambda: BOX)  # type: ignore[arg-type]
    return server, director


def test_framed_on_the_first_report_not_before(setup):
    """No camera message yet: nothing is set; the first one frames the tab."""
    server, director = setup
    c = server.join(1)
    assert director.frame_all() == 0 and c.camera.sets == 0
    c.camera.report(800, 400)
    assert c.camera.sets == 1 and director.framings == 1
    assert np.linalg.norm(c.camera.position - c.camera.look_at) > 0.5


def test_a_reshaped_view_is_framed_again_unless_moved(setup):
    """A new aspect reframes an untouched camera; an orbited one stays until frame_all."""
    server, director = setup
    c = server.join(1)
    c.camera.report(800, 400)
    c.camera.report(800, 400, position=c.camera.position)  # the echo: same shape, same pose
    assert c.camera.sets == 1
    c.camera.report(600, 400, position=c.camera.position)
    assert c.camera.sets == 2
    c.camera.report(500, 400, position=c.camera.position + 0.5)  # the user orbited
    assert c.camera.sets == 2
    assert director.frame_all() == 1 and c.camera.sets == 3
