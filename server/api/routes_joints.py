"""The paused robot's joints, set by hand (the page's joint sliders): ``GET /api/sim/joints``
reads them with their ranges, ``PUT /api/sim/joints`` puts the robot there at rest.

A PUT is accepted only while the simulation is paused (409 otherwise); ``q`` has one value per
joint in the order of ``joints`` (422 on ``body.q`` for another length), each within its
range (422 on ``body.q.<k>`` naming the joint). A resume continues from the new pose.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends
from pydantic import BaseModel, ConfigDict, Field
from taskstack.limits import MAX_MAGNITUDE
from taskstack.server.api.deps import errors, get_live
from taskstack.server.api.errors import from_loop
from taskstack.server.live import LiveClient, LoopError
from taskstack.server.live.joints import SetJoints

router = APIRouter(tags=["sim"])
Live = Annotated[LiveClient, Depends(get_live)]
JointValue = Annotated[float, Field(allow_inf_nan=False, ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
Limit = float | None


class JointsState(BaseModel):
    joints: list[str] = Field(description="the robot's joint names, in the order of q")
    q: list[float] = Field(description="joint positions now [rad]")
    lower: list[Limit] = Field(description="each joint's lower limit [rad] (null: unlimited)")
    upper: list[Limit] = Field(description="each joint's upper limit [rad] (null: unlimited)")
    paused: bool = Field(description="a PUT is accepted only while paused")


class JointsRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")

    q: list[JointValue] = Field(description="one position per joint, in the order of joints "
                                            "[rad]")  # fmt: skip


def _reply(live: LiveClient, q: tuple[float, ...] | None) -> JointsState:
    try:
        v = live.call(SetJoints, q=q)
    except LoopError as err:
        raise from_loop(err) from None

    def finite(xs: tuple[float, ...]) -> list[Limit]:
        return [x if abs(x) != float("inf") else None for x in xs]

    return JointsState(joints=list(v.joints), q=list(v.q), lower=finite(v.lower),
                       upper=finite(v.upper), paused=v.paused)  # fmt: skip


@router.get("/api/sim/joints", response_model=JointsState, responses=errors(503))
def get_joints(live: Live) -> JointsState:
    """The main robot's joints: positions and ranges."""
    return _reply(live, None)


@router.put("/api/sim/joints", response_model=JointsState,
            responses=errors(400, 409, 413, 422, 503))  # fmt: skip
def put_joints(body: JointsRequest, live: Live) -> JointsState:
    """Put the paused robot at ``q`` [rad], at rest; a resume continues from there."""
    return _reply(live, tuple(body.q))
