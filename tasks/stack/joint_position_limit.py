"""Joint position limits one step ahead: ``q_min ≤ q + q̇·Ts ≤ q_max``.

Rows (one per joint, in [rad], the letter's form)::

    q_min − q  ≤  Ts · q̇  ≤  q_max − q

With ``brake_acceleration`` ``a`` [rad/s²] the joint must also be able to stop before
the limit: after this step it travels ``q̇·Ts`` and then ``q̇²/(2a)`` while braking, so

    q̇ ≤ a·(√(Ts² + 2·d/a) − Ts),   d = q_max − q   (and the mirror image at q_min).

Why the braking rows: :class:`JointPositionLimitTask`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationInfo, model_validator
from taskstack.errors import FieldError
from taskstack.hlp.problem import Rows
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context, VariableLayout
from taskstack.stack.limit import JointTask, JointTaskSpec, number, per_joint


class JointPositionLimitTask(JointTask):
    """``q_min ≤ q + q̇·Ts ≤ q_max`` on the selected joints.

    Without it, acceleration (rate) bounds and the one-step rows contradict each other
    whenever a joint runs at speed toward its limit: the hard level turns infeasible a
    few steps before the limit (seen on the dual arm). Use ``a`` at most the joint's
    acceleration limit.
    """

    row_units = "rad"

    def __init__(
        self,
        name: str,
        robot: Robot,
        layout: VariableLayout,
        joints: Sequence[str],
        lower: np.ndarray,
        upper: np.ndarray,
        brake_acceleration: np.ndarray | None = None,
    ) -> None:
        super().__init__(name, robot, layout, joints)
        self.lower = np.asarray(lower, dtype=float)  # [rad]
        self.upper = np.asarray(upper, dtype=float)  # [rad]
        self.brake = None if brake_acceleration is None else np.asarray(brake_acceleration, float)
        self._brake_cache: tuple[float, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None
        # Both sides in one vector: d = side·(limit − q) = (q_max − q, q − q_min).
        self._iq2 = np.concatenate([self.iq, self.iq])
        self._limit2 = np.concatenate([self.upper, self.lower])
        self._side2 = np.concatenate([np.ones(self.iq.size), -np.ones(self.iq.size)])
        self._no_brake = (self._side2, self._side2, self._side2)  # unread without a brake

    def _travel(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        """How far each joint may move this step, ``(lo, hi)`` [rad]."""
        d = self._distances(ctx)
        m = self.iq.size
        return -d[m:], d[:m]

    def _distances(self, ctx: Context) -> np.ndarray:
        """``(hi, −lo)``: how far each joint may move toward its upper, then its lower limit
        this step [rad]."""
        d = self._limit2 - ctx.q.take(self._iq2)
        d *= self._side2
        if self.brake is None:
            return d
        # a·Ts·(√(Ts² + 2d/a) − Ts) = √((a·Ts²)² + 2a·Ts²·d) − a·Ts² (constants per Ts).
        k = self._brake_terms(ctx.ts)
        stop = np.sqrt(k[0] + k[1] * np.maximum(d, 0.0)) - k[2]
        return np.minimum(d, stop, out=d)

    def _brake_terms(self, ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``((a·Ts²)², 2a·Ts², a·Ts²)`` for both sides, kept for the last ``ts``."""
        cached = self._brake_cache
        if cached is None or cached[0] != ts:
            assert self.brake is not None
            a = np.concatenate([self.brake, self.brake])
            at2 = a * ts**2
            cached = (ts, (at2**2, 2.0 * at2, at2))
            self._brake_cache = cached
        return cached[1]

    def compute_rows(self, ctx: Context) -> Rows:
        return Rows(ctx.ts * self._S, *self._travel(ctx))

    def write_bounds_compiled(self, ctx: Context, lo: np.ndarray, hi: np.ndarray) -> None:
        k = self._no_brake if self.brake is None else self._brake_terms(ctx.ts)
        kernels.position_bounds(ctx.q, self._iq2, self._limit2, self._side2, *k,
                                self.brake is not None, 1.0 / ctx.ts, lo, hi)  # fmt: skip

    def compute_bounds(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        r = self._distances(ctx)
        r *= 1.0 / ctx.ts  # [rad/s]
        m = self.iq.size
        return -r[m:], r[:m]


_Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]


class JointPositionLimitSpec(JointTaskSpec):
    """``type: joint_position_limit``; ``lower``/``upper`` default to the robot's limits [rad]."""

    type: Literal["joint_position_limit"]
    lower: float | list[float] | None = None  # [rad]
    upper: float | list[float] | None = None  # [rad]
    brake_acceleration: _Positive | list[_Positive] | None = None  # [rad/s²] None: letter's rows

    @model_validator(mode="after")
    def _ordered(self, info: ValidationInfo) -> JointPositionLimitSpec:
        """``lower ≤ upper`` on every joint (a side left out is the robot's, when known)."""
        robot = (info.context or {}).get("robot")
        joints = self.joints if self.joints is not None else (
            list(robot.joint_names) if robot is not None else None)  # fmt: skip
        count = next((len(v) for v in (self.lower, self.upper, joints) if isinstance(v, list)),
                     1)  # fmt: skip
        for k in range(count):
            lo, lo_field = _side(self.lower, "lower", k, robot, joints, "q_min")
            hi, hi_field = _side(self.upper, "upper", k, robot, joints, "q_max")
            if lo is not None and hi is not None and lo > hi:
                joint = joints[k] if joints is not None and k < len(joints) else str(k)
                field = hi_field if isinstance(self.upper, list) else lo_field
                why = f"{self.name}[{joint}]: lower {number(lo)} > upper {number(hi)}"
                raise FieldError(field, why)
        return self

    def make(self, robot: Robot, layout: VariableLayout) -> JointPositionLimitTask:
        joints = self.joint_list(robot)
        iv = np.array([robot.joint_velocity_index(j) for j in joints], dtype=int)
        return JointPositionLimitTask(
            self.name,
            robot,
            layout,
            joints,
            per_joint(self.lower, robot.q_min, iv),
            per_joint(self.upper, robot.q_max, iv),
            None if self.brake_acceleration is None
            else per_joint(self.brake_acceleration, robot.a_max, iv),
        )  # fmt: skip


def _side(value: float | list[float] | None, field: str, k: int, robot: Robot | None,
          joints: list[str] | None, default: str) -> tuple[float | None, str]:  # fmt: skip
    """Joint ``k``'s bound on one side and the field it comes from (None: not known here)."""
    if isinstance(value, list):
        return (value[k] if k < len(value) else None), f"{field}.{k}"
    if value is not None:
        return float(value), field
    if robot is None or joints is None or k >= len(joints) or joints[k] not in robot.joint_names:
        return None, field
    return float(getattr(robot, default)[robot.joint_velocity_index(joints[k])]), field
