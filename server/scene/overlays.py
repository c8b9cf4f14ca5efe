"""What the scene draws on top of the robot: each task's drawables, handles as gizmos.

Built from the stack in force (rebuilt when its version changes): the task types say what they
show (:mod:`taskstack.stack.drawing`) — paths with a progress marker, clearances, targets — and
this module only renders shapes. A handle is a transform gizmo, sized to the robot and held
above its point on a thin stalk (clear of the tool, so a press grabs the gizmo, not the arm the
camera would orbit); a drag that ends becomes the edit of that task field through the live
session, the same path as a REST edit (a refused edit snaps the gizmo back). Programmatic pose
changes are guarded so they never echo back as edits. A moving target (``motion``) is drawn
where the step's time puts it, its gizmo with it until a user grabs the gizmo: the drag's edit
sets the target and ends the motion.
"""

from __future__ import annotations

import logging
import math
import threading
from typing import Any

import numpy as np
import viser
from taskstack.robot.robot import Robot
from taskstack.server.live import LiveClient, LoopError
from taskstack.server.sim.telemetry import StepRecord
from taskstack.stack import StackDocument, edits
from taskstack.stack.drawing import Clearance, Drawable, Segment, Target
from taskstack.stack.edits import EditError

log = logging.getLogger(__name__)

PATH_COLOR = (40, 120, 255)
MARKER_COLOR = (255, 200, 0)
TARGET_COLOR = (200, 60, 220)
OK_COLOR, WARN_COLOR, HIT_COLOR = (40, 200, 80), (255, 160, 0), (230, 40, 40)
STALK_COLOR = (120, 120, 140)
GIZMO_SCALE = 0.25  # [m] default arrow length (the scene passes one from the robot's size)
GIZMO_LIFT = 0.6  # the gizmo stands this many arrow lengths above its point


def drawables(doc: StackDocument) -> list[Drawable]:
    """What every enabled task of ``doc`` shows."""
    return [d for lv in doc.levels for t in lv.tasks if t.enabled for d in t.drawables()]


def _vec3(p: Any) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def clearance_color(d: float, d_min: float) -> tuple[int, int, int]:
    """Red inside the clearance, orange within 1.5 × d_min, green beyond."""
    if d < d_min:
        return HIT_COLOR
    if d < 1.5 * d_min:
        return WARN_COLOR
    return OK_COLOR


class Overlays:
    """Scene nodes for one stack version (see the module docstring)."""

    def __init__(self, server: viser.ViserServer, live: LiveClient, robot: Robot, *,
                 gizmo_scale: float = GIZMO_SCALE) -> None:  # fmt: skip
        self.server = server
        self.live = live
        self.robot = robot
        self.gizmo_scale = gizmo_scale  # [m]
        self.offset = np.array([0.0, 0.0, GIZMO_LIFT * gizmo_scale])  # [m] gizmo − its point
        self.version = -1
        self._handles: list[Any] = []
        self._items: list[Drawable] = []
        self._markers: dict[str, Any] = {}
        self._lines: dict[str, Any] = {}
        self._pairs: dict[str, tuple[Any, Any]] = {}
        self._gizmos: dict[tuple[str, str], Any] = {}
        self._stalks: dict[tuple[str, str], Any] = {}
        self._balls: dict[str, Any] = {}
        self._held: set[tuple[str, str]] = set()  # gizmos a user is dragging
        self._guard = threading.Lock()
        self._applying = False  # True while code (not a user) moves a gizmo
        self.edits = 0
        self.rejected = 0

    # ----------------------------------------------------------------- build
    def rebuild(self, doc: StackDocument, version: int) -> None:
        """Replace every node by those of ``doc`` (called on a new stack version)."""
        self.clear()
        self._items = drawables(doc)
        scene = self.server.scene
        for item in self._items:
            root = f"/overlays/{item.task}"
            if isinstance(item, Segment):
                pts = np.array([[item.start, item.end]], dtype=float)
                line = scene.add_line_segments(f"{root}/line", pts, PATH_COLOR, thickness=0.006)
                marker = scene.add_icosphere(f"{root}/progress", 0.018, MARKER_COLOR,
                                             position=item.start)  # fmt: skip
                self._lines[item.task], self._markers[item.task] = line, marker
                self._handles += [line, marker]
                self._gizmo(item.task, "start", item.start)
                self._gizmo(item.task, "end", item.end)
            elif isinstance(item, Target):
                # not ".../target": the gizmo takes that name, and a node added under a taken
                # name replaces the first (the ball was never shown)
                ball = scene.add_icosphere(f"{root}/ball", 0.025, TARGET_COLOR,
                                           position=item.point)  # fmt: skip
                self._balls[item.task] = ball
                self._handles.append(ball)
                self._gizmo(item.task, "target", item.point)
            elif isinstance(item, Clearance):
                seg = scene.add_line_segments(f"{root}/segment", np.zeros((1, 2, 3)), OK_COLOR,
                                              thickness=0.005)  # fmt: skip
                zone = scene.add_icosphere(f"{root}/zone", item.d_min, OK_COLOR, opacity=0.12,
                                           cast_shadow=False)  # fmt: skip
                self._pairs[item.task] = (seg, zone)
                self._handles += [seg, zone]
        self.version = version

    def _gizmo(self, task: str, field: str, position: tuple[float, float, float]) -> None:
        g = self.server.scene.add_transform_controls(
            f"/overlays/{task}/{field}", scale=self.gizmo_scale, disable_rotations=True,
            position=np.asarray(position) + self.offset, depth_test=False, line_width=4.0,
        )  # fmt: skip
        stalk = self.server.scene.add_line_segments(
            f"/overlays/{task}/{field}_stalk", self._stalk_points(position), STALK_COLOR,
            thickness=0.003,
        )  # fmt: skip
        g.on_update(self._on_gizmo(task, field))
        self._gizmos[(task, field)] = g
        self._stalks[(task, field)] = stalk
        self._handles += [g, stalk]

    def _stalk_points(self, point: Any) -> np.ndarray:
        p = np.asarray(point, dtype=np.float32)
        return np.array([[p, p + self.offset]], dtype=np.float32)

    def gizmo_point(self, task: str, field: str) -> tuple[float, float, float]:
        """The task point a gizmo stands for (its position minus the lift)."""
        pos = np.asarray(self._gizmos[(task, field)].position) - self.offset
        return (float(pos[0]), float(pos[1]), float(pos[2]))

    def gizmos(self) -> list[tuple[str, str, tuple[float, float, float]]]:
        """(task, field, gizmo position [m]) of every gizmo."""
        return [(t, f, tuple(float(v) for v in g.position)) for (t, f), g in self._gizmos.items()]

    def points(self) -> np.ndarray:
        """Targets and path ends (N×3): where the tools are sent, for the camera's framing."""
        pts: list[Any] = []
        for item in self._items:
            if isinstance(item, Segment):
                pts += [item.start, item.end]
            elif isinstance(item, Target):
                pts.append(item.point)
        return np.asarray(pts, dtype=float).reshape(-1, 3)

    def clear(self) -> None:
        for h in self._handles:
            h.remove()
        self._handles.clear()
        self._markers.clear()
        self._lines.clear()
        self._pairs.clear()
        self._gizmos.clear()
        self._stalks.clear()
        self._balls.clear()
        self._held.clear()

    # ----------------------------------------------------------------- per frame
    def update(self, rec: StepRecord | None) -> None:
        """Progress markers, moving targets and clearances from the latest step record
        (inside atomic())."""
        if rec is None or rec.q.shape != (self.robot.model.nq,):
            return  # none yet, or the last step of the previous robot (a preset switch races)
        updated = False
        for item in self._items:
            if isinstance(item, Segment):
                s = float(np.clip(rec.progress.get(item.progress, 0.0), 0.0, 1.0))
                a, b = np.array(item.start), np.array(item.end)
                self._markers[item.task].position = a + s * (b - a)
            elif isinstance(item, Target) and item.motion is not None:
                self._move_target(item, item.motion.at(np.array(item.point), rec.t)[0])
            elif isinstance(item, Clearance):
                if not updated:
                    self.robot.update(rec.q)
                    updated = True
                pa = self.robot.frame_position(item.frame_a)
                pb = self.robot.frame_position(item.frame_b)
                d = math.dist(pa, pb)
                color = clearance_color(d, item.d_min)
                seg, zone = self._pairs[item.task]
                seg.points = np.array([[pa, pb]], dtype=np.float32)
                seg.colors = np.array([[color, color]], dtype=np.uint8)
                zone.position = pa
                zone.color = color

    def _move_target(self, item: Target, pos: np.ndarray) -> None:
        """The ball at ``pos`` [m], its gizmo and stalk over it unless a user holds it."""
        self._balls[item.task].position = pos
        key = (item.task, "target")
        gizmo = self._gizmos.get(key)
        if gizmo is None or key in self._held:
            return
        # no _applying guard: viser calls on_update for a client's drag only, and a guard set
        # 40 times a second would drop a user's drag-end that lands in it
        gizmo.position = pos + self.offset
        self._stalks[key].points = self._stalk_points(pos)

    def target_positions(self) -> dict[str, tuple[float, float, float]]:
        """Where each target's ball is drawn [m] (a moving one: at the last record's time)."""
        return {t: _vec3(b.position) for t, b in self._balls.items()}

    # ----------------------------------------------------------------- drags
    def _on_gizmo(self, task: str, field: str):  # type: ignore[no-untyped-def]
        def callback(event: viser.TransformControlsEvent) -> None:
            if event.client is None or self._applying:  # our own pose change: no edit
                return
            pos = self.gizmo_point(task, field)
            self._preview(task, field, pos)
            if event.phase != "end":
                self._held.add((task, field))  # a moving target's gizmo stays under the cursor
                return
            self._held.discard((task, field))
            with self._guard:
                try:
                    self.live.edit(
                        lambda d: edits.patch_task(d, task, parameters={field: list(pos)})
                    )
                    self.edits += 1
                except (EditError, LoopError) as err:
                    self.rejected += 1
                    log.warning("drag of %s.%s refused: %s", task, field, err)
                    self._snap_back(task, field)

        return callback

    def _preview(self, task: str, field: str, pos: tuple[float, float, float]) -> None:
        """The dragged segment follows the gizmo before the edit is made."""
        stalk = self._stalks.get((task, field))
        if stalk is not None:
            stalk.points = self._stalk_points(pos)
        line = self._lines.get(task)
        other_field = "end" if field == "start" else "start"
        if line is None or (task, other_field) not in self._gizmos or field not in ("start", "end"):
            return
        other = self.gizmo_point(task, other_field)
        pts = [pos, other] if field == "start" else [other, pos]
        line.points = np.array([pts], dtype=np.float32)

    def _snap_back(self, task: str, field: str) -> None:
        item = next((i for i in self._items if i.task == task), None)
        gizmo = self._gizmos.get((task, field))
        if item is None or gizmo is None:
            return
        self._applying = True
        try:
            point = getattr(item, "point" if field == "target" else field)
            if isinstance(item, Target) and item.motion is not None:
                point = np.asarray(self._balls[task].position)  # where it moves now
            gizmo.position = np.asarray(point) + self.offset
            self._stalks[(task, field)].points = self._stalk_points(point)
            if isinstance(item, Segment):
                self._lines[task].points = np.array([[item.start, item.end]], dtype=np.float32)
        finally:
            self._applying = False
