"""Shared base of the joint-space tasks (limits on q, q̇ and q̈ of a subset of joints).

Error and Jacobian of every joint task: ``e = S q`` [rad] (the selected joint positions) and
``J = [S 0]`` (n columns), so ``ė = S q̇``. Only 1-DoF joints can be selected.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field, ValidationInfo, field_validator
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.task import JointName, Task, TaskSpec


class JointTask(Task):
    """A task on the joints ``joints`` (velocity indices ``iv``, configuration indices ``iq``)."""

    def __init__(self, name: str, robot: Robot, layout: VariableLayout, joints: Sequence[str]):
        super().__init__(name, len(joints))
        self.joints = tuple(joints)
        self.iv = np.array([robot.joint_velocity_index(j) for j in joints], dtype=int)
        self.iq = np.array([robot.joint_position_index(j) for j in joints], dtype=int)
        S = np.zeros((self.m, layout.n))
        S[np.arange(self.m), self.iv] = 1.0
        S.setflags(write=False)
        self._S = S
        self.bound_columns = self.iv

    def compute_error(self, ctx: Context) -> np.ndarray:
        """Selected joint positions ``S q`` [rad]."""
        return ctx.q[self.iq].copy()

    def compute_jacobian(self, ctx: Context) -> np.ndarray:
        """Selection ``[S 0]`` (m, n)."""
        return self._S.copy()

    def row_labels(self) -> list[str]:
        return [f"{self.name}[{j}]" for j in self.joints]


class JointTaskSpec(TaskSpec):
    """Common fields: ``joints`` (None = every 1-DoF joint of the robot, in velocity order)."""

    joints: list[JointName] | None = None

    def joint_list(self, robot: Robot) -> list[str]:
        return list(robot.joint_names) if self.joints is None else list(self.joints)

    @field_validator("limit", "lower", "upper", check_fields=False)
    @classmethod
    def _one_value_per_joint(cls, value: Any, info: ValidationInfo) -> Any:
        """Per-joint vectors must have one value per selected joint (checked with a robot)."""
        if not isinstance(value, list | tuple):
            return value
        joints = info.data.get("joints")
        robot = (info.context or {}).get("robot")
        count = (
            len(joints)
            if joints is not None
            else (len(robot.joint_names) if robot is not None else None)
        )
        if count is not None and len(value) != count:
            raise ValueError(f"expected {count} values (one per joint), got {len(value)}")
        return value


def per_joint(value: float | Sequence[float] | None, default: np.ndarray, iv: np.ndarray):
    """A per-joint vector from a scalar, a list (one per selected joint) or the robot default."""
    if value is None:
        return np.asarray(default, dtype=float)[iv].copy()
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(len(iv), float(arr))
    if arr.shape != (len(iv),):
        raise ValueError(f"expected {len(iv)} values (one per joint), got {arr.shape[0]}")
    return arr.copy()


def number(v: float) -> str:
    """``v`` in a message: six significant digits, ``1.0`` rather than ``1``."""
    text = f"{v:.6g}"
    return text if any(c in text for c in ".einf") else f"{text}.0"


NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


class SymmetricJointLimitTask(JointTask):
    """``|q̇_j − c_j| ≤ w_j`` on the selected joints: one row ``c − w ≤ q̇_j ≤ c + w`` per joint
    [rad/s]. Subclasses give the centre ``c`` and the half-width ``w`` of a step."""

    row_units = "rad/s"

    def __init__(self, name: str, robot: Robot, layout: VariableLayout, joints: Sequence[str],
                 limit: np.ndarray) -> None:  # fmt: skip
        super().__init__(name, robot, layout, joints)
        self.limit = np.asarray(limit, dtype=float)

    def center(self, ctx: Context) -> np.ndarray | float:
        raise NotImplementedError

    def half_width(self, ctx: Context) -> np.ndarray:
        raise NotImplementedError

    def compute_bounds(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        c, w = self.center(ctx), self.half_width(ctx)
        return c - w, c + w

    def compute_rows(self, ctx: Context) -> Rows:
        return Rows(self._S, *self.compute_bounds(ctx))


class SymmetricJointLimitSpec(JointTaskSpec):
    """A ``limit`` per selected joint (a number, a list, or None: the robot's default)."""

    limit: NonNegative | list[NonNegative] | None = None
    task_class: ClassVar[type[SymmetricJointLimitTask]]

    def robot_default(self, robot: Robot) -> np.ndarray:
        raise NotImplementedError

    def make(self, robot: Robot, layout: VariableLayout) -> SymmetricJointLimitTask:
        joints = self.joint_list(robot)
        iv = np.array([robot.joint_velocity_index(j) for j in joints], dtype=int)
        limit = per_joint(self.limit, self.robot_default(robot), iv)
        return self.task_class(self.name, robot, layout, joints, limit)
