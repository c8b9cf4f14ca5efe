"""The task stack and the solver settings of the live session."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Path

from server.api.deps import BODY_ERRORS, errors, get_live, stack_reply
from server.api.models import (
    LevelPatch,
    MoveLevel,
    MoveTask,
    SolverSettingsModel,
    SolverUpdate,
    StackResponse,
    TaskPatch,
)
from server.live import MAX_LEVELS, LiveSession
from tasks.stack import StackDocument

router = APIRouter(tags=["stack"])
Live = Annotated[LiveSession, Depends(get_live)]
EDIT_ERRORS = errors(400, 404, 413, 422)


@router.get("/api/stack", response_model=StackResponse)
def get_stack(live: Live) -> StackResponse:
    """The stack in force: the whole document, disabled tasks, version."""
    return stack_reply(live.stack())


@router.put("/api/stack", response_model=StackResponse, responses=BODY_ERRORS)
def put_stack(body: StackDocument, live: Live) -> StackResponse:
    """Replace the whole stack (every task enabled). Rejected whole if invalid or infeasible."""
    return stack_reply(live.put_stack(body))


@router.post("/api/stack/move", response_model=StackResponse, responses=EDIT_ERRORS)
def move_task(body: MoveTask, live: Live) -> StackResponse:
    """Move a task to another level (``level`` = number of levels makes a new lowest one)."""
    return stack_reply(live.move_task(body.task, body.level, body.index))


@router.post("/api/stack/levels/move", response_model=StackResponse, responses=EDIT_ERRORS)
def move_level(body: MoveLevel, live: Live) -> StackResponse:
    """Reorder relaxable levels (level 0, the hard level, stays first)."""
    return stack_reply(live.move_level(body.from_, body.to))


@router.patch("/api/stack/levels/{k}", response_model=StackResponse, responses=EDIT_ERRORS)
def patch_level(
    k: Annotated[int, Path(ge=0, le=MAX_LEVELS)], body: LevelPatch, live: Live
) -> StackResponse:
    """Change γ (null = the solver's default) or the name of level ``k``."""
    return stack_reply(live.patch_level(k, body.model_dump(exclude_unset=True)))


@router.patch("/api/stack/tasks/{name}", response_model=StackResponse, responses=EDIT_ERRORS)
def patch_task(
    name: Annotated[str, Path(min_length=1, max_length=200)], body: TaskPatch, live: Live
) -> StackResponse:
    """Enable/disable a task and/or change its parameters."""
    return stack_reply(live.patch_task(name, body.enabled, body.parameters))


@router.get("/api/solver", response_model=SolverSettingsModel, tags=["solver"])
def get_solver(live: Live) -> SolverSettingsModel:
    return SolverSettingsModel(**live.solver())


@router.put(
    "/api/solver", response_model=SolverSettingsModel, responses=BODY_ERRORS, tags=["solver"]
)
def put_solver(body: SolverUpdate, live: Live) -> SolverSettingsModel:
    """Method, regularisation, default γ, rate bound, Ts (omitted fields keep their value)."""
    fields = body.model_dump(exclude_unset=True)
    for key in ("method", "regularization", "Ts"):
        if fields.get(key, 0) is None:
            del fields[key]
    return SolverSettingsModel(**live.put_solver(fields))
