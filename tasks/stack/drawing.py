"""What a scene draws for a task: geometry in world coordinates, some of it draggable.

Each task type says what it has to show (:meth:`taskstack.stack.task.TaskSpec.drawables`); a
viewer renders these shapes and, for a handle, turns a drag into a change of the task's field
``handle`` (a world point [m]). The viewer needs no knowledge of task types.
"""

from __future__ import annotations

from typing import NamedTuple

from taskstack.stack.target_motion import TargetMotion

Point = tuple[float, float, float]


class Segment(NamedTuple):
    """A straight path ``start → end`` [m], traversed by the progress variable ``progress``;
    both ends are handles (fields ``start`` and ``end``)."""

    task: str
    start: Point
    end: Point
    progress: str


class Clearance(NamedTuple):
    """A distance kept between two frame origins: ``‖p_a − p_b‖ ≥ d_min`` [m]."""

    task: str
    frame_a: str
    frame_b: str
    d_min: float


class Target(NamedTuple):
    """A point a frame is driven to [m]; a handle (field ``target``). With ``motion`` the
    point moves with the step's time, ``motion.at(point, t)`` (``point`` its centre)."""

    task: str
    point: Point
    frame: str
    motion: TargetMotion | None = None


Drawable = Segment | Clearance | Target
