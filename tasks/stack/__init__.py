"""The task library: one task type per file, a validated stack document, the problem builder.

See ``docs/STACK.md``. Public entry points::

    from taskstack.stack import StackDocument, StackState, compile_stack, build_problem
"""

from taskstack.stack.build import CompiledStack, build_problem, compile_stack
from taskstack.stack.context import Context, StackState, VariableLayout
from taskstack.stack.document import (
    TASK_TYPES,
    InitialState,
    LevelSpec,
    StackDocument,
    StackSolverSection,
)
from taskstack.stack.normalize import normalize_problem, normalize_rows
from taskstack.stack.task import Task, TaskSpec

__all__ = [
    "TASK_TYPES",
    "CompiledStack",
    "Context",
    "InitialState",
    "LevelSpec",
    "StackDocument",
    "StackSolverSection",
    "StackState",
    "Task",
    "TaskSpec",
    "VariableLayout",
    "build_problem",
    "compile_stack",
    "normalize_problem",
    "normalize_rows",
]
