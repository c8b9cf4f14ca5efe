"""Pydantic models of every request body and reply of the REST API.

Units: time [s], joint positions [rad], velocities [rad/s], distances [m], progress [–],
violations in each level's own units (see
:mod:`taskstack.server.sim.telemetry`). Numbers that may be
non-finite in the simulation (a failed solve) are sent as ``null``. Method, regularisation,
QP backend, status and verification are the library's own enums (:mod:`taskstack.hlp`); a
solver choice is :class:`SolverChoice`, whose ``to_settings``/``of`` are the one conversion
to and from :class:`taskstack.hlp.settings.SolverSettings`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, Self

from pydantic import BaseModel, ConfigDict, Field, RootModel
from taskstack.hlp.result import Status, Verification
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.limits import MAX_LEVELS, MAX_STEPS_PER_CALL, MAX_TS
from taskstack.stack import StackDocument

Num = float | None
PositiveFinite = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegativeFinite = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
LevelIndex = Annotated[int, Field(ge=0, le=MAX_LEVELS)]
Name = Annotated[str, Field(min_length=1, max_length=200)]
# Which command a step applied (taskstack.server.sim.safe_stop.Fallback)
FallbackName = Literal["none", "hard_level", "brake"]


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


# --------------------------------------------------------------------- errors
class ErrorItem(BaseModel):
    """One offending field."""

    field: str = Field(description="dotted path of the field, e.g. body.levels.1.gamma")
    msg: str
    loc: list[str | int] = Field(default_factory=list)
    type: str = "value_error"


class ConflictRow(BaseModel):
    """One task of an irreducible conflict: row ``row`` (0-based) of task ``task`` — for a
    joint task the joint's position in it, named in ``joint`` — and why (``message``)."""

    task: str
    row: int
    joint: str | None = Field(default=None, description="the joint, for a joint task")
    message: str | None = Field(
        default=None,
        description="the contradiction in the task's terms, e.g. "
        "'position_limits[left_joint4]: lower 1.5 > upper 1.0'",
    )


class ErrorResponse(BaseModel):
    """Every 4xx/5xx reply (see :mod:`taskstack.server.api.errors` for which status means what)."""

    message: str
    detail: list[ErrorItem]
    conflict: list[ConflictRow] | None = Field(
        default=None, description="an infeasible stack: the hard task rows in conflict"
    )


# --------------------------------------------------------------------- failures
class FailureCountsModel(BaseModel):
    """The main robot's steps over one span, and the failed ones among them
    (:class:`taskstack.server.sim.failures.FailureCounts`)."""

    steps: int = Field(description="every step of the span, solved or failed")
    failed: int = Field(description="steps whose solve gave no answer (the safe stop acted)")
    by_status: dict[str, int] = Field(description="failed steps per solve status "
                                      "(time_limit, infeasible_hard, solver_error, …)")  # fmt: skip
    by_fallback: dict[FallbackName, int] = Field(
        description="every step per command applied: none (solved), hard_level, brake"
    )


class FailureNoteModel(BaseModel):
    """One failed step of the main robot."""

    step: int
    t: float = Field(description="simulated time at the start of the step [s]")
    wall_time: float = Field(description="Unix time of the step [s]")
    status: str
    fallback: FallbackName
    message: str = Field(description="status, the solver's message and the safe stop that acted")


class FailureReportModel(BaseModel):
    """Failure accounting of the main robot (:mod:`taskstack.server.sim.failures`)."""

    window_s: float = Field(description="the span of last_minute [s] (wall time)")
    last_minute: FailureCountsModel = Field(description="steps of the last window_s seconds")
    since_server_start: FailureCountsModel = Field(
        description="since the server started: every preset, experiment and reset"
    )
    since_session_start: FailureCountsModel = Field(
        description="since the preset (or experiment) in force was loaded, resets included"
    )
    server_started: float = Field(description="Unix time the server's loop started [s]")
    session_started: float = Field(description="Unix time the session was loaded [s]")
    recent: list[FailureNoteModel] = Field(
        description="the session's last failures (at most 8), oldest first"
    )


# --------------------------------------------------------------------- session
class Health(BaseModel):
    status: Literal["ok"] = "ok"
    preset: str
    paused: bool
    running: bool
    loop_late_s: float = Field(description="seconds since the loop last reported (0: on time)")
    t: float
    step: int
    version: int
    telemetry_clients: int
    viser_url: str | None = None
    scene_frames: int | None = Field(None, description="frames the 3D scene has drawn")
    failure_counts: FailureReportModel | None = Field(
        None, description="failed steps of the main robot (null before the loop reports)"
    )


class RobotInfo(BaseModel):
    """A robot model the server simulates."""

    name: str = Field(description="the scene's name (a preset's ``model``)")
    label: str = Field(description="what to call it on a page, e.g. 'KUKA iiwa14'")


class PresetInfo(BaseModel):
    name: str
    description: str
    model: str = Field(description="the robot model's name (``robot.name``)")
    robot: RobotInfo


class PresetList(BaseModel):
    presets: list[PresetInfo]
    current: str


class PresetRequest(_Body):
    name: Name


class AppliedFiguresModel(BaseModel):
    """The commands the loop applied with one fallback, since it started (both robots)."""

    steps: int
    hard_violation_max: Num = Field(description="max hard-level violation at those commands")
    misses: int = Field(description="commands off the hard level although it was not known "
                        "infeasible at that state")  # fmt: skip


class SimStatusModel(BaseModel):
    preset: str
    model: str
    paused: bool
    running: bool
    step: int = Field(description="control steps run since the preset was loaded (all resets)")
    t: float = Field(description="simulated time [s]")
    ts: float = Field(description="control period [s]")
    version: int = Field(description="stack version in force")
    generation: int = Field(description="increments when the session is replaced (preset)")
    failures: int
    realtime_factor: Num = Field(description="simulated / wall time, recent")
    segment: int = Field(0, description="timeline segment in force")
    speed: float = Field(1.0, description="× real time (0: as fast as possible)")
    step_gap_s: float = Field(0.0, description="longest wall time between two steps, recent [s]")
    joints_actuated_optimum: int | None = None
    joints: list[str] = Field(
        default_factory=list,
        description="the robot's joint names, in the order of q, qdot_cmd and qdot_meas",
    )
    applied: dict[FallbackName, AppliedFiguresModel] = Field(
        default_factory=dict, description="every applied command by fallback"
    )
    epoch: int = Field(0, description="increments at every reset and preset switch")


class SpeedRequest(_Body):
    factor: Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False)] = Field(
        description="× real time; 0 runs as fast as the steps go (fast-forward)"
    )


class StepRequest(_Body):
    n: Annotated[int, Field(ge=1, le=MAX_STEPS_PER_CALL)] = 1


# --------------------------------------------------------------------- stack
class StackResponse(BaseModel):
    version: int = Field(description="the version of this stack, in force when answered")
    document: StackDocument
    disabled: list[str] = Field(description="tasks in the document with enabled: false")
    timeline: bool = Field(description="the preset's timeline is in force (no edit yet)")


class MoveTask(_Body):
    task: Name
    level: LevelIndex = Field(
        description="target level; the number of levels makes a new lowest level"
    )
    index: Annotated[int, Field(ge=0)] | None = Field(
        default=None, description="position in the target level (default: at the end)"
    )


class MoveLevel(_Body):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    from_: LevelIndex = Field(alias="from")
    to: LevelIndex


class LevelPatch(_Body):
    gamma: PositiveFinite | None = Field(default=None, description="γ; null = solver default")
    name: Name | None = None


class NewLevel(_Body):
    index: Annotated[int, Field(ge=1, le=MAX_LEVELS)] | None = Field(
        default=None, description="where (1 … number of levels; default: last)"
    )
    name: Name | None = None


class TaskPatch(_Body):
    enabled: bool | None = None
    parameters: dict[str, Any] | None = Field(
        default=None, description="fields of the task to change (not name or type)"
    )


class NewTask(_Body):
    level: LevelIndex
    index: Annotated[int, Field(ge=0)] | None = None
    task: dict[str, Any] = Field(
        description="a task of the document: name, type and its fields (GET /api/task-types)"
    )


class TargetRequest(_Body):
    target: tuple[float, float, float] = Field(description="world position [m]")


# --------------------------------------------------------------------- solver
class SolverSettingsModel(BaseModel):
    method: Method
    regularization: Regularization
    qp_backend: QPBackend
    gamma: Num = Field(description="default γ of levels without one")
    rate_bound: Num = Field(description="|q̇ − q̇_prev| ≤ rate_bound·ts on every joint [rad/s²]")
    ts: float = Field(description="control period [s]")
    version: int


class SolverUpdate(_Body):
    """Fields left out keep their value; ``gamma``/``rate_bound`` null clears them."""

    method: Method | None = None
    regularization: Regularization | None = None
    qp_backend: QPBackend | None = None
    gamma: PositiveFinite | None = None
    rate_bound: NonNegativeFinite | None = None
    ts: Annotated[float, Field(gt=0.0, le=MAX_TS, allow_inf_nan=False)] | None = None


class Options(BaseModel):
    """What the solver settings accept (for forms)."""

    methods: list[Method]
    regularizations: list[Regularization]
    qp_backends: list[QPBackend]


class TaskType(BaseModel):
    type: str
    description: str
    json_schema: dict[str, Any] = Field(description="JSON schema of the task's fields")


class SolverChoice(_Body):
    """A solver (:class:`taskstack.hlp.settings.SolverSettings` as JSON)."""

    method: Method
    regularization: Regularization = Regularization.L1
    gamma: PositiveFinite | None = Field(default=None, description="γ of levels without one")
    qp_backend: QPBackend = QPBackend.DAQP

    def to_settings(self) -> SolverSettings:
        return SolverSettings(self.method, self.regularization, self.qp_backend, self.gamma)

    @classmethod
    def of(cls, settings: SolverSettings) -> Self:
        return cls.model_validate(settings.to_json())


class GhostRequest(SolverChoice):
    """The ghost robot's solver."""


class GhostState(BaseModel):
    """Whether the ghost runs; its solver when it does."""

    on: bool
    method: Method | None = None
    regularization: Regularization | None = None
    gamma: Num = None
    qp_backend: QPBackend | None = None

    @classmethod
    def of(cls, settings: SolverSettings | None) -> GhostState:
        return cls(on=False) if settings is None else cls(on=True, **settings.to_json())


class LPPattern(BaseModel):
    """The LP of the last step: ``entries`` are ``[row, column]`` of its non-zeros."""

    rows: int
    cols: int
    x_cols: int = Field(description="columns of x; the rest are slacks")
    nnz: int
    levels: list[str]
    row_level: list[int] = Field(description="-1 hard, k level k, p+k the sum row of level k")
    row_state: list[Literal["violated", "tight", "free"]]
    entries: list[tuple[int, int]]


# --------------------------------------------------------------------- telemetry
class TelemetryRecord(BaseModel):
    """One control step (:class:`taskstack.server.sim.telemetry.StepRecord`; newer fields pass)."""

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
    verification: Verification | None = Field(
        default=None, description="how the step's optimality was established (null: by the method)"
    )
    measured: bool = Field(default=False, description="derived figures filled in")
    fallback: FallbackName = Field(
        default="none", description="the command applied: the solver's (none), a failed "
        "step's hard level solved alone (hard_level) or the brake",
    )  # fmt: skip
    hard_satisfiable: bool | None = Field(
        default=None, description="the hard level could be met at the step's state (null: "
        "unknown)",
    )  # fmt: skip
    conflict: list[ConflictRow] = Field(
        default_factory=list, description="an infeasible hard level's members, by task/joint"
    )
    failure: str = Field(default="", description="why the solve failed ('' when solved)")
    stack_version: int = Field(default=0, description="the stack version this step ran")


class TelemetryResponse(BaseModel):
    records: list[TelemetryRecord]
    total: int = Field(description="steps recorded since the preset was loaded (all resets)")
    capacity: int
    failure_counts: FailureReportModel | None = Field(
        None, description="failed steps of the main robot (null before the loop reports)"
    )


# --------------------------------------------------------------------- stateless solve
class SolveResultModel(BaseModel):
    """``SolveResult.to_json()`` — exactly what ``taskstack solve`` prints."""

    model_config = ConfigDict(extra="allow")

    status: Status
    method: Method
    regularization: Regularization
    x: list[float] | None
    levels: list[str]
    violations: list[Num]
    hard_violation: Num
    solves: int
    iterations: int
    kept_basis_solves: int = Field(
        default=0,
        description="LP solves answered by the last optimal basis, checked optimal "
        "for this LP (no HiGHS run)",
    )
    solve_time_s: Num
    wall_time_s: Num
    weights: list[Num] | None
    gammas: list[Num] | None
    verification: Verification | None = Field(
        description="how optimality was established (null: by the method itself)"
    )
    infeasible_rows: list[str]
    lp_size: list[int] | None
    message: str
    certificate: dict[str, Any] | None = Field(
        default=None, description="with certificate=true: the multipliers per level"
    )
    certificate_error: str | None = None


class SolveResponse(RootModel[SolveResultModel | list[SolveResultModel]]):
    """One result, or a list for a batch."""
