"""Values every Taskstack scene shares: joint velocity and acceleration limits, the MuJoCo step.

Kept apart from the scenes so that the iiwa generator, the URDF converter and :class:`Robot`
read one definition without importing each other.
"""

from __future__ import annotations

import numpy as np

# Limits shared by every iiwa joint and the turntable (letter §V-D).
VELOCITY_LIMIT = float(np.deg2rad(50.0))  # [rad/s]   50 °/s
ACCELERATION_LIMIT = float(np.deg2rad(150.0))  # [rad/s²]  150 °/s²

TIMESTEP = 0.001  # [s] MuJoCo step; 5 steps per 0.005 s control period


def fmt(x: float) -> str:
    """A number as the generated scenes write it (6 significant digits)."""
    return f"{x:.6g}"
