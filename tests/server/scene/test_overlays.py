"""A moving target (``motion``) is drawn where its motion puts it at the record's time, its
gizmo with it until a user holds the gizmo; a still target stays at its point."""

from __future__ import annotations

from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser
from taskstack.presets import load_preset
from taskstack.robot.robot import Robot
from taskstack.server.scene.overlays import Overlays
from taskstack.stack.drawing import Target


class FakeLive:
    """The one method of LiveClient that Overlays calls (a drag's edit)."""

    def __init__(self) -> None:
        self.edits: list[Any] = []

    def edit(self, fn: Any) -> None:
        self.edits.append(fn)


@pytest.fixture(scope="module")
def server() -> Iterator[viser.ViserServer]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()


def overlays_of(server: viser.ViserServer, preset: str) -> tuple[Overlays, FakeLive]:
    p = load_preset(preset)
    live = FakeLive()
    ov = Overlays(server, live, Robot.from_model_name(p.model), gizmo_scale=0.1)  # type: ignore[arg-type]
    ov.rebuild(p.stack, 0)
    return ov, live


def record(ov: Overlays, t: float) -> Any:
    """What Overlays.update reads of a step record at time ``t`` [s]."""
    return SimpleNamespace(t=t, q=np.zeros(ov.robot.model.nq), progress={})


def target(ov: Overlays, task: str) -> Target:
    return next(i for i in ov._items if isinstance(i, Target) and i.task == task)


def gizmo_pos(ov: Overlays, task: str) -> np.ndarray:
    return np.asarray(ov._gizmos[(task, "target")].position)


@pytest.mark.parametrize("preset", ["interactive_ur5", "interactive_panda"])
def test_a_moving_target_is_drawn_where_its_motion_is(server, preset: str):
    """The ball and its gizmo follow the figure-eight over time (they stood at its centre)."""
    ov, _ = overlays_of(server, preset)
    item = target(ov, "reach")
    assert item.motion is not None, "the one-arm presets' target moves"
    drawn = []
    for t in (0.0, 2.0, 4.5, 9.0):
        with server.atomic():
            ov.update(record(ov, t))
        expected = item.motion.at(np.array(item.point), t)[0]
        ball = np.array(ov.target_positions()["reach"])
        np.testing.assert_allclose(ball, expected, atol=1e-9)
        np.testing.assert_allclose(gizmo_pos(ov, "reach"), expected + ov.offset, atol=1e-6)
        drawn.append(ball)
    assert np.linalg.norm(drawn[1] - drawn[0]) > 0.05  # [m] it visibly moved


def test_a_held_gizmo_stays_under_the_cursor_and_its_drop_is_the_edit(server):
    """While a user drags, the motion moves the ball but not the gizmo; the drop edits."""
    ov, live = overlays_of(server, "interactive_ur5")
    grab = np.array(target(ov, "reach").point) + np.array([0.0, 0.05, 0.05])
    ov._gizmos[("reach", "target")].position = tuple(grab + ov.offset)
    for phase in ("start", "update"):
        ev = SimpleNamespace(client=object(), phase=phase)
        ov._on_gizmo("reach", "target")(ev)
    with server.atomic():
        ov.update(record(ov, 3.0))
    np.testing.assert_allclose(gizmo_pos(ov, "reach"), grab + ov.offset, atol=1e-6)
    assert np.linalg.norm(np.array(ov.target_positions()["reach"]) - grab) > 0.01
    ov._on_gizmo("reach", "target")(SimpleNamespace(client=object(), phase="end"))
    assert len(live.edits) == 1 and ov.edits == 1
    with server.atomic():  # released: (until the edit's rebuild) the gizmo follows again
        ov.update(record(ov, 4.0))
    item = target(ov, "reach")
    expected = item.motion.at(np.array(item.point), 4.0)[0]
    np.testing.assert_allclose(gizmo_pos(ov, "reach"), expected + ov.offset, atol=1e-6)


def test_a_still_target_is_shown_at_its_point(server):
    """Targets without motion (the `interactive` preset) are drawn, at their point at any t."""
    ov, _ = overlays_of(server, "interactive")
    for t in (0.0, 5.0):
        with server.atomic():
            ov.update(record(ov, t))
    for task in ("left_reach", "right_reach"):
        item = target(ov, task)
        assert item.motion is None
        assert not ov._balls[task]._impl.removed  # the gizmo's node replaced it before
        np.testing.assert_allclose(ov.target_positions()[task], item.point, atol=1e-9)
        np.testing.assert_allclose(gizmo_pos(ov, task), np.array(item.point) + ov.offset,
                                   atol=1e-6)  # fmt: skip
