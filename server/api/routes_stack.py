"""The task stack of the live session: every edit is a pure document edit, installed whole."""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated

from fastapi import APIRouter, Depends, Path
from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.limits import MAX_LEVELS
from taskstack.server.api.deps import EDIT_ERRORS, get_live, stack_reply
from taskstack.server.api.errors import from_edit, from_loop
from taskstack.server.api.models import (
    LevelPatch,
    MoveLevel,
    MoveTask,
    NewLevel,
    NewTask,
    Options,
    SolverSettingsModel,
    SolverUpdate,
    StackResponse,
    TargetRequest,
    TaskPatch,
    TaskType,
)
from taskstack.server.live import LiveClient, LoopError, StackView
from taskstack.stack import StackDocument, edits
from taskstack.stack.document import TASK_TYPES
from taskstack.stack.edits import EditError

router = APIRouter(tags=["stack"])
Live = Annotated[LiveClient, Depends(get_live)]
TaskName = Annotated[str, Path(min_length=1, max_length=200)]
LevelK = Annotated[int, Path(ge=0, le=MAX_LEVELS)]


def _edit(live: LiveClient, change: Callable[[StackDocument], StackDocument],
          prefix: str = "body") -> StackView:  # fmt: skip
    """``change`` of the stack in force, installed; errors name fields under ``prefix``."""
    try:
        return live.edit(change)
    except EditError as err:
        raise from_edit(err, prefix) from None
    except LoopError as err:
        raise from_loop(err, "stack") from None


@router.get("/api/stack", response_model=StackResponse)
def get_stack(live: Live) -> StackResponse:
    """The stack in force: the whole document and its version."""
    return stack_reply(live.stack())


@router.put("/api/stack", response_model=StackResponse, responses=EDIT_ERRORS)
def put_stack(body: StackDocument, live: Live) -> StackResponse:
    """Replace the whole stack. Refused whole if invalid or infeasible at the current state."""
    try:
        return stack_reply(live.put_stack(body))
    except LoopError as err:
        raise from_loop(err, "body") from None


@router.post("/api/stack/move", response_model=StackResponse, responses=EDIT_ERRORS)
def move_task(body: MoveTask, live: Live) -> StackResponse:
    """Move a task to another level (``level`` = number of levels makes a new lowest one)."""
    return stack_reply(_edit(live, lambda d: edits.move_task(d, body.task, body.level,
                                                             body.index)))  # fmt: skip


@router.post("/api/stack/levels/move", response_model=StackResponse, responses=EDIT_ERRORS)
def move_level(body: MoveLevel, live: Live) -> StackResponse:
    """Reorder relaxable levels (level 0, the hard level, stays first)."""
    return stack_reply(_edit(live, lambda d: edits.move_level(d, body.from_, body.to)))


@router.post("/api/stack/levels", response_model=StackResponse, responses=EDIT_ERRORS)
def add_level(body: NewLevel, live: Live) -> StackResponse:
    """Add an empty relaxable level."""
    return stack_reply(_edit(live, lambda d: edits.add_level(d, body.index, body.name)))


@router.patch("/api/stack/levels/{k}", response_model=StackResponse, responses=EDIT_ERRORS)
def patch_level(k: LevelK, body: LevelPatch, live: Live) -> StackResponse:
    """Change γ (null = the solver's default) or the name of level ``k``."""
    fields = body.model_dump(exclude_unset=True)
    return stack_reply(_edit(live, lambda d: _at_level(d, k, edits.patch_level, fields)))


@router.delete("/api/stack/levels/{k}", response_model=StackResponse, responses=EDIT_ERRORS)
def remove_level(k: LevelK, live: Live) -> StackResponse:
    """Remove relaxable level ``k`` and its tasks."""
    return stack_reply(_edit(live, lambda d: _at_level(d, k, edits.remove_level)))


def _at_level(doc: StackDocument, k: int, fn, *args):  # type: ignore[no-untyped-def]
    try:
        return fn(doc, k, *args)
    except EditError as err:  # the level index is the path's
        err.errors = [("path.k" if f == "k" else f, m) for f, m in err.errors]
        raise


@router.post("/api/stack/tasks", response_model=StackResponse, responses=EDIT_ERRORS)
def add_task(body: NewTask, live: Live) -> StackResponse:
    """Add a task (a document task: ``name``, ``type`` and its fields) to a level."""
    return stack_reply(_edit(live, lambda d: edits.add_task(d, body.level, body.task,
                                                            body.index)))  # fmt: skip


@router.patch("/api/stack/tasks/{name}", response_model=StackResponse, responses=EDIT_ERRORS)
def patch_task(name: TaskName, body: TaskPatch, live: Live) -> StackResponse:
    """Enable/disable a task and/or change its parameters."""
    return stack_reply(_edit(live, lambda d: _named(d, name, edits.patch_task,
                                                    enabled=body.enabled,
                                                    parameters=body.parameters)))  # fmt: skip


@router.delete("/api/stack/tasks/{name}", response_model=StackResponse, responses=EDIT_ERRORS)
def remove_task(name: TaskName, live: Live) -> StackResponse:
    """Remove a task (its level stays)."""
    return stack_reply(_edit(live, lambda d: _named(d, name, edits.remove_task)))


@router.put("/api/targets/{name}", response_model=StackResponse, responses=EDIT_ERRORS,
            tags=["stack"])  # fmt: skip
def put_target(name: TaskName, body: TargetRequest, live: Live) -> StackResponse:
    """Move the target of task ``name`` (a ``frame_position`` task) to a world position [m] —
    what dragging its gizmo in the 3D scene does."""
    return stack_reply(
        _edit(
            live,
            lambda d: _named(d, name, edits.patch_task, parameters={"target": list(body.target)}),
        )
    )


def _named(doc: StackDocument, name: str, fn, **kw):  # type: ignore[no-untyped-def]
    try:
        return fn(doc, name, **kw)
    except EditError as err:  # the task name is the path's
        err.errors = [("path.name" if f in ("name", "task") else f, m) for f, m in err.errors]
        raise


@router.get("/api/task-types", response_model=list[TaskType])
def task_types() -> list[TaskType]:
    """Every task type the server knows, with the JSON schema of its fields (a palette)."""
    return [TaskType(type=tag, description=(cls.__doc__ or "").strip().split("\n")[0],
                     json_schema=cls.model_json_schema())
            for tag, cls in TASK_TYPES.items()]  # fmt: skip


@router.get("/api/solver", response_model=SolverSettingsModel, tags=["solver"])
def get_solver(live: Live) -> SolverSettingsModel:
    view = live.stack()
    s = view.document.solver
    return SolverSettingsModel(method=s.method, regularization=s.regularization,
                               qp_backend=s.qp_backend, gamma=s.gamma, rate_bound=s.rate_bound,
                               ts=s.ts, version=view.version)  # fmt: skip


@router.get("/api/solver/options", response_model=Options, tags=["solver"])
def solver_options() -> Options:
    return Options(methods=list(Method), regularizations=list(Regularization),
                   qp_backends=list(QPBackend))  # fmt: skip


@router.put("/api/solver", response_model=SolverSettingsModel, responses=EDIT_ERRORS,
            tags=["solver"])  # fmt: skip
def put_solver(body: SolverUpdate, live: Live) -> SolverSettingsModel:
    """Method, regularisation, QP backend, default γ, rate bound, ts (omitted fields keep
    their value; ``gamma``/``rate_bound`` null clears them)."""
    fields = body.model_dump(exclude_unset=True, mode="json")
    for key in ("method", "regularization", "qp_backend", "ts"):
        if key in fields and fields[key] is None:
            del fields[key]
    try:
        live.edit(lambda d: edits.set_solver(d, fields))
    except EditError as err:
        raise from_edit(_solver_fields(err), "body") from None
    except LoopError as err:
        err.errors = [(f.removeprefix("solver."), m) for f, m in err.errors]
        raise from_loop(err, "body") from None
    return get_solver(live)


def _solver_fields(err: EditError) -> EditError:
    err.errors = [(f.removeprefix("solver."), m) for f, m in err.errors]
    return err
