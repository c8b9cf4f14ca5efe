"""An infeasible hard level told as the tasks and joints it comes from.

The core names a conflict as :class:`~taskstack.hlp.rows.RowRef` (``hard[3]``, ``bounds[4]``)
of the problem :meth:`CompiledStack.fill` made; a user wrote tasks. :func:`conflict_members`
maps each reference back: a hard row to its task and the task's own row label, a column bound
to the bound tasks whose sides meet there (the largest lower and the smallest upper bound of
the last fill), with the numbers that make them contradict — ``position_limits[joint4]: lower
1.5 > upper 1.0``, or a joint outside its limits that the rate bound cannot bring back in one
step. Cheap (no LP): a failed step can afford it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from taskstack.hlp.rows import Block, RowRef
from taskstack.stack.build import RATE_BOUND_TASK, BoundSource, CompiledStack
from taskstack.stack.joint_acceleration_limit import JointAccelerationLimitTask
from taskstack.stack.joint_position_limit import JointPositionLimitTask
from taskstack.stack.joint_velocity_limit import JointVelocityLimitTask
from taskstack.stack.limit import JointTask, number
from taskstack.stack.progress_limit import ProgressLimitTask
from taskstack.stack.task import Task


class ConflictMember(NamedTuple):
    """One task (and joint, for joint tasks) taking part in a conflict, with why."""

    task: str
    row: int  # the task's own row (0-based): for a joint task, the joint's position in it
    joint: str | None
    message: str

    def __str__(self) -> str:
        return self.message

    def to_json(self) -> dict[str, Any]:
        return {"task": self.task, "row": self.row, "joint": self.joint, "message": self.message}


def _label(task: Task, row: int) -> str:
    labels = task.row_labels()
    return labels[row] if row < len(labels) else f"{task.name}[row {row}]"


def _joint(task: Task, row: int) -> str | None:
    return task.joints[row] if isinstance(task, JointTask) else None


def _bound_text(stack: CompiledStack, src: BoundSource) -> str:
    """What one bound task asks of its column, in its own terms."""
    t, k = src.task, src.row
    label = _label(t, k)
    state = stack.last_state
    if isinstance(t, JointPositionLimitTask):
        lo, hi = t.lower[k], t.upper[k]
        if lo > hi:
            return f"{label}: lower {number(lo)} > upper {number(hi)}"
        q = float(state.q[t.iq[k]]) if state is not None else float("nan")
        where = "outside" if not lo <= q <= hi else "within"
        return f"{label}: q = {number(q)} {where} [{number(lo)}, {number(hi)}]"
    if isinstance(t, JointAccelerationLimitTask):
        return f"{label}: the rate bound {number(t.limit[k])} rad/s²"
    if isinstance(t, JointVelocityLimitTask):
        return f"{label}: |q̇| ≤ {number(t.limit[k])} rad/s"
    if isinstance(t, ProgressLimitTask):
        return f"{label}: {t.progress} within [{number(t.lower)}, {number(t.upper)}]"
    return f"{label}: q̇ within [{number(src.lo)}, {number(src.hi)}]"


def _pair_text(stack: CompiledStack, a: BoundSource, b: BoundSource) -> str:
    """Two bound tasks whose sides cross on one column (``a`` the lower bound's)."""
    pos = a if isinstance(a.task, JointPositionLimitTask) else b
    other = b if pos is a else a
    if isinstance(pos.task, JointPositionLimitTask) and pos is not other:
        text = _bound_text(stack, pos)
        if isinstance(other.task, JointAccelerationLimitTask):
            rate = f"{number(other.task.limit[other.row])} rad/s²"
            reach = (f"the rate bound {rate}" if other.task.name == RATE_BOUND_TASK
                     else f"{_label(other.task, other.row)}'s {rate}")  # fmt: skip
        elif isinstance(other.task, JointVelocityLimitTask):
            reach = f"{_label(other.task, other.row)}'s {number(other.task.limit[other.row])} rad/s"
        else:
            reach = _bound_text(stack, other)
        if "outside" in text:
            return f"{text} and {reach} cannot bring it back within one step"
        return f"{text} and {reach} cannot keep it there next step"
    return f"{_bound_text(stack, a)} and {_bound_text(stack, b)} cannot both hold"


def _column(stack: CompiledStack, col: int) -> tuple[list[BoundSource], str]:
    """The bound tasks that decide column ``col``'s box, and the message."""
    sources = stack.bound_sources(col)
    if not sources:
        return [], f"x[{col}]: its bounds"
    empty = [s for s in sources if s.lo > s.hi]
    if empty:
        return empty[:1], _bound_text(stack, empty[0])
    lo = max(sources, key=lambda s: s.lo)
    hi = min(sources, key=lambda s: s.hi)
    if lo.lo > hi.hi:  # the box is empty: these two alone
        return [lo, hi], _pair_text(stack, lo, hi)
    named = [s for s in (lo, hi) if np.isfinite(s.lo if s is lo else s.hi)]
    named = list(dict.fromkeys(named))
    return named, " and ".join(_bound_text(stack, s) for s in named) or f"x[{col}]"


def conflict_members(
    stack: CompiledStack, rows: Sequence[RowRef]
) -> tuple[tuple[str, ...], tuple[ConflictMember, ...]]:
    """``(one message per member of rows, the tasks involved)`` for a conflict of the
    problem of ``stack``'s last :meth:`~CompiledStack.fill`."""
    messages: list[str] = []
    members: dict[tuple[str, int], ConflictMember] = {}

    def add(task: Task, row: int, message: str) -> None:
        members.setdefault((task.name, row), ConflictMember(task.name, row, _joint(task, row),
                                                            message))  # fmt: skip

    for ref in rows:
        if ref.block == Block.HARD:
            task, k = stack.filled_row_owner(ref.index)
            msg = _label(task, k)
            add(task, k, msg)
        elif ref.block in (Block.BOUNDS, Block.X_LB, Block.X_UB):
            sources, msg = _column(stack, ref.index)
            for s in sources:
                add(s.task, s.row, msg)
        else:  # a rate box handed to the solver beside the stack
            msg = f"{stack.column_name(ref.index)}: the rate box of this call"
        messages.append(msg)
    return tuple(messages), tuple(members.values())
