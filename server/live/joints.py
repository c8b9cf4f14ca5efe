"""Joint positions set by hand on the paused robot (the page's joint sliders).

:class:`SetJoints` carries ``q`` per joint (the robot's joint order, as ``joints`` in the
status) or None to only read them; the loop accepts it only while paused (a running robot is
the controller's), checks the length and every joint's range, and puts the plant there at rest
(:meth:`Session.set_state`: q̇ and the last command zero, progress and time kept), so a resume
continues from it. The reply is a :class:`JointsView` of the robot as it now stands.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from taskstack.server.live.protocol import Command
from taskstack.server.sim.session import Session

SLIDER_SPAN = math.pi  # [rad] the range shown for an unlimited side (a continuous joint)


@dataclass(frozen=True)
class SetJoints(Command):
    """Put the paused robot at ``q`` [rad] (None: read the joints only)."""

    q: tuple[float, ...] | None = None


@dataclass(frozen=True)
class JointsView:
    """The main robot's joints: names, positions [rad] and ranges [rad] (±inf unlimited)."""

    joints: tuple[str, ...]
    q: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    paused: bool


def ranges(session: Session) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's ``(lower, upper)`` position limits [rad], in the robot's joint order."""
    robot = session.robot
    iv = [robot.joint_velocity_index(j) for j in robot.joint_names]
    return robot.q_min[iv], robot.q_max[iv]


def view(session: Session, paused: bool) -> JointsView:
    robot = session.robot
    q, _ = session.read_state()
    lower, upper = ranges(session)
    values = [float(q[robot.joint_position_index(j)]) for j in robot.joint_names]
    return JointsView(tuple(robot.joint_names), tuple(values), tuple(lower.tolist()),
                      tuple(upper.tolist()), paused)  # fmt: skip


def joint_errors(session: Session, q: Sequence[float]) -> list[tuple[str, str]]:
    """What is wrong with ``q`` for ``session``'s robot, as ``(field, message)`` pairs: its
    length, or each joint that is not finite or outside its range (named)."""
    names = session.robot.joint_names
    if len(q) != len(names):
        return [("q", f"expected {len(names)} values (one per joint: {', '.join(names)}), "
                      f"got {len(q)}")]  # fmt: skip
    lower, upper = ranges(session)
    errors = []
    for k, (name, value) in enumerate(zip(names, q, strict=True)):
        if not math.isfinite(value):
            errors.append((f"q.{k}", f"{name}: {value} is not a number of radians"))
        elif not lower[k] <= value <= upper[k]:
            errors.append((f"q.{k}", f"{name}: {value:.6g} rad is outside its range "
                                     f"[{lower[k]:.6g}, {upper[k]:.6g}]"))  # fmt: skip
    return errors


def put_joints(session: Session, q: Sequence[float]) -> None:
    """Put ``session``'s plant at ``q`` (checked by :func:`joint_errors`) at rest."""
    robot = session.robot
    current, _ = session.read_state()
    target = robot.q_from_dict(dict(zip(robot.joint_names, q, strict=True)), default=current)
    session.set_state(target, np.zeros(robot.nv), session.progress, session.t)


__all__ = ["SLIDER_SPAN", "JointsView", "SetJoints", "joint_errors", "put_joints", "view"]
