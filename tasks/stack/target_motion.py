"""A target that moves on its own: a slow figure-eight around the task's ``target``.

A ``frame_position`` task with ``motion`` drives its frame to a point that moves with the step's
time ``t`` [s] (the session's clock: a reset starts the figure over)::

    p*(t) = c + (w/2)·sin(ωt)·u + (h/2)·sin(2ωt)·v,   ω = 2π / period

``c`` the task's ``target`` (the figure's centre, where it starts), ``u``, ``v`` the first and
second axis of ``plane``, ``w``/``h`` the figure's width and height [m]. The rows add the
point's velocity as feed-forward, ``J·q̇ = ṗ*(t) − K·(p − p*(t))``, so the frame follows with
no lag in steady state. Setting the target by hand (a drag, ``PUT /api/targets/{task}``)
drops the motion: the target then stays where it was put (:func:`taskstack.stack.edits.patch_task`).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

_AXES = {"x": 0, "y": 1, "z": 2}
Length = Annotated[float, Field(ge=0.0, le=2.0, allow_inf_nan=False)]  # [m]


class FigureEight(BaseModel):
    """``motion: {type: figure_eight, width, height, period, plane}`` of a ``frame_position``
    task: a 1:2 Lissajous figure-eight ``width`` × ``height`` [m] in ``plane``, once every
    ``period`` [s], centred on the task's ``target``."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    type: Literal["figure_eight"] = "figure_eight"
    width: Length = 0.2  # [m] along the plane's first axis
    height: Length = 0.1  # [m] along its second axis
    period: Annotated[float, Field(ge=1.0, le=600.0)] = 12.0  # [s] one figure
    plane: Literal["xy", "yz", "xz", "yx", "zy", "zx"] = "yz"

    def at(self, center: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The target's position [m] and velocity [m/s] at time ``t`` [s]."""
        w = 2.0 * math.pi / self.period
        u, v = (_AXES[a] for a in self.plane)
        pos = np.array(center, dtype=float)
        vel = np.zeros(3)
        pos[u] += 0.5 * self.width * math.sin(w * t)
        pos[v] += 0.5 * self.height * math.sin(2.0 * w * t)
        vel[u] = 0.5 * self.width * w * math.cos(w * t)
        vel[v] = self.height * w * math.cos(2.0 * w * t)
        return pos, vel


TargetMotion = FigureEight  # the motions a target may have (one kind so far)

__all__ = ["FigureEight", "TargetMotion"]
