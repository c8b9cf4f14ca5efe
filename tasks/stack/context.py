"""What a task sees: the decision-vector layout and the state of one control step.

Decision vector ``x`` (length ``n = nv + len(extra)``)::

    x = [ q̇ (nv, the robot's velocity order) [rad/s] | ṡ_1 … ṡ_k (progress rates) [1/s] ]

Progress variables ``s_i ∈ [0, 1]`` are dimensionless positions along a path; the solver
returns their rates ``ṡ_i`` and the caller integrates ``s ← s + ṡ·Ts`` like ``q ← q + q̇·Ts``.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from taskstack.robot.robot import Robot


class UnknownVariableError(KeyError):
    """A progress variable that the layout does not declare."""

    def __init__(self, name: str, known: tuple[str, ...]) -> None:
        self.name = name
        self.known = known
        super().__init__(name)

    def __str__(self) -> str:
        return f"unknown variable {self.name!r}; declared: {list(self.known)}"


@dataclass(frozen=True)
class VariableLayout:
    """Columns of the decision vector: ``nv`` joint velocities, then named extra variables."""

    nv: int
    extra: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        """Length of the decision vector."""
        return self.nv + len(self.extra)

    @functools.cached_property
    def extra_names(self) -> frozenset[str]:
        """The extra variables' names as a set."""
        return frozenset(self.extra)

    @property
    def joints(self) -> slice:
        """Columns of the joint velocities."""
        return slice(0, self.nv)

    def index(self, name: str) -> int:
        """Column of an extra variable."""
        try:
            return self.nv + self.extra.index(name)
        except ValueError:
            raise UnknownVariableError(name, self.extra) from None

    def split(self, x: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        """``(q̇, {name: ṡ})`` from a decision vector."""
        x = np.asarray(x, dtype=float)
        return x[: self.nv].copy(), {k: float(x[self.nv + i]) for i, k in enumerate(self.extra)}


class Pose(NamedTuple):
    """A frame pose in world coordinates."""

    position: np.ndarray  # (3,) [m]
    rotation: np.ndarray  # (3, 3) world ← frame


@dataclass(frozen=True)
class StackState:
    """The state a stack is built at (what the simulation loop passes in each step).

    Attributes:
        q: configuration (nq,) [rad].
        qdot_prev: joint velocities commanded at the previous step (nv,) [rad/s]; None = zeros.
        s: progress values ``{name: s}`` [–]; missing names count as 0.
        t: time [s] (used by preset timelines, not by the tasks).
    """

    q: np.ndarray
    qdot_prev: np.ndarray | None = None
    s: Mapping[str, float] = field(default_factory=dict)
    t: float = 0.0


@dataclass
class Context:
    """A robot updated at ``q`` plus everything else a task may read.

    Build it with :meth:`Context.create`, which runs the robot's kinematics exactly once.

    Attributes:
        robot: the robot, already updated at ``q``.
        q: configuration [rad].
        qdot_prev: previous joint velocities [rad/s].
        s: progress values, one per extra variable of ``layout``, in layout order [–].
        ts: control period Ts [s].
        layout: decision-vector layout.
        t: time of the step [s] (time-varying targets, e.g. a progress rate that reverses).
        anchors: reference poses for velocity tasks, ``{frame name: Pose}``. A velocity task's
            error is the frame's displacement from its anchor (its derivative is the velocity
            the task constrains); a frame without an anchor is anchored at its current pose.
    """

    robot: Robot
    q: np.ndarray
    qdot_prev: np.ndarray
    s: np.ndarray
    ts: float
    layout: VariableLayout
    anchors: dict[str, Pose] = field(default_factory=dict)
    t: float = 0.0

    @staticmethod
    def create(
        robot: Robot,
        layout: VariableLayout,
        state: StackState,
        ts: float,
        anchors: dict[str, Pose] | None = None,
    ) -> Context:
        """Update ``robot`` at ``state.q`` and wrap the step's state."""
        robot.update(state.q)
        qdot_prev, s = step_values(layout, state.qdot_prev, state.s)
        return Context(robot, robot.q, qdot_prev, s, float(ts), layout, dict(anchors or {}),
                       float(state.t))  # fmt: skip

    def progress(self, name: str) -> float:
        """Value of a progress variable [–]."""
        return float(self.s[self.layout.index(name) - self.layout.nv])

    def pose(self, frame: str | int) -> Pose:
        """Current pose of a frame."""
        return Pose(self.robot.frame_position(frame), self.robot.frame_rotation(frame))

    def anchor(self, frame: str) -> Pose:
        """Anchor pose of a frame for velocity tasks (default: its current pose)."""
        a = self.anchors.get(frame)
        return self.pose(frame) if a is None else a


def step_values(
    layout: VariableLayout, qdot_prev: np.ndarray | None, s: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray]:
    """``(q̇_prev [rad/s], s [–] in layout order)`` of a step (a :class:`StackState`'s
    ``qdot_prev`` and ``s``), checked against ``layout``.

    Raises:
        ValueError: ``qdot_prev`` of the wrong shape.
        UnknownVariableError: a progress value the layout does not declare.
    """
    nv, extra = layout.nv, layout.extra
    qdot_prev = np.zeros(nv) if qdot_prev is None else np.asarray(qdot_prev, dtype=float)
    if qdot_prev.shape != (nv,):
        raise ValueError(f"qdot_prev has shape {qdot_prev.shape}, expected ({nv},)")
    if s.keys() != layout.extra_names:  # (the usual case: every name, no other)
        unknown = s.keys() - layout.extra_names
        if unknown:
            raise UnknownVariableError(sorted(unknown)[0], extra)
    get = s.get
    return qdot_prev, np.array([float(get(k, 0.0)) for k in extra])
