"""The Viser scene: robot via mjviser at ≥ 30 Hz, the tasks' drawables, gizmo drags → edits."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest
import viser
from taskstack.server.live import LiveClient, LoopError
from taskstack.server.scene import LiveScene
from taskstack.server.scene.overlays import HIT_COLOR, OK_COLOR, WARN_COLOR, clearance_color

from tests.server.api.conftest import wait_for


@pytest.fixture
def scene(live: LiveClient):
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    sc = LiveScene(server, live)
    try:
        yield sc
    finally:
        sc.stop()
        server.stop()


def drag(scene: LiveScene, task: str, field: str, pos, *, client=True, phase="end") -> None:
    gizmo = scene.overlays._gizmos[(task, field)]
    gizmo.position = tuple(float(p + o) for p, o in zip(pos, scene.overlays.offset, strict=True))
    event = SimpleNamespace(client=object() if client else None, target=gizmo, phase=phase)
    scene.overlays._on_gizmo(task, field)(event)


def version(live: LiveClient) -> int:
    return live.stack().version


def test_scene_rate_and_overlays(scene: LiveScene, live: LiveClient):
    """The loop targets ≥ 30 Hz and keeps drawing; the achieved rate is printed, not
    asserted (a wall-clock limit would fail on a loaded CI machine, not on a defect)."""
    assert scene.rate >= 30
    assert wait_for(lambda: scene.frames >= 5, timeout=10)
    f0, t0 = scene.frames, time.perf_counter()
    assert wait_for(lambda: scene.frames >= f0 + 10, timeout=10)
    rate = (scene.frames - f0) / (time.perf_counter() - t0)
    print(f"\nscene: {rate:.1f} updates/s (loop measure {scene.update_rate:.1f})")
    assert scene.errors == 0
    ov = scene.overlays
    assert {i.task for i in ov._items} == {"left_path", "right_path", "tool_clearance"}
    assert len(ov._gizmos) == 4 and set(ov._pairs) == {"tool_clearance"}


def test_drag_end_edits_the_stack_and_echo_is_ignored(scene: LiveScene, live: LiveClient):
    assert wait_for(lambda: scene.overlays is not None and scene.overlays.version == version(live))
    v = version(live)
    drag(scene, "left_path", "end", (0.6, 0.2, 0.3), client=False)  # our own change: no edit
    drag(scene, "left_path", "end", (0.6, 0.2, 0.3), phase="update")  # mid-drag: preview only
    assert version(live) == v
    drag(scene, "left_path", "end", (0.6, 0.2, 0.3))
    assert version(live) == v + 1
    spec = live.stack().document.levels[2].tasks[0]
    assert spec.name == "left_path" and tuple(spec.end) == pytest.approx((0.6, 0.2, 0.3))
    assert wait_for(lambda: scene.overlays.version == version(live))  # overlays rebuilt


def test_rejected_drag_snaps_back(scene: LiveScene, live: LiveClient, monkeypatch):
    assert wait_for(lambda: scene.overlays is not None and scene.overlays.version == version(live))

    def refuse(*_a, **_k):
        raise LoopError("invalid", [("levels.0", "infeasible")])

    monkeypatch.setattr(live, "edit", refuse)
    start = scene.overlays._gizmos[("right_path", "start")].position
    drag(scene, "right_path", "start", (2.0, 2.0, 2.0))
    assert tuple(scene.overlays._gizmos[("right_path", "start")].position) == pytest.approx(
        tuple(start)
    )
    assert scene.overlays.rejected == 1


def test_preset_switch_rebuilds_the_robot(scene: LiveScene, live: LiveClient):
    assert wait_for(lambda: scene.frames >= 3, timeout=10)
    live.load_preset("didactical")
    f = scene.frames
    assert wait_for(lambda: scene.frames >= f + 5, timeout=10)
    assert wait_for(lambda: scene._generation == live.status().generation)
    assert scene.errors == 0


def test_clearance_colours():
    assert clearance_color(0.1, 0.3) == HIT_COLOR
    assert clearance_color(0.4, 0.3) == WARN_COLOR
    assert clearance_color(0.5, 0.3) == OK_COLOR


def test_the_ghost_is_drawn_while_it_runs(scene: LiveScene, live: LiveClient):
    from taskstack.hlp.settings import SolverSettings

    live.set_ghost(SolverSettings("slp", "l2"))
    assert wait_for(lambda: scene.ghost is not None, timeout=10)
    assert len(scene.ghost._handles) >= 14  # a translucent body per moving link
    live.set_ghost(None)
    assert wait_for(lambda: scene.ghost is None, timeout=10)
    assert scene.errors == 0


def test_a_record_of_the_previous_robot_is_not_drawn(scene: LiveScene, live: LiveClient):
    """A preset switch races the scene: the newest record can still be the previous robot's
    (15 joints against the new 7), which the clearance overlay must skip, not fail on."""
    import dataclasses

    import numpy as np

    assert wait_for(lambda: scene.overlays is not None and live.latest() is not None
                    and scene.overlays.version == version(live))  # fmt: skip
    assert scene.overlays._pairs, "the preset draws a clearance (the overlay that reads q)"
    rec = live.latest()
    stale = dataclasses.replace(rec, q=np.zeros(rec.q.size + 8))
    with scene.server.atomic():
        scene.overlays.update(stale)  # raised ValueError before


def test_the_one_arm_target_moves_in_the_scene(scene: LiveScene, live: LiveClient):
    """interactive_ur5's target ball follows its figure-eight in the live scene (it stood
    still at the figure's centre while the arm followed the moving point)."""
    import numpy as np

    live.load_preset("interactive_ur5")
    assert wait_for(lambda: scene.overlays is not None and "reach" in scene.overlays._balls
                    and scene.overlays.version == version(live), timeout=10)  # fmt: skip
    item = next(i for i in scene.overlays._items if i.task == "reach")

    def ball() -> np.ndarray:
        return np.array(scene.overlays.target_positions()["reach"])

    first = ball()
    assert wait_for(lambda: np.linalg.norm(ball() - first) > 0.01, timeout=10)  # [m]
    off = np.abs(ball() - np.array(item.point))
    assert off[0] < 1e-9 and off[1] <= item.motion.width / 2 + 1e-9  # in its yz plane
    assert off[2] <= item.motion.height / 2 + 1e-9
    assert scene.errors == 0
