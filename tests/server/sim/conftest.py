"""Shared headless runs (module-scoped in the tests that use them)."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.presets import load_preset
from taskstack.robot import models

V_MAX = models.VELOCITY_LIMIT  # [rad/s]
A_MAX = models.ACCELERATION_LIMIT  # [rad/s²] dual-arm preset's acceleration rows
CLEARANCE = 0.3  # [m] the dual-arm preset's d_min
TOL_HARD = 1e-7  # solver tolerance on hard rows (rad, rad/s)


@pytest.fixture(scope="session")
def dual_arm():
    return load_preset("dual_arm_assembly")


@pytest.fixture(scope="session")
def didactical():
    return load_preset("didactical")


def max_rate(qdot: np.ndarray, Ts: float) -> float:
    """max |Δq̇|/Ts over consecutive rows of ``qdot`` [rad/s²]."""
    return float(np.abs(np.diff(qdot, axis=0)).max() / Ts)
