"""The solver a caller chooses (:class:`SolverSettings`, its enums) and rate bounds.

:class:`SolverSettings` is the one type a solver choice travels as, from the REST API and
the live loop to :class:`taskstack.hlp.solver.Solver`; JSON only at the edges
(:meth:`SolverSettings.from_json`, :meth:`SolverSettings.to_json`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, TypeVar

import numpy as np

E = TypeVar("E", bound=StrEnum)


class Method(StrEnum):
    """The hierarchical methods (:data:`taskstack.hlp.solver.METHODS` builds each)."""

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


def choice(kind: type[E], value: E | str, field: str) -> E:
    """``value`` as a member of ``kind``.

    Raises:
        ValueError: naming ``field`` and listing the values that exist.
    """
    try:
        return kind(value)
    except ValueError:
        known = ", ".join(m.value for m in kind)
        raise ValueError(f"{field}: unknown {value!r}; one of: {known}") from None


@dataclass(frozen=True)
class SolverSettings:
    """Which solver answers: method, regularisation, QP backend and the default γ.

    Strings are accepted for the enums (``SolverSettings("wlp-adaptive", "l1")``) and stored
    as members; a bad value raises ``ValueError`` naming the field and what exists.

    Attributes:
        method: the hierarchical method.
        regularization: what the lowest level does with the remaining freedom.
        qp_backend: the QP solver of ``hqp`` and of every ℓ2 step.
        gamma: γ of levels that give none (adaptive WLP: the starting γ); None: the
            method's default.
    """

    method: Method = Method.WLP
    regularization: Regularization = Regularization.NONE
    qp_backend: QPBackend = QPBackend.DAQP
    gamma: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalised once, here
        set_(self, "method", choice(Method, self.method, "method"))
        set_(self, "regularization", choice(Regularization, self.regularization, "regularization"))
        set_(self, "qp_backend", choice(QPBackend, self.qp_backend, "qp_backend"))
        if self.gamma is not None:
            g = float(self.gamma)
            if not (math.isfinite(g) and g > 0.0):
                raise ValueError(f"gamma: must be a finite number > 0, got {self.gamma!r}")
            set_(self, "gamma", g)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SolverSettings:
        """Settings from a JSON object (fields left out take their defaults).

        Raises:
            ValueError: an unknown field (the known ones listed) or a bad value.
        """
        known = {f.name for f in dataclasses.fields(cls)}
        extra = sorted(set(data) - known)
        if extra:
            raise ValueError(f"{extra[0]}: unknown field; fields: {', '.join(sorted(known))}")
        return cls(**data)

    def to_json(self) -> dict[str, Any]:
        """A JSON object that :meth:`from_json` reads back to these settings."""
        return {"method": self.method.value, "regularization": self.regularization.value,
                "qp_backend": self.qp_backend.value, "gamma": self.gamma}  # fmt: skip

    def replace(self, **changes: Any) -> SolverSettings:
        """These settings with ``changes`` (validated as a new instance)."""
        return dataclasses.replace(self, **changes)
