"""The frozen report every solve returns."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import StrEnum
from typing import Any

import numpy as np
from taskstack.hlp.rows import RowRef


class Status(StrEnum):
    """Outcome of one hierarchical solve. Only ``OPTIMAL`` carries an ``x``."""

    OPTIMAL = "optimal"
    INFEASIBLE_HARD = "infeasible_hard"  # level 0 (hard rows, bounds, rate bounds) contradictory
    ITERATION_LIMIT = "iteration_limit"
    TIME_LIMIT = "time_limit"  # the call's time budget ran out (no x)
    UNBOUNDED = "unbounded"
    SOLVER_ERROR = "solver_error"


class Verification(StrEnum):
    """How an answer's lexicographic optimality was established (None: by the method itself).

    Adaptive WLP checks every call; DT reports only its fallback.
    """

    VERIFIED = "verified"  # adaptive: every violated level re-checked this call, no better point
    CORRECTED = "corrected"  # adaptive: a failure was found, γ raised, level pinned, re-solved
    SLP_FALLBACK = "slp_fallback"  # adaptive's budget spent / a weighted LP or DT failed: SLP


@dataclass(frozen=True)
class SolveResult:
    """Report of one solve.

    ``violations[k]`` is the ℓ1 violation of level ``level_names[k]`` in the
    problem's own units; with regularisation the last entry is ``‖x‖₁`` (l1) or
    ``½ xᵀQx`` (l2), named ``"regularization"``.
    """

    status: Status
    method: str
    regularization: str
    x: np.ndarray | None
    level_names: tuple[str, ...]
    violations: tuple[float, ...]
    hard_violation: float  # max violation of the hard level at x (box in x units, rows unit-normed)
    solves: int  # LP/QP solves, verification solves included
    iterations: int  # simplex / QP iterations, all solves
    solver_time_s: float  # [s] inside the solver's run calls (or the kept-basis check)
    wall_time_s: float  # [s] whole call: build, solves, extraction
    weights: tuple[float, ...] | None = None
    gammas: tuple[float, ...] | None = None
    verification: Verification | None = None
    infeasible_rows: tuple[RowRef, ...] = ()
    lp_size: tuple[int, int, int] | None = None  # (rows, cols, nonzeros) of the largest LP
    message: str = ""
    kept_basis_solves: int = 0  # LP solves answered by the last basis, checked optimal
    extra: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def _of(cls, **fields: Any) -> SolveResult:
        """The result of ``fields`` (every field but ``extra`` named): what ``__init__`` makes,
        without its one ``object.__setattr__`` per field (paid on every control step)."""
        if fields.keys() != _FIELDS_BUT_EXTRA:
            raise TypeError(f"SolveResult fields: {sorted(_FIELDS_BUT_EXTRA ^ fields.keys())}")
        obj = object.__new__(cls)
        obj.__dict__.update(fields, extra={})
        return obj

    @classmethod
    def _kept_basis_answer(
        cls,
        labels: tuple[str, str],
        x: np.ndarray | None,
        level_names: tuple[str, ...],
        violations: tuple[float, ...],
        hard_violation: float,
        solver_time_s: float,
        wall_time_s: float,
        weights: tuple[float, ...],
        gammas: tuple[float, ...],
        lp_size: tuple[int, int, int],
        verification: Verification | None = None,
        iterations: int = 0,
    ) -> SolveResult:
        """An optimal result of one weighted LP solve answered by the kept basis (``labels``:
        method, regularisation; ``verification``: adaptive WLP's, its checks proved by that
        basis; ``iterations``: pivots from it): what :meth:`_of` makes of it, without its
        keyword dict."""
        obj = object.__new__(cls)
        obj.__dict__.update(
            status=Status.OPTIMAL, method=labels[0], regularization=labels[1], x=x,
            level_names=level_names, violations=violations, hard_violation=hard_violation,
            solves=1, iterations=iterations, solver_time_s=solver_time_s, wall_time_s=wall_time_s,
            weights=weights, gammas=gammas, verification=verification, infeasible_rows=(),
            lp_size=lp_size, message="", kept_basis_solves=1, extra={},
        )  # fmt: skip
        return obj

    @classmethod
    def _measured_answer(
        cls,
        labels: tuple[str, str],
        x: np.ndarray,
        level_names: tuple[str, ...],
        violations: tuple[float, ...],
        hard_violation: float,
        solves: int,
        iterations: int,
        solver_time_s: float,
        wall_time_s: float,
        verification: Verification | None,
        lp_size: tuple[int, int, int] | None,
        message: str,
        kept_basis_solves: int,
    ) -> SolveResult:
        """An optimal result whose violations the method measured at ``x`` itself (hqp's
        kernel; ``labels``: method, regularisation): what :meth:`_of` makes of it, without
        its keyword dict."""
        obj = object.__new__(cls)
        obj.__dict__.update(
            status=Status.OPTIMAL, method=labels[0], regularization=labels[1], x=x,
            level_names=level_names, violations=violations, hard_violation=hard_violation,
            solves=solves, iterations=iterations, solver_time_s=solver_time_s,
            wall_time_s=wall_time_s, weights=None, gammas=None, verification=verification,
            infeasible_rows=(), lp_size=lp_size, message=message,
            kept_basis_solves=kept_basis_solves, extra={},
        )  # fmt: skip
        return obj

    @property
    def ok(self) -> bool:
        return self.status == Status.OPTIMAL

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict (``x`` is null unless optimal; non-finite numbers become null)."""
        return {
            "status": self.status.value,
            "method": self.method,
            "regularization": self.regularization,
            "x": None if self.x is None else [float(v) for v in self.x],
            "levels": list(self.level_names),
            "violations": [_num(v) for v in self.violations],
            "hard_violation": _num(self.hard_violation),
            "solves": self.solves,
            "iterations": self.iterations,
            "kept_basis_solves": self.kept_basis_solves,
            "solve_time_s": self.solver_time_s,
            "wall_time_s": self.wall_time_s,
            "weights": None if self.weights is None else [float(w) for w in self.weights],
            "gammas": None if self.gammas is None else [float(g) for g in self.gammas],
            "verification": None if self.verification is None else self.verification.value,
            "infeasible_rows": [str(r) for r in self.infeasible_rows],
            "lp_size": None if self.lp_size is None else list(self.lp_size),
            "message": self.message,
        }


def _num(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


_FIELDS_BUT_EXTRA = {f.name for f in fields(SolveResult)} - {"extra"}
