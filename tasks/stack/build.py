"""From (stack document, robot, state) to the core's :class:`HierarchicalProblem`.

Per control step the simulation loop calls :meth:`CompiledStack.fill`::

    compiled = compile_stack(doc, robot)          # once per stack (validates names, makes tasks)
    problem = compiled.fill(StackState(q, qdot_prev, s))      # every step: buffers refreshed
    x = solver.solve(problem).x                   # the core (a kept Solver)
    qdot, sdot = compiled.layout.split(x)

Layout: ``x = [q̇ (robot.nv) | ṡ (doc.progress_variables())]``. Level 0 of the document is the
hard level (plus ``|q̇ − q̇_prev| ≤ rate_bound·Ts`` if the solver settings set ``rate_bound``);
levels 1… become ``problem.levels`` in order, with their names and γ. Rows are in physical
units; pass ``normalize=True`` to :meth:`CompiledStack.problem` for the letter's unit-norm rows
(:mod:`taskstack.stack.normalize`). Two forms of the problem: :class:`CompiledStack`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.robot.robot import Robot
from taskstack.stack import kernels
from taskstack.stack.context import Context, Pose, StackState, VariableLayout, step_values
from taskstack.stack.document import StackDocument
from taskstack.stack.fused import FusedFill
from taskstack.stack.joint_acceleration_limit import JointAccelerationLimitTask
from taskstack.stack.normalize import normalize_problem
from taskstack.stack.task import Task

RATE_BOUND_TASK = "rate_bound"


class TaskRow(NamedTuple):
    """Row ``row`` (0-based) of task ``task``: what a problem row stands for."""

    task: str
    row: int

    def __str__(self) -> str:
        return f"{self.task}[{self.row}]"


class BoundSource(NamedTuple):
    """Row ``row`` of bound task ``task`` on one column, and its ``[lo, hi]`` at the last
    :meth:`CompiledStack.fill` [units of x]."""

    task: Task
    row: int
    lo: float
    hi: float


@dataclass(frozen=True)
class CompiledLevel:
    name: str
    gamma: float | None
    tasks: tuple[Task, ...]

    @property
    def m(self) -> int:
        return sum(t.m for t in self.tasks)


def _slices(tasks: list[Task]) -> list[slice]:
    """Consecutive row slices, one per task."""
    starts = np.cumsum([0] + [t.m for t in tasks]).tolist()
    return [slice(a, b) for a, b in itertools.pairwise(starts)]


class _Buffer:
    """Rows of a list of tasks, one slice per task, allocated once; ``compiled``: written by
    the tasks' kernels (:meth:`Task.write_rows_compiled`), else by their numpy reference."""

    def __init__(self, tasks: list[Task], n: int, *, compiled: bool = True) -> None:
        m = sum(t.m for t in tasks)
        self.rows = Rows(np.zeros((m, n)), np.zeros(m), np.zeros(m))
        self.slices = _slices(tasks)
        self.tasks = tasks
        self._writes = [
            (t.write_rows_compiled if compiled else t.write_rows, *self.view(sl))
            for t, sl in zip(tasks, self.slices, strict=True)
        ]

    def fill(self, ctx: Context) -> None:
        for write, A, lb, ub in self._writes:
            write(ctx, A, lb, ub)

    def view(self, sl: slice) -> Rows:
        A, lb, ub = self.rows
        return Rows(A[sl], lb[sl], ub[sl])


@dataclass
class CompiledStack:
    """A stack document bound to a robot: runtime tasks and the variable layout.

    Two forms of the same problem:

    * :meth:`CompiledStack.fill` — for the loop. The hard tasks whose rows each bound one variable
      (joint and progress limits: ``Task.bound_columns``) write *bounds* on x, the others write
      rows; every task writes into buffers allocated once per stack, and the returned problem (the
      same object every step, ``stacked`` set) is valid until the next ``fill``.
    * :meth:`CompiledStack.problem` — fresh arrays, every hard task as rows (the letter's counts,
      e.g. 46 hard rows for the dual arm). Its hard rows are what :meth:`hard_row_owner` names,
      which is what a conflict report needs.

    ``compiled``: :meth:`fill` writes through the tasks' compiled kernels
    (:mod:`taskstack.stack.kernels`, the default unless ``TASKSTACK_KERNELS=numpy``); False:
    through their numpy code, the reference the kernels are tested against.
    """

    document: StackDocument
    robot: Robot
    layout: VariableLayout
    hard: CompiledLevel
    levels: tuple[CompiledLevel, ...]
    compiled: bool = field(default_factory=kernels.enabled)

    def __post_init__(self) -> None:
        n, compiled = self.layout.n, self.compiled
        self._bound_tasks = [t for t in self.hard.tasks if t.bound_columns is not None]
        self._hard_rows = _Buffer([t for t in self.hard.tasks if t.bound_columns is None], n,
                                  compiled=compiled)  # fmt: skip
        soft_tasks = [t for lvl in self.levels for t in lvl.tasks]
        self._soft = _Buffer(soft_tasks, n, compiled=compiled)
        self._lo, self._hi = np.full(n, -np.inf), np.full(n, np.inf)
        # Every bound task's (lo, hi) in one buffer: two scatter-reductions per step.
        self._bound_slices = _slices(self._bound_tasks)
        self._bound_cols = np.concatenate(
            [t.bound_columns for t in self._bound_tasks] or [np.zeros(0, dtype=int)]
        ).astype(int)
        self._bound_lo = np.zeros(self._bound_cols.size)
        self._bound_hi = np.zeros(self._bound_cols.size)
        self._bound_writes = [
            (t.write_bounds_compiled if compiled else t.write_bounds, self._bound_lo[sl],
             self._bound_hi[sl])
            for t, sl in zip(self._bound_tasks, self._bound_slices, strict=True)
        ]  # fmt: skip
        # Each bound task's worst entry in one reduceat over the tasks that own entries (a task
        # without any reports 0).
        self._bound_names = [t.name for t in self._bound_tasks]
        owning = [
            (t.name, sl.start)
            for t, sl in zip(self._bound_tasks, self._bound_slices, strict=True)
            if sl.stop > sl.start
        ]
        self._bound_owners = [name for name, _ in owning]
        self._bound_starts = np.array([start for _, start in owning], dtype=np.intp)
        # Who wrote what, for conflict reports (built once): the filled problem's hard rows
        # and, per column, the bound-buffer entries that bound it.
        self._filled_rows = [(t, k) for t in self._hard_rows.tasks for k in range(t.m)]
        self._column_entries: list[list[tuple[Task, int, int]]] = [[] for _ in range(n)]
        for t, sl in zip(self._bound_tasks, self._bound_slices, strict=True):
            for k, pos in enumerate(range(sl.start, sl.stop)):
                self._column_entries[int(self._bound_cols[pos])].append((t, k, pos))
        # the state of the last problem built (or its fields, from fill_at: made on demand)
        self._last_state: StackState | tuple | None = None
        levels, start = [], 0
        for lvl in self.levels:
            sl = slice(start, start + lvl.m)
            levels.append(Level(lvl.name, self._soft.view(sl), lvl.gamma))
            start += lvl.m
        self.refresh()
        self._filled = HierarchicalProblem(
            n=n, levels=tuple(levels), hard=self._hard_rows.rows, x_lb=self._lo, x_ub=self._hi,
            stacked=self._soft.rows,
        )  # fmt: skip

    def refresh(self) -> None:
        """Read the tasks' parameters again into the fused fill's tables (built at compile):
        needed only after changing a compiled task in place, which no edit does (an edit
        compiles a new stack)."""
        self._fused: FusedFill | None = None
        if self.compiled:  # the common task types in one kernel call, the others by their own
            soft = [(t, sl.start) for t, sl in zip(self._soft.tasks, self._soft.slices,
                                                   strict=True)]  # fmt: skip
            self._fused = FusedFill.build(self.robot, self.layout.nv, self.ts, self._bound_tasks,
                                          soft)  # fmt: skip
            if self._fused is not None:
                self._fused.bind(self._bound_cols, self._bound_lo, self._bound_hi, self._lo,
                                 self._hi, *self._soft.rows)  # fmt: skip
        rest = {id(t) for t in self._fused.rest} if self._fused is not None else set()
        self._rest_writes = [w for t, w in zip(self._soft.tasks, self._soft._writes, strict=True)
                             if id(t) in rest]  # fmt: skip
        self._with_context = bool(self._rest_writes or self._hard_rows.tasks)

    @property
    def last_state(self) -> StackState | None:
        """The state of the last problem built (None before the first)."""
        state = self._last_state
        if isinstance(state, tuple):
            state = self._last_state = StackState(*state)
        return state

    @property
    def n(self) -> int:
        return self.layout.n

    @property
    def ts(self) -> float:
        """Control period [s]."""
        return self.document.solver.ts

    @property
    def level_names(self) -> list[str]:
        return [lvl.name for lvl in self.levels]

    def row_labels(self) -> tuple[list[str], list[list[str]]]:
        """``(hard labels, [labels of each relaxable level])``, one label per row of
        :meth:`problem` (every hard task as rows)."""

        def labels(lvl: CompiledLevel) -> list[str]:
            return [lab for t in lvl.tasks for lab in t.row_labels()]

        return labels(self.hard), [labels(lvl) for lvl in self.levels]

    def hard_row_owner(self, r: int) -> TaskRow:
        """The task row behind row ``r`` of :meth:`problem`'s hard level."""
        for task in self.hard.tasks:
            if r < task.m:
                return TaskRow(task.name, r)
            r -= task.m
        raise IndexError(f"the hard level has {self.hard.m} rows")

    def filled_row_owner(self, r: int) -> tuple[Task, int]:
        """The task and its row behind hard row ``r`` of :meth:`fill`'s problem."""
        return self._filled_rows[r]

    def bound_sources(self, col: int) -> list[BoundSource]:
        """The bound tasks' entries on column ``col`` of :meth:`fill`'s box, as last filled."""
        lo, hi = self._bound_lo, self._bound_hi
        return [BoundSource(t, k, float(lo[p]), float(hi[p]))
                for t, k, p in self._column_entries[col]]  # fmt: skip

    def column_name(self, col: int) -> str:
        """``q̇[joint]`` or ``ṡ[variable]`` for column ``col`` of x."""
        nv = self.layout.nv
        if col >= nv:
            return f"ṡ[{self.layout.extra[col - nv]}]"
        names = {self.robot.joint_velocity_index(j): j for j in self.robot.joint_names}
        return f"q̇[{names.get(col, col)}]"

    def context(self, state: StackState, anchors: dict[str, Pose] | None = None) -> Context:
        """Update the robot at ``state.q`` (once) and return the step's context."""
        self._last_state = state
        return Context.create(self.robot, self.layout, state, self.ts, anchors)

    def rows_at(self, ctx: Context) -> tuple[Rows, list[Rows]]:
        """Hard rows (every hard task as rows) and the rows of every relaxable level at ``ctx``."""
        n = self.layout.n
        hard = _stack([t.compute_rows(ctx) for t in self.hard.tasks], n)
        return hard, [_stack([t.compute_rows(ctx) for t in lvl.tasks], n) for lvl in self.levels]

    def problem(self, state: StackState, *, normalize: bool = False) -> HierarchicalProblem:
        """The hierarchical problem of one step, fresh arrays, every hard task as rows."""
        ctx = self.context(state)
        hard, levels = self.rows_at(ctx)
        problem = HierarchicalProblem(
            n=self.layout.n,
            levels=tuple(
                Level(lvl.name, rows, lvl.gamma)
                for lvl, rows in zip(self.levels, levels, strict=True)
            ),
            hard=hard,
        )
        return normalize_problem(problem).problem if normalize else problem

    def fill(self, state: StackState) -> HierarchicalProblem:
        """The problem of one step in the kept buffers (bounds for the bound tasks).

        The same object every call, valid until the next call: hand it to a kept ``Solver``.
        """
        if self._fused is not None:
            problem = self.fill_at(state.q, state.qdot_prev, state.s, state.t)
            self._last_state = state
            return problem
        ctx = self.context(state)
        lo, hi, b_lo, b_hi = self._lo, self._hi, self._bound_lo, self._bound_hi
        for write, task_lo, task_hi in self._bound_writes:
            write(ctx, task_lo, task_hi)
        if self.compiled:
            kernels.box_of_entries(self._bound_cols, b_lo, b_hi, lo, hi)
        else:
            lo.fill(-np.inf)
            hi.fill(np.inf)
            np.maximum.at(lo, self._bound_cols, b_lo)
            np.minimum.at(hi, self._bound_cols, b_hi)
        self._hard_rows.fill(ctx)
        self._soft.fill(ctx)
        return self._filled

    def fill_at(self, q: np.ndarray, qdot_prev: np.ndarray | None, s: Mapping[str, float],
                t: float) -> HierarchicalProblem:  # fmt: skip
        """:meth:`fill` at ``StackState(q, qdot_prev, s, t)``, without making the state object
        on the control loop's path (:attr:`last_state` makes it when asked)."""
        fused = self._fused
        if fused is None:
            return self.fill(StackState(q, qdot_prev, s, t))
        self._last_state = (q, qdot_prev, s, t)
        robot, layout = self.robot, self.layout
        robot.update(q)
        qdot, s_values = step_values(layout, qdot_prev, s)
        t = float(t)
        fused.run(robot.q, qdot, s_values, t)
        if self._with_context:
            # the tasks the kernel leaves to their writers see the step's context
            ctx = Context(robot, robot.q, qdot, s_values, float(self.ts), layout, {}, t)
            for write, A, lb, ub in self._rest_writes:
                write(ctx, A, lb, ub)
            self._hard_rows.fill(ctx)
        return self._filled

    def hard_violation(self, x: np.ndarray) -> float:
        """Largest violation of the hard level at ``x`` (as :meth:`hard_violation_by_task`)."""
        xc = x.take(self._bound_cols)
        # (ufunc reductions called directly: ndarray.max's Python wrapper costs as much)
        worst = float(_MAX(np.maximum(self._bound_lo - xc, xc - self._bound_hi), initial=0.0))
        if self._hard_rows.tasks:
            A, lb, ub = self._hard_rows.rows
            ax = A @ x
            with np.errstate(invalid="ignore"):
                worst = max(worst, float(_MAX(np.maximum(lb - ax, ax - ub))))
        return max(worst, 0.0)

    def hard_violation_by_task(self, x: np.ndarray) -> dict[str, float]:
        """Largest violation of each hard task at ``x``, for the step of the last :meth:`fill`:
        bound tasks in units of x (rad/s, 1/s), row tasks in their row units."""
        xc = x.take(self._bound_cols)
        worst = np.maximum(self._bound_lo - xc, xc - self._bound_hi)
        out = dict.fromkeys(self._bound_names, 0.0)
        if self._bound_starts.size:
            per_task = np.maximum(np.maximum.reduceat(worst, self._bound_starts), 0.0)
            out.update(zip(self._bound_owners, per_task.tolist(), strict=True))
        buf = self._hard_rows
        for task, sl in zip(buf.tasks, buf.slices, strict=True):
            A, lb, ub = buf.view(sl)
            ax = A @ x
            with np.errstate(invalid="ignore"):
                v = np.maximum(0.0, np.maximum(lb - ax, ax - ub))
            out[task.name] = float(_MAX(v, initial=0.0))
        return out


_MAX = np.maximum.reduce


def _stack(blocks: list[Rows], n: int) -> Rows:
    if not blocks:
        return Rows.empty(n)
    if len(blocks) == 1:
        return blocks[0]
    return Rows(
        np.concatenate([b.A for b in blocks], axis=0),
        np.concatenate([b.lb for b in blocks]),
        np.concatenate([b.ub for b in blocks]),
    )


def compile_stack(
    document: StackDocument, robot: Robot, *, compiled: bool | None = None
) -> CompiledStack:
    """Validate ``document`` against ``robot`` and instantiate its tasks (``compiled``: see
    :class:`CompiledStack`; None: :func:`taskstack.stack.kernels.enabled`).

    Raises:
        pydantic.ValidationError: unknown frame or joint (the location names the field), or a
            per-joint vector of the wrong length.
    """
    doc = document.for_robot(robot)
    layout = VariableLayout(robot.nv, doc.progress_variables())

    def make(level_index: int) -> CompiledLevel:
        spec = doc.levels[level_index]
        gamma = spec.gamma if spec.gamma is not None else doc.solver.gamma
        tasks = tuple(t.make(robot, layout) for t in spec.tasks if t.enabled)
        return CompiledLevel(spec.name, gamma, tasks)

    hard = make(0)
    if doc.solver.rate_bound is not None:
        rate = JointAccelerationLimitTask(
            RATE_BOUND_TASK,
            robot,
            layout,
            robot.joint_names,
            np.full(len(robot.joint_names), doc.solver.rate_bound),
        )
        hard = CompiledLevel(hard.name, None, (*hard.tasks, rate))
    levels = tuple(make(i) for i in range(1, len(doc.levels)))
    return CompiledStack(doc, robot, layout, hard, levels,
                         kernels.enabled() if compiled is None else compiled)  # fmt: skip


def build_problem(
    document: StackDocument, robot: Robot, state: StackState, *, normalize: bool = False
) -> HierarchicalProblem:
    """One-shot :func:`compile_stack` + :meth:`CompiledStack.problem`."""
    return compile_stack(document, robot).problem(state, normalize=normalize)
