"""The WebSocket telemetry message (``WS /ws/telemetry``) as schema components.

FastAPI leaves WebSocket routes out of OpenAPI, so these models are added to the published
schema's components by :func:`taskstack.server.api.app.create_app` (``TelemetryMessage``,
``StepMessage``, ``GhostStepMessage``); ``tests/server/api`` validates live messages against
them with extra fields forbidden, so the schema cannot drift from what the server sends.

A message's step fields are the main robot's latest step at the top level (absent before its
first step); the status fields come once the loop has reported; ``ghost`` while the ghost runs.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.server.api.models import (  # a non-finite number is sent as null
    AppliedFiguresModel,
    ConflictRow,
    FailureReportModel,
    FallbackName,
    Num,
)

# One control step of a robot, as sent (taskstack.server.live.client._record_message).
_STEP_FIELDS: dict[str, Any] = {
    "step": int,
    "t": float,  # [s] simulated
    "levels": list[str],
    "violations": list[Num],  # ℓ1 per level, task units
    "joints_actuated": int,
    "status": str,
    "ok": bool,
    "solver_time_s": Num,
    "solve_wall_time_s": Num,
    "solves": int,
    "verification": Verification | None,
    "control_time_s": Num,
    "step_time_s": Num,
    "progress": dict[str, Num],
    "progress_rate": dict[str, Num],
    "distances": dict[str, Num],  # [m]
    "hard_violation": Num,
    "q": list[Num],  # [rad], robot joint order
    "joint_limit_violation": Num,  # [rad]
    "qdot_cmd": list[Num],  # [rad/s]
    "qdot_meas": list[Num],  # [rad/s]
    "segment": int,
    "fallback": FallbackName,  # none / hard_level / brake: which command was applied
    "hard_satisfiable": bool | None,
    "conflict": list[ConflictRow],  # an infeasible hard level's members, by task and joint
    "stack_version": int,  # the stack version this step ran (≤ the message's version)
}

_FORBID = ConfigDict(extra="forbid")


class PhaseMessage(BaseModel):
    """The timeline segment or assembly cycle in force (taskstack.server.sim.phase.Phase)."""

    model_config = _FORBID

    kind: Literal["segment", "cycle"]
    index: int = Field(description="1-based: the segment's number or the cycle's")
    count: int | None = Field(description="segments of the timeline (None: cycles repeat)")
    name: str = Field(description="what the span does: a priority order or a direction")
    since: float = Field(description="when the span began [s]")
    until: float | None = Field(description="when it ends [s] (None: the last segment lasts)")


StepMessage: type[BaseModel] = create_model(
    "StepMessage",
    __config__=_FORBID,
    __doc__="One robot's latest control step in a telemetry message.",
    **{name: (kind, ...) for name, kind in _STEP_FIELDS.items()},
)


class GhostStepMessage(StepMessage):  # type: ignore[misc, valid-type]
    """The ghost robot's step, with the solver it runs."""

    method: Method
    regularization: Regularization
    gamma: float | None
    qp_backend: QPBackend


TelemetryMessage: type[BaseModel] = create_model(
    "TelemetryMessage",
    __config__=_FORBID,
    __doc__="One message of WS /ws/telemetry, sent every 1/30 s (see the module docstring).",
    type=(Literal["telemetry"], ...),
    events=(list[str], Field(description="events since the previous message")),
    loop_late=(bool, Field(description="no step reported for late_s: the values are the last")),
    late_s=(float, ...),
    running=(bool, ...),
    preset=(str | None, None),
    version=(int | None, Field(None, description="stack version: GET /api/stack on a change")),
    generation=(int | None, Field(None, description="increments on a preset switch")),
    epoch=(int | None, Field(None, description="increments at every reset and preset switch")),
    paused=(bool | None, None),
    ts=(float | None, None),
    failures=(int | None, None),
    realtime_factor=(Num, None),
    joints_actuated_optimum=(int | None, None),
    speed=(float | None, None),
    step_gap_s=(float | None, Field(None, description="longest wall time between two steps [s]")),
    joints=(list[str] | None, Field(None, description="joint names, in the order of q, q̇")),
    applied=(
        dict[FallbackName, AppliedFiguresModel] | None,
        Field(None, description="every applied command by fallback"),
    ),
    failure_counts=(
        FailureReportModel | None,
        Field(None, description="failed steps of the main robot: last minute, since start"),
    ),
    phase=(PhaseMessage | None, Field(None, description="segment or cycle in force")),
    ghost=(GhostStepMessage | None, None),
    **{name: (kind | None, None) for name, kind in _STEP_FIELDS.items()},
)


def message_schemas() -> dict[str, Any]:
    """The JSON schemas of the three models, referencing each other as OpenAPI components."""
    schema = TelemetryMessage.model_json_schema(ref_template="#/components/schemas/{model}")
    comps: dict[str, Any] = schema.pop("$defs", {})
    comps["TelemetryMessage"] = schema
    comps["StepMessage"] = StepMessage.model_json_schema(
        ref_template="#/components/schemas/{model}"
    )
    return comps
