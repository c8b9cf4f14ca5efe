"""What the scene draws on top of the robot: planned paths, progress, gizmos, clearance.

Built from the live stack document (rebuilt when its version changes) and updated every scene
frame from the latest telemetry record. Path end points are transform gizmos; a drag that ends
patches the task's ``start``/``end`` through :class:`server.live.LiveSession` (rejected edits
snap the gizmo back). Programmatic pose changes are guarded so that they never echo back as
edits.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from server.live import LiveError, LiveSession
from server.sim.telemetry import StepRecord
from tasks.robot.robot import Robot
from tasks.stack import StackDocument

log = logging.getLogger(__name__)

PATH_COLOR = (40, 120, 255)
MARKER_COLOR = (255, 200, 0)
OK_COLOR, WARN_COLOR, HIT_COLOR = (40, 200, 80), (255, 160, 0), (230, 40, 40)
GIZMO_SCALE = 0.12  # [m]


@dataclass(frozen=True)
class PathSpec:
    task: str
    frame: str
    progress: str
    start: tuple[float, float, float]
    end: tuple[float, float, float]


@dataclass(frozen=True)
class PairSpec:
    task: str
    frame_a: str
    frame_b: str
    d_min: float  # [m]


def stack_geometry(doc: StackDocument, disabled: tuple[str, ...]) -> tuple[list, list]:
    """The path-following and collision-avoidance tasks of ``doc`` that are enabled."""
    paths, pairs = [], []
    for lv in doc.levels:
        for t in lv.tasks:
            if t.name in disabled:
                continue
            if t.type == "path_following":
                paths.append(PathSpec(t.name, t.frame, t.progress, tuple(t.start), tuple(t.end)))
            elif t.type == "collision_avoidance":
                pairs.append(PairSpec(t.name, t.frame_a, t.frame_b, float(t.d_min)))
    return paths, pairs


def clearance_color(d: float, d_min: float) -> tuple[int, int, int]:
    """Red inside the clearance, orange within 1.5 × d_min, green beyond."""
    if d < d_min:
        return HIT_COLOR
    if d < 1.5 * d_min:
        return WARN_COLOR
    return OK_COLOR


class Overlays:
    """Scene nodes for one stack version (see the module docstring)."""

    def __init__(self, server: viser.ViserServer, live: LiveSession, robot: Robot) -> None:
        self.server = server
        self.live = live
        self.robot = robot
        self.version = -1
        self._handles: list[Any] = []
        self._paths: list[PathSpec] = []
        self._pairs: list[PairSpec] = []
        self._markers: dict[str, Any] = {}
        self._lines: dict[str, Any] = {}
        self._pair_nodes: dict[str, tuple[Any, Any]] = {}
        self._gizmos: dict[tuple[str, str], Any] = {}
        self._guard = threading.Lock()
        self._applying = False  # True while code (not a user) moves a gizmo
        self.edits = 0
        self.rejected = 0

    # ----------------------------------------------------------------- build
    def rebuild(self, doc: StackDocument, disabled: tuple[str, ...], version: int) -> None:
        """Replace every node by those of ``doc`` (called on a new stack version)."""
        self.clear()
        self._paths, self._pairs = stack_geometry(doc, disabled)
        scene = self.server.scene
        for p in self._paths:
            root = f"/overlays/paths/{p.task}"
            pts = np.array([[p.start, p.end]], dtype=float)
            line = scene.add_line_segments(f"{root}/line", pts, PATH_COLOR, thickness=0.006)
            marker = scene.add_icosphere(f"{root}/progress", 0.018, MARKER_COLOR, position=p.start)
            self._lines[p.task] = line
            self._markers[p.task] = marker
            self._handles += [line, marker]
            for end in ("start", "end"):
                g = scene.add_transform_controls(
                    f"{root}/{end}",
                    scale=GIZMO_SCALE,
                    disable_rotations=True,
                    position=getattr(p, end),
                )
                g.on_update(self._on_gizmo(p.task, end))
                self._gizmos[(p.task, end)] = g
                self._handles.append(g)
        for c in self._pairs:
            root = f"/overlays/clearance/{c.task}"
            seg = scene.add_line_segments(
                f"{root}/segment", np.zeros((1, 2, 3)), OK_COLOR, thickness=0.005
            )
            ball = scene.add_icosphere(
                f"{root}/zone", c.d_min, OK_COLOR, opacity=0.12, cast_shadow=False
            )
            self._pair_nodes[c.task] = (seg, ball)
            self._handles += [seg, ball]
        self.version = version

    def clear(self) -> None:
        for h in self._handles:
            h.remove()
        self._handles.clear()
        self._markers.clear()
        self._lines.clear()
        self._pair_nodes.clear()
        self._gizmos.clear()

    # ----------------------------------------------------------------- per frame
    def update(self, rec: StepRecord | None) -> None:
        """Progress markers and clearance from the latest step record (inside atomic())."""
        if rec is None:
            return
        for p in self._paths:
            s = float(np.clip(rec.progress.get(p.progress, 0.0), 0.0, 1.0))
            a, b = np.array(p.start), np.array(p.end)
            self._markers[p.task].position = a + s * (b - a)
        if not self._pairs:
            return
        self.robot.update(rec.q)
        for c in self._pairs:
            pa = self.robot.frame_position(c.frame_a)
            pb = self.robot.frame_position(c.frame_b)
            d = float(np.linalg.norm(pa - pb))
            color = clearance_color(d, c.d_min)
            seg, ball = self._pair_nodes[c.task]
            seg.points = np.array([[pa, pb]], dtype=np.float32)
            seg.colors = np.array([[color, color]], dtype=np.uint8)
            ball.position = pa
            ball.color = color

    # ----------------------------------------------------------------- drags
    def _on_gizmo(self, task: str, end: str):
        def callback(event: viser.TransformControlsEvent) -> None:
            if event.client is None or self._applying:  # our own pose change: no edit
                return
            pos = tuple(float(v) for v in event.target.position)
            line = self._lines.get(task)
            if line is not None:  # live preview of the dragged segment
                other = self._gizmos.get((task, "end" if end == "start" else "start"))
                if other is not None:
                    pts = [pos, tuple(other.position)] if end == "start" else [
                        tuple(other.position), pos]  # fmt: skip
                    line.points = np.array([pts], dtype=np.float32)
            if event.phase != "end":
                return
            with self._guard:
                try:
                    self.live.patch_task(task, parameters={end: list(pos)})
                    self.edits += 1
                except LiveError as err:
                    self.rejected += 1
                    log.warning("drag of %s.%s rejected: %s", task, end, err)
                    self._snap_back(task, end)

        return callback

    def _snap_back(self, task: str, end: str) -> None:
        spec = next((p for p in self._paths if p.task == task), None)
        gizmo = self._gizmos.get((task, end))
        if spec is None or gizmo is None:
            return
        self._applying = True
        try:
            gizmo.position = getattr(spec, end)
            self._lines[task].points = np.array([[spec.start, spec.end]], dtype=np.float32)
        finally:
            self._applying = False
