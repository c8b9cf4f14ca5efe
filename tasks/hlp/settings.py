"""Solver settings shared by every method: regularisation and rate bounds."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np


class Method(StrEnum):
    SLP = "slp"
    WLP = "wlp"
    WLP_ADAPTIVE = "wlp-adaptive"
    DT = "dt"
    HQP = "hqp"


class QPBackend(StrEnum):
    """Which QP solver answers the QPs (``hqp`` and every ℓ2 step); LPs are always HiGHS."""

    DAQP = "daqp"
    PROXSUITE = "proxsuite"


class Regularization(StrEnum):
    """What the lowest priority level does with the remaining freedom.

    ``L1`` appends the rows ``x = 0`` as a last level (sparse, still an LP);
    ``L2`` appends ``½ xᵀQx`` (unique minimiser; WLP becomes a QP).
    """

    NONE = "none"
    L1 = "l1"
    L2 = "l2"


@dataclass(frozen=True)
class RateBounds:
    """Hard rate bounds ``x_prev + rate_lb·Ts ≤ x ≤ x_prev + rate_ub·Ts`` (letter eq. 10)."""

    x_prev: np.ndarray  # previous decision, e.g. [rad/s]
    rate_lb: np.ndarray  # e.g. [rad/s²], ≤ 0
    rate_ub: np.ndarray  # e.g. [rad/s²], ≥ 0
    ts: float  # [s] control period Ts

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """The bounds on ``x`` these rates imply."""
        x_prev = np.asarray(self.x_prev, dtype=float)
        return x_prev + np.asarray(self.rate_lb) * self.ts, x_prev + np.asarray(
            self.rate_ub
        ) * self.ts
