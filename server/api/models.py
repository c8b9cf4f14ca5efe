"""Pydantic models of every request body and reply of the REST API.

Units: time [s], joint positions [rad], velocities [rad/s], distances [m], progress [–],
violations in each level's own units (see :mod:`server.sim.telemetry`). Numbers that may be
non-finite in the simulation (a failed solve) are sent as ``null``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, RootModel

from server.live import MAX_LEVELS, MAX_STEPS_PER_CALL
from tasks.stack import StackDocument

Num = float | None
PositiveFinite = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegativeFinite = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
MethodName = Literal["slp", "wlp", "wlp-adaptive", "dt", "hqp"]
RegularizationName = Literal["none", "l1", "l2"]


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


# --------------------------------------------------------------------- errors
class ErrorItem(BaseModel):
    """One offending field."""

    field: str = Field(description="dotted path of the field, e.g. body.levels.1.gamma")
    msg: str
    loc: list[str | int] = Field(default_factory=list)
    type: str = "value_error"


class ErrorResponse(BaseModel):
    """Every 4xx (and, should one ever happen, 5xx) reply."""

    message: str
    detail: list[ErrorItem]


# --------------------------------------------------------------------- session
class Health(BaseModel):
    status: Literal["ok"] = "ok"
    preset: str
    paused: bool
    running: bool
    t: float
    step: int
    version: int
    telemetry_clients: int
    viser_url: str | None = None


class PresetInfo(BaseModel):
    name: str
    description: str
    model: str


class PresetList(BaseModel):
    presets: list[PresetInfo]
    current: str


class PresetRequest(_Body):
    name: str = Field(min_length=1, max_length=200)


class SimStatusModel(BaseModel):
    preset: str
    model: str
    paused: bool
    running: bool
    step: int = Field(description="control steps run by this session (all resets)")
    t: float = Field(description="simulated time [s]")
    Ts: float = Field(description="control period [s]")
    version: int = Field(description="stack version (increments on every accepted change)")
    generation: int = Field(description="increments when the session is replaced (preset)")
    failures: int
    realtime_factor: Num = Field(description="simulated / wall time, recent")


class StepRequest(_Body):
    n: Annotated[int, Field(ge=1, le=MAX_STEPS_PER_CALL)] = 1


# --------------------------------------------------------------------- stack
class StackResponse(BaseModel):
    version: int
    document: StackDocument
    disabled: list[str] = Field(description="tasks left out of the running stack")


class MoveTask(_Body):
    task: str = Field(min_length=1)
    level: Annotated[int, Field(ge=0, le=MAX_LEVELS)] = Field(
        description="target level; the number of levels makes a new lowest level"
    )
    index: Annotated[int, Field(ge=0)] | None = Field(
        default=None, description="position in the target level (default: at the end)"
    )


class MoveLevel(_Body):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    from_: Annotated[int, Field(ge=0, le=MAX_LEVELS)] = Field(alias="from")
    to: Annotated[int, Field(ge=0, le=MAX_LEVELS)]


class LevelPatch(_Body):
    gamma: PositiveFinite | None = Field(default=None, description="γ; null = solver default")
    name: str | None = Field(default=None, min_length=1, max_length=200)


class TaskPatch(_Body):
    enabled: bool | None = None
    parameters: dict[str, Any] | None = Field(
        default=None, description="fields of the task to change (not name or type)"
    )


# --------------------------------------------------------------------- solver
class SolverSettingsModel(BaseModel):
    method: MethodName
    regularization: RegularizationName
    gamma: Num = Field(description="default γ of levels without one")
    rate_bounds: Num = Field(description="|q̇ − q̇_prev| ≤ rate_bounds·Ts [rad/s²] (hard)")
    Ts: float = Field(description="control period [s]")
    version: int
    active_method: str
    active_regularization: str


class SolverUpdate(_Body):
    """Fields left out keep their value; ``gamma``/``rate_bounds`` null clears them."""

    method: MethodName | None = None
    regularization: RegularizationName | None = None
    gamma: PositiveFinite | None = None
    rate_bounds: NonNegativeFinite | None = None
    Ts: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)] | None = None


# --------------------------------------------------------------------- telemetry
class TelemetryRecord(BaseModel):
    """One control step (see :class:`server.sim.telemetry.StepRecord`; newer fields pass)."""

    model_config = ConfigDict(extra="allow")

    step: int
    t: float
    q: list[Num]
    qdot_meas: list[Num]
    qdot_cmd: list[Num]
    progress: dict[str, Num]
    progress_rate: dict[str, Num]
    levels: list[str]
    violations: list[Num]
    joints_actuated: int
    status: str
    ok: bool
    solver_time_s: Num
    solve_wall_time_s: Num
    control_time_s: Num
    step_time_s: Num
    distances: dict[str, Num]
    frame_velocity_cmd: dict[str, list[Num]]
    frame_velocity_meas: dict[str, list[Num]]
    hard_violation: Num
    hard_violation_by_task: dict[str, Num]
    joint_limit_violation: Num
    segment: int
    event: str
    solves: int = Field(default=0, description="LP/QP solves of the step")


class TelemetryResponse(BaseModel):
    records: list[TelemetryRecord]
    total: int = Field(description="steps recorded by this session (all resets)")
    capacity: int


# --------------------------------------------------------------------- stateless solve
class SolveResultModel(BaseModel):
    """``SolveResult.to_json()`` — exactly what ``taskstack solve`` prints."""

    status: str
    method: str
    regularization: str
    x: list[float] | None
    levels: list[str]
    violations: list[Num]
    hard_violation: Num
    solves: int
    iterations: int
    solve_time_s: Num
    wall_time_s: Num
    weights: list[Num] | None
    gammas: list[Num] | None
    verification: str | None
    infeasible_rows: list[str]
    lp_size: list[int] | None
    message: str


class SolveResponse(RootModel[SolveResultModel | list[SolveResultModel]]):
    """One result, or a list for a batch."""
