"""A stack made ready for one simulated robot: compiled once, checked before it is installed.

:func:`compile_plan` turns a stack document into a :class:`Plan` (the compiled stack and what
a step derives from it: rate limits for the safe stop, clearance pairs, task frames, MuJoCo
substeps); :func:`check_rows` and :func:`hard_conflict` say whether it can run from a state.
Every refusal is a :class:`StackRefused` naming the document's field.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import ValidationError
from taskstack.hlp.diagnose import conflicting_set
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.rows import Block
from taskstack.limits import MAX_MAGNITUDE, MAX_TS
from taskstack.stack import CompiledStack, InitialState, StackDocument, compile_stack
from taskstack.stack.build import TaskRow
from taskstack.stack.edits import validation_errors

if TYPE_CHECKING:
    from taskstack.robot import Robot


class StackRefused(ValueError):
    """A stack a session cannot run; ``errors`` are ``(field, message)`` pairs of the
    document (``levels.0``, ``solver.ts``), ``conflict`` the hard rows that contradict each
    other at the current state (an irreducible set), if that is why."""

    def __init__(self, errors: list[tuple[str, str]], conflict: tuple[TaskRow, ...] = ()):
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.errors = errors
        self.conflict = conflict


@dataclass(frozen=True)
class Plan:
    """A compiled stack and what the session derives from it once."""

    stack: CompiledStack
    rate_limit: np.ndarray  # [rad/s²] per velocity coordinate, for the safe stop
    pairs: tuple[tuple[str, int, int], ...]  # clearances: (label, frame a, frame b)
    frames: tuple[tuple[str, int], ...]  # task frames for velocity telemetry
    substeps: int  # MuJoCo steps per control step

    @property
    def document(self) -> StackDocument:
        return self.stack.document


def compile_plan(
    doc: StackDocument | dict[str, Any], robot: Robot, start: InitialState, timestep: float
) -> Plan:
    """Compile ``doc`` for ``robot`` (from ``start`` when it names no start state), its
    period a multiple of the MuJoCo ``timestep`` [s].

    Raises:
        StackRefused: unknown frames or joints, a period that is not a multiple of the
            MuJoCo timestep (or over ``MAX_TS``), a task that cannot be built.
    """
    try:
        if isinstance(doc, dict):
            doc = StackDocument.model_validate(doc)
        if doc.start is None:  # the document says where it starts from
            doc = doc.model_copy(update={"start": start})
        stack = compile_stack(doc, robot)
    except ValidationError as err:
        raise StackRefused(validation_errors(err)) from None
    except (KeyError, ValueError) as err:
        raise StackRefused([("levels", f"cannot build the stack: {err}")]) from None
    ts = stack.ts
    if not ts <= MAX_TS:
        raise StackRefused([("solver.ts", f"{ts} s is too long (at most {MAX_TS} s)")])
    n_sub = round(ts / timestep)
    if n_sub < 1 or abs(n_sub * timestep - ts) > 1e-9:
        raise StackRefused([("solver.ts", f"{ts} s is not a multiple of the MuJoCo "
                                          f"timestep {timestep} s")])  # fmt: skip
    rate = np.full(robot.nv, np.inf)
    pairs, frames = [], {}
    names = robot.model.frames
    for task in (t for lvl in (stack.hard, *stack.levels) for t in lvl.tasks):
        limits = task.rate_limits()
        if limits is not None:
            rate[limits[0]] = np.minimum(rate[limits[0]], limits[1])
        for c in task.clearances():
            a, b = robot.frame_id(c.frame_a), robot.frame_id(c.frame_b)
            pairs.append((f"{names[a].name}–{names[b].name}", a, b))
        for f in task.frames():
            frames.setdefault(f, robot.frame_id(f))
    rate = np.where(np.isfinite(rate), rate, robot.a_max)
    return Plan(stack, rate, tuple(pairs), tuple(frames.items()), n_sub)


def check_rows(problem: HierarchicalProblem) -> None:
    """Every level's rows finite and of a sane size (at most ``MAX_MAGNITUDE``).

    Raises:
        StackRefused: naming the level (``levels.k``).
    """
    blocks = [("levels.0", problem.hard)] + [
        (f"levels.{k + 1}", lv.rows) for k, lv in enumerate(problem.levels)
    ]
    with np.errstate(all="ignore"):  # huge numbers are reported, not warned about
        for where, (A, lb, ub) in blocks:
            if not (np.isfinite(A).all() and not np.isnan(lb).any() and not np.isnan(ub).any()):
                raise StackRefused([(where, "its rows are not finite at the current state")])
            big = max(np.abs(A).max(initial=0.0), _finite_max(lb), _finite_max(ub))
            if big > MAX_MAGNITUDE:
                raise StackRefused([(where, f"row entries up to {big:.3g}, at most "
                                            f"{MAX_MAGNITUDE:g}")])  # fmt: skip


def hard_conflict(stack: CompiledStack, problem: HierarchicalProblem) -> tuple[TaskRow, ...]:
    """The hard rows of ``problem`` (every hard task as rows) that contradict each other, as
    task rows — an irreducible set; () when the hard level is feasible."""
    hard_only = HierarchicalProblem(n=problem.n, levels=(), hard=problem.hard)
    found = conflicting_set(hard_only)
    if found is None or not found.rows:
        return ()
    return tuple(stack.hard_row_owner(r.index) for r in found.rows if r.block == Block.HARD)


def _finite_max(v: np.ndarray) -> float:
    a = np.abs(v[np.isfinite(v)])
    return float(a.max(initial=0.0))
