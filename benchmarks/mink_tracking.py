"""The tracking scene of ``bench mink``: the five mink tasks chasing targets they cannot reach.

The free scene's targets move along the preset's paths and then stop, so the strict stack soon
meets every level and most calls start at the last optimal basis. Here each tool target also
circles its path point (radius ``RADIUS``, ``FREQUENCY`` turns a second, the two tools in
opposite phase) faster than the joints' velocity limits let the tools follow: the position
levels stay violated and every call's LP differs from the last one's. That is the case where
strict priorities cost the most (more solves per call, HiGHS pivoting every call), measured
against ``mink.solve_ik`` on the same five tasks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from taskstack.benchmarks.mink_baseline import Scene, make_scene

RADIUS = 0.05  # [m] of each target's circle about its path point
FREQUENCY = 2.0  # [1/s] turns of the circle: 0.63 m/s, past what the tools can follow
PHASE = {"left": 0.0, "right": math.pi}  # [rad]


@dataclass
class TrackingScene(Scene):
    """:class:`Scene` whose tool targets circle their path points (:mod:`.mink_tracking`)."""

    def targets(self, t: float) -> dict[str, np.ndarray]:
        """Target tool-tip positions at ``t`` [s]: the path point plus the circle's offset."""
        out = super().targets(t)
        for side, p in out.items():
            angle = 2.0 * math.pi * FREQUENCY * t + PHASE[side]
            out[side] = p + RADIUS * np.array([math.cos(angle), math.sin(angle), 0.0])
        return out


def make_tracking_scene() -> TrackingScene:
    """The free scene (:func:`make_scene`) with the circling targets, at ``t = 0``."""
    base = make_scene()
    scene = TrackingScene(**{f: getattr(base, f) for f in base.__dataclass_fields__})
    scene.set_targets(0.0)
    return scene
