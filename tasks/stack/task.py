"""Base classes of the task library (the shape of mink's ``Task``).

A task type is two classes in one file:

* a :class:`TaskSpec` — the pydantic model of its parameters in a stack document, with a
  ``type`` literal (the document's tag) and :meth:`TaskSpec.make`;
* a :class:`Task` — the runtime object that :meth:`TaskSpec.make` builds once per stack, with

  - ``compute_error(ctx) → e`` (m,) in the task's physical units,
  - ``compute_jacobian(ctx) → J`` (m, n) over the whole decision vector, such that
    ``d/dt e(q(t), s(t)) = J·x`` for ``x = (q̇, ṡ)`` — the finite-difference tests check exactly
    this,
  - ``compute_rows(ctx) → Rows(A, lb, ub)`` — the rows ``lb ≤ A x ≤ ub`` the task adds to its
    level, in physical units (see ``row_units``; typical rows: :class:`Task`).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Iterator
from typing import Annotated, Any, ClassVar, Literal, NamedTuple

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationInfo,
    model_validator,
)
from taskstack.errors import FieldError
from taskstack.hlp.problem import Rows
from taskstack.limits import MAX_MAGNITUDE
from taskstack.robot.robot import Robot, name_hint
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.drawing import Drawable


class Task(abc.ABC):
    """A runtime task: error, Jacobian and rows at a :class:`Context`.

    Typical rows: feedback equality ``J x = −K e`` (position, orientation, path), velocity equality
    ``J x = v`` (velocity tasks), one-step-ahead limits ``lo ≤ e + Ts·J x ≤ hi``.

    Attributes:
        name: the task's name in its stack document.
        m: number of rows.
        row_units: units of the rows' bounds (what a violation of this task is measured in).
    """

    row_units: ClassVar[str] = ""
    #: Columns of ``x`` bounded by the task when every row it has is ``a·x_j`` with ``a > 0``
    #: (joint and progress limits); ``None`` for tasks with general rows. Such a task in the
    #: hard level becomes column bounds instead of rows (:meth:`compute_bounds`).
    bound_columns: np.ndarray | None = None

    def __init__(self, name: str, m: int) -> None:
        self.name = name
        self.m = m

    @abc.abstractmethod
    def compute_error(self, ctx: Context) -> np.ndarray:
        """Task error ``e(q, s)`` (m,), physical units."""

    @abc.abstractmethod
    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        """``J`` (m, n) with ``ė = J x`` over the whole decision vector."""

    @abc.abstractmethod
    def compute_rows(self, ctx: Context) -> Rows:
        """Rows ``lb ≤ A x ≤ ub`` (m of them) in physical units."""

    def frames(self) -> tuple[str, ...]:
        """The robot frames the task reads (telemetry reports their velocities)."""
        return ()

    def clearances(self) -> tuple[Clearance, ...]:
        """Distances the task keeps (telemetry reports them; headless metrics check them)."""
        return ()

    def rate_limits(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(velocity columns, |q̈| limits [rad/s²])`` the task imposes, if any: the safe stop
        of a failed step brakes no harder than this."""
        return None

    def write_rows(self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:
        """Write :meth:`compute_rows` into ``A`` (m, n), ``lb``, ``ub`` (m,): views of the
        stack's row buffers, the same every step. Every entry is written. Task types on the
        control loop's path override it to write straight into them (no temporaries)."""
        rows = self.compute_rows(ctx)
        A[...] = rows.A
        lb[...] = rows.lb
        ub[...] = rows.ub

    def write_rows_compiled(
        self, ctx: Context, A: np.ndarray, lb: np.ndarray, ub: np.ndarray
    ) -> None:
        """:meth:`write_rows` by a compiled kernel (:mod:`taskstack.stack.kernels`) for the
        task types that have one; the default is :meth:`write_rows` itself."""
        self.write_rows(ctx, A, lb, ub)

    def write_bounds(self, ctx: Context, lo: np.ndarray, hi: np.ndarray) -> None:
        """Write :meth:`compute_bounds` into ``lo``, ``hi`` (m,) [units of x]."""
        lo[:], hi[:] = self.compute_bounds(ctx)

    def write_bounds_compiled(self, ctx: Context, lo: np.ndarray, hi: np.ndarray) -> None:
        """:meth:`write_bounds` by a compiled kernel where the task type has one."""
        self.write_bounds(ctx, lo, hi)

    def compute_bounds(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        """The rows as bounds ``lo ≤ x[bound_columns] ≤ hi`` [units of x].

        The same constraint as :meth:`compute_rows` (each row divided by its coefficient);
        task types override it with a direct formula for speed.
        """
        if self.bound_columns is None:
            raise TypeError(f"task {self.name!r} has general rows, not bounds")
        rows = self.compute_rows(ctx)
        a = rows.A[np.arange(self.m), self.bound_columns]
        return rows.lb / a, rows.ub / a

    def row_labels(self) -> list[str]:
        """One label per row, ``"<task>[i]"``."""
        return [f"{self.name}[{i}]" for i in range(self.m)]

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, m={self.m})"


class Clearance(NamedTuple):
    """A distance a task keeps: ``‖p_a − p_b‖ ≥ d_min`` between two frame origins."""

    frame_a: str
    frame_b: str
    d_min: float  # [m]

    @property
    def label(self) -> str:
        return f"{self.frame_a}–{self.frame_b}"


# --------------------------------------------------------------------- helpers for tasks
def embed_joint_jacobian(J: np.ndarray, layout: VariableLayout) -> np.ndarray:
    """Pad an (m, nv) joint-space Jacobian with zero columns for the extra variables."""
    out = np.zeros((J.shape[0], layout.n))
    out[:, : layout.nv] = J
    return out


class FrameTask(Task):
    """A task on one robot frame and a subset ``axes`` of x, y, z (``rows_sel``): the base of
    the frame velocity, position and orientation tasks and of path following.

    Attributes:
        frame, fid: the frame's name and index.
        label: row-label prefix of the axes (``v``, ``w``, ``r`` or none).
    """

    label: ClassVar[str] = ""

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        frame: str,
        axes: tuple[str, ...] = ("x", "y", "z"),
    ) -> None:
        super().__init__(name, len(axes))
        self.frame = frame
        self.fid = robot.frame_id(frame)
        self.axes = tuple(axes)
        self.rows_sel = axis_indices(self.axes)
        self.layout = layout

    def frames(self) -> tuple[str, ...]:
        return (self.frame,)

    def embed(self, J: np.ndarray) -> np.ndarray:
        """The task's rows of a 3×nv (or m×nv) joint Jacobian, over the whole x."""
        return embed_joint_jacobian(J[self.rows_sel], self.layout)

    def row_labels(self) -> list[str]:
        return [f"{self.name}[{self.label}{a}]" for a in self.axes]


def equality_rows(A: np.ndarray, b: np.ndarray) -> Rows:
    """``A x = b``."""
    b = np.asarray(b, dtype=float)
    return Rows(A, b, b.copy())


AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def axis_indices(axes: tuple[str, ...]) -> np.ndarray:
    """Row indices of a subset of ``("x", "y", "z")``."""
    return np.array([AXIS_INDEX[a] for a in axes], dtype=int)


def check_axes_length(values: list[float] | None, info: ValidationInfo) -> list[float] | None:
    """Field validator: one value per axis of the (already validated) ``axes`` field."""
    axes = info.data.get("axes")
    if values is not None and axes is not None and len(values) != len(axes):
        raise ValueError(
            f"expected {len(axes)} values (one per axis {''.join(axes)!r}), got {len(values)}"
        )
    return values


# --------------------------------------------------------------------- document field types
def _check_frame(value: str, info: ValidationInfo) -> str:
    robot = (info.context or {}).get("robot")
    if robot is not None and not robot.has_frame(value):
        hint = name_hint(value, robot.frame_names, robot.site_names)
        raise ValueError(f"unknown frame {value!r} on robot {robot.name!r} ({hint})")
    return value


def _check_joint(value: str, info: ValidationInfo) -> str:
    robot = (info.context or {}).get("robot")
    if robot is not None and value not in robot.joint_names:
        raise ValueError(
            f"unknown joint {value!r} on robot {robot.name!r} "
            f"(joints: {', '.join(robot.joint_names)})"
        )
    return value


def _parse_axes(value: Any) -> Any:
    if isinstance(value, str):
        return tuple(value)
    return value


def _unique_axes(value: tuple[str, ...]) -> tuple[str, ...]:
    if len(set(value)) != len(value):
        raise ValueError(f"axes must be distinct, got {''.join(value)!r}")
    return value


FrameName = Annotated[str, AfterValidator(_check_frame)]
"""A frame of the robot (checked when the document is validated with a robot in context)."""

JointName = Annotated[str, AfterValidator(_check_joint)]
"""A 1-DoF joint of the robot (checked like :data:`FrameName`)."""

Axes = Annotated[
    tuple[Literal["x", "y", "z"], ...],
    BeforeValidator(_parse_axes),
    AfterValidator(_unique_axes),
    Field(min_length=1, max_length=3),
]
"""A non-empty subset of the axes, written ``"xy"`` or ``["x", "y"]``."""

Gain = Annotated[float, Field(ge=0.0)]
"""A feedback gain K ≥ 0 [1/s]."""


def _three_values(value: Any) -> Any:
    if isinstance(value, list | tuple) and len(value) != 3:
        raise ValueError(f"expected 3 values (x, y, z), got {len(value)}")
    return value


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_three_values)]
"""A 3-vector, e.g. a point [m]."""


class TaskSpec(BaseModel):
    """Parameters of one task in a stack document (subclass per task type).

    Subclasses set ``type: Literal["..."]`` and implement :meth:`make`. A subclass defined in
    any module of ``taskstack.stack`` becomes a valid ``type`` of the document automatically.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1, max_length=200)
    enabled: bool = True  # a disabled task stays in the document but adds no rows

    @model_validator(mode="after")
    def _numbers_in_range(self) -> TaskSpec:
        """Every number of a task is finite and at most ``MAX_MAGNITUDE`` in size — also for
        a disabled task, whose rows are never built: what was accepted stays loadable."""
        for field, value in self:
            for where, v in _numbers(value, field):
                if not (math.isfinite(v) and abs(v) <= MAX_MAGNITUDE):
                    raise FieldError(where, f"{v!r} is out of range (finite, |x| ≤ "
                                            f"{MAX_MAGNITUDE:g})")  # fmt: skip
        return self

    def make(self, robot: Robot, layout: VariableLayout) -> Task:
        """Build the runtime task for ``robot`` and ``layout``."""
        raise NotImplementedError

    def drawables(self) -> tuple[Drawable, ...]:
        """What a 3D scene shows for this task (:mod:`taskstack.stack.drawing`)."""
        return ()

    def progress_variables(self) -> tuple[str, ...]:
        """Extra decision variables this task refers to (declared into the layout)."""
        return ()


def _numbers(value: Any, where: str) -> Iterator[tuple[str, float]]:
    """``(field, number)`` of every float in a field value (lists and tuples included)."""
    if isinstance(value, float):
        yield where, value
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            yield from _numbers(v, f"{where}.{i}")
