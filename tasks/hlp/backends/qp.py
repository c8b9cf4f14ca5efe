"""The QP backends behind ``hqp`` and every ℓ2 step, selectable by name.

``daqp`` (default: a dual active-set method, exact on its final active set, tens of µs on the
dual-arm sizes) or ``proxsuite`` (a proximal augmented-Lagrangian method, warm-started). Both
take a :class:`taskstack.hlp.model.LinearModel` with ``H`` and return a
:class:`taskstack.hlp.model.BackendSolution`; both bound every solve (iterations and a time
budget, see each module).
"""

from __future__ import annotations

from typing import Protocol

from taskstack.hlp.backends.daqp import DaqpQP
from taskstack.hlp.backends.proxsuite import ProxQP
from taskstack.hlp.model import BackendSolution, LinearModel
from taskstack.hlp.settings import QPBackend

QP_BACKENDS = tuple(b.value for b in QPBackend)  # derived from the one enum
DEFAULT_QP_BACKEND = QPBackend.DAQP.value


class QPSolver(Protocol):
    """A kept QP solver: ``min ½ zᵀHz + cᵀz`` over the rows and column bounds of a model."""

    def solve(
        self, model: LinearModel, *, time_limit_s: float | None = None
    ) -> BackendSolution: ...


def make_qp(name: QPBackend | str = QPBackend.DAQP) -> QPSolver:
    """A new kept QP solver of backend ``name`` (:class:`taskstack.hlp.settings.QPBackend`).

    Raises:
        ValueError: an unknown name.
    """
    backend = QPBackend(name)
    return DaqpQP() if backend == QPBackend.DAQP else ProxQP()
