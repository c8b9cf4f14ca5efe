"""From (stack document, robot, state) to the core's :class:`HierarchicalProblem`.

Per control step the simulation loop calls :meth:`CompiledStack.problem` (or the one-shot
:func:`build_problem`)::

    compiled = compile_stack(doc, robot)          # once per stack (validates names, makes tasks)
    problem = compiled.problem(StackState(q, qdot_prev, s))   # every step
    x = solve(problem, ...)                       # the core
    qdot, sdot = compiled.layout.split(x)

Layout: ``x = [q̇ (robot.nv) | ṡ (doc.progress_variables())]``. Level 0 of the document becomes
``problem.hard`` (plus ``|q̇ − q̇_prev| ≤ rate_bound·Ts`` rows if the solver settings set
``rate_bound``); levels 1… become ``problem.levels`` in order, with their names and γ. Rows are in
physical units; pass ``normalize=True`` for the letter's unit-norm rows
(:mod:`tasks.stack.normalize`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tasks.hlp.problem import HierarchicalProblem, Level, Rows
from tasks.robot.robot import Robot
from tasks.stack.context import Context, Pose, StackState, VariableLayout
from tasks.stack.document import StackDocument
from tasks.stack.joint_acceleration_limit import JointAccelerationLimitTask
from tasks.stack.normalize import normalize_problem
from tasks.stack.task import Task

RATE_BOUND_TASK = "rate_bound"


@dataclass(frozen=True)
class CompiledLevel:
    name: str
    gamma: float | None
    tasks: tuple[Task, ...]

    @property
    def m(self) -> int:
        return sum(t.m for t in self.tasks)


@dataclass
class CompiledStack:
    """A stack document bound to a robot: runtime tasks and the variable layout."""

    document: StackDocument
    robot: Robot
    layout: VariableLayout
    hard: CompiledLevel
    levels: tuple[CompiledLevel, ...]

    @property
    def n(self) -> int:
        return self.layout.n

    @property
    def dt(self) -> float:
        return self.document.solver.ts

    @property
    def level_names(self) -> list[str]:
        return [lvl.name for lvl in self.levels]

    def row_labels(self) -> tuple[list[str], list[list[str]]]:
        """``(hard labels, [labels of each relaxable level])``, one label per row."""

        def labels(lvl: CompiledLevel) -> list[str]:
            return [lab for t in lvl.tasks for lab in t.row_labels()]

        return labels(self.hard), [labels(lvl) for lvl in self.levels]

    def context(self, state: StackState, anchors: dict[str, Pose] | None = None) -> Context:
        """Update the robot at ``state.q`` (once) and return the step's context."""
        return Context.create(self.robot, self.layout, state, self.dt, anchors)

    def rows_at(self, ctx: Context) -> tuple[Rows, list[Rows]]:
        """Hard rows and the rows of every relaxable level at ``ctx``."""
        n = self.layout.n
        hard = _stack([t.compute_rows(ctx) for t in self.hard.tasks], n)
        return hard, [_stack([t.compute_rows(ctx) for t in lvl.tasks], n) for lvl in self.levels]

    def problem(self, state: StackState, *, normalize: bool = False) -> HierarchicalProblem:
        """The hierarchical problem of one control step (rows in physical units by default)."""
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


def compile_stack(document: StackDocument, robot: Robot) -> CompiledStack:
    """Validate ``document`` against ``robot`` and instantiate its tasks.

    Raises:
        pydantic.ValidationError: unknown frame or joint (the location names the field), or a
            per-joint vector of the wrong length.
    """
    doc = document.for_robot(robot)
    layout = VariableLayout(robot.nv, doc.progress_variables())

    def make(level_index: int) -> CompiledLevel:
        spec = doc.levels[level_index]
        gamma = spec.gamma if spec.gamma is not None else doc.solver.gamma
        return CompiledLevel(spec.name, gamma, tuple(t.make(robot, layout) for t in spec.tasks))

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
    return CompiledStack(doc, robot, layout, hard, levels)


def build_problem(
    document: StackDocument, robot: Robot, state: StackState, *, normalize: bool = False
) -> HierarchicalProblem:
    """One-shot :func:`compile_stack` + :meth:`CompiledStack.problem`."""
    return compile_stack(document, robot).problem(state, normalize=normalize)
