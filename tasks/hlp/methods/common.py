"""What every method returns to the dispatcher, and its solve tally."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from taskstack.hlp.model import BackendSolution, BackendStatus
from taskstack.hlp.result import Verification
from taskstack.tolerances import SLP_KEEP_ABS, SLP_KEEP_REL


@dataclass
class Tally:
    """Counts of one call (solves, iterations, time inside the solver) and its time budget.

    ``deadline`` is a ``time.perf_counter()`` instant: every solve of the call gets what is
    left of it (:meth:`remaining`), so a call with several solves stays within one budget.
    """

    solves: int = 0
    iterations: int = 0
    kept_basis: int = 0  # solves answered by the kept basis (no HiGHS run)
    solver_time_s: float = 0.0
    lp_size: tuple[int, int, int] | None = None
    deadline: float | None = None

    def remaining(self) -> float | None:
        """Seconds left of the call's budget (None: unbounded; may be ≤ 0)."""
        return None if self.deadline is None else self.deadline - time.perf_counter()

    def add(self, sol: BackendSolution) -> BackendSolution:
        self.solves += 1
        self.iterations += max(sol.iterations, 0)
        self.kept_basis += sol.kept_basis
        self.solver_time_s += sol.solver_time_s
        return sol


class Outcome(NamedTuple):
    """A method's answer: ``x`` only when ``status`` is OPTIMAL."""

    status: BackendStatus
    x: np.ndarray | None
    message: str = ""
    weights: np.ndarray | None = None
    gammas: np.ndarray | None = None
    verification: Verification | None = None
    hard_violation: float | None = None  # at x, when the method measured it already
    # SolveResult.violations at x (regularisation's entry last), when the method measured it
    violations: tuple[float, ...] | None = None


@dataclass
class BasisBank:
    """Saved HiGHS bases by key, valid only for the LP shape they came from."""

    shape: tuple[int, int] | None = None
    bases: dict[int, object] = field(default_factory=dict)

    def get(self, key: int, shape: tuple[int, int]) -> object | None:
        if shape != self.shape:
            self.bases.clear()
            self.shape = shape
        return self.bases.get(key)

    def put(self, key: int, basis: object) -> None:
        self.bases[key] = basis


class PlanKept:
    """A read-only array derived from a compiled plan, kept while the plan, its problem object
    and ``state`` are the same (a control loop refills one problem object every step; a
    level's name and γ come with the problem)."""

    def __init__(self) -> None:
        self._kept: tuple[object, object, object, np.ndarray] | None = None

    def get(self, el: Any, state: object, make: Callable[[], np.ndarray]) -> np.ndarray:
        kept = self._kept
        if kept is None or kept[0] is not el or kept[1] is not el.problem or kept[2] != state:
            value = make()
            value.setflags(write=False)
            kept = self._kept = (el, el.problem, state, value)
        return kept[3]

    def clear(self) -> None:
        self._kept = None


def kept_bound(optimum: float, widen: float = 0.0, scale: float = 1.0) -> float:
    """Upper bound that keeps a solved level at its optimum (SLP eq. 3c).

    Exact by default: on the letter's nearly singular family a keep of only
    1e-9 lets the next level drop by ~5e-4 (measured against DT's zero gap).
    ``widen > 0`` adds ``widen·(SLP_KEEP_ABS·scale + SLP_KEEP_REL·|v|)`` for retries, where
    ``scale`` is the level's ``Σ‖a‖`` (document units per unit of normalised violation: the
    LP's tolerances act on normalised rows, so an absolute allowance must scale with them).
    """
    return optimum + widen * (SLP_KEEP_ABS * scale + SLP_KEEP_REL * abs(optimum))


def level_scales(el: Any) -> np.ndarray:
    """Each LP level's ``Σ_j ‖a_j‖`` (≥ 1e-300): what a normalised tolerance is worth there."""
    return np.maximum(np.array([b.norm_sum for b in el.blocks]), 1e-300)


def failed(sol: BackendSolution, what: str) -> Outcome:
    return Outcome(sol.status, None, f"{what}: {sol.message or sol.status.value}")
