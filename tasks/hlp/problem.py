"""Numeric hierarchical problem: what every solver method consumes.

A problem has ``n`` decision variables, optional box bounds, one hard level
(level 0) and a list of relaxable levels, highest priority first. Every level is
a block of double-sided rows ``lb <= A x <= ub`` (``-inf``/``+inf`` for a missing
side, ``lb == ub`` for an equality).

The ℓ1 violation of a level is measured in the problem's own units:

    v_k(x) = Σ_j max(0, lb_kj − a_kj·x) + max(0, a_kj·x − ub_kj).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from taskstack.tolerances import ZERO_ROW_NORM


class Rows(NamedTuple):
    """A block of double-sided linear rows ``lb <= A x <= ub``."""

    A: np.ndarray  # (m, n)
    lb: np.ndarray  # (m,), -inf where unbounded below
    ub: np.ndarray  # (m,), +inf where unbounded above

    @staticmethod
    def empty(n: int) -> Rows:
        return Rows(np.zeros((0, n)), np.zeros(0), np.zeros(0))

    @property
    def m(self) -> int:
        return int(self.A.shape[0])

    @staticmethod
    def stack(blocks: list[Rows], n: int) -> Rows:
        """Concatenate blocks of rows over the same ``n`` variables."""
        if not blocks:
            return Rows.empty(n)
        return Rows(
            np.vstack([b.A for b in blocks]).reshape(-1, n),
            np.concatenate([b.lb for b in blocks]),
            np.concatenate([b.ub for b in blocks]),
        )


@dataclass(frozen=True)
class Level:
    """One relaxable priority level."""

    name: str
    rows: Rows
    gamma: float | None = None  # per-level γ; None = solver default


@dataclass(frozen=True)
class HierarchicalProblem:
    """A strict hierarchy: hard rows and bounds, then relaxable levels (highest first).

    ``stacked`` is for builders that keep every relaxable row in one buffer (a control loop
    filling preallocated arrays): the rows of all levels, level after level, of which the
    levels' ``rows`` are views. Solvers then read the buffer instead of concatenating.
    """

    n: int
    levels: tuple[Level, ...]
    hard: Rows
    x_lb: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_ub: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stacked: Rows | None = None

    def __post_init__(self) -> None:
        if self.x_lb.size == 0:
            object.__setattr__(self, "x_lb", np.full(self.n, -np.inf))
        if self.x_ub.size == 0:
            object.__setattr__(self, "x_ub", np.full(self.n, np.inf))

    @staticmethod
    def build(
        n: int,
        levels: list[tuple[str, Rows]] | list[Level],
        *,
        hard: Rows | None = None,
        x_lb: np.ndarray | None = None,
        x_ub: np.ndarray | None = None,
    ) -> HierarchicalProblem:
        """Convenience constructor converting lists and tuples to arrays."""
        lv = tuple(
            lvl if isinstance(lvl, Level) else Level(lvl[0], _as_rows(lvl[1], n)) for lvl in levels
        )
        lv = tuple(Level(lvl.name, _as_rows(lvl.rows, n), lvl.gamma) for lvl in lv)
        return HierarchicalProblem(
            n=n,
            levels=lv,
            hard=_as_rows(hard, n) if hard is not None else Rows.empty(n),
            x_lb=np.full(n, -np.inf) if x_lb is None else np.asarray(x_lb, float).copy(),
            x_ub=np.full(n, np.inf) if x_ub is None else np.asarray(x_ub, float).copy(),
        )

    @property
    def level_names(self) -> list[str]:
        return [lvl.name for lvl in self.levels]

    def violations(self, x: np.ndarray) -> np.ndarray:
        """ℓ1 violation of every relaxable level at ``x``, in the problem's units."""
        return np.array([row_violation(lvl.rows, x).sum() for lvl in self.levels])

    def hard_violation(self, x: np.ndarray) -> float:
        """Largest violation of a hard row or bound at ``x`` (0 when feasible)."""
        v = row_violation(self.hard, x)
        vb = np.maximum(0.0, self.x_lb - x) + np.maximum(0.0, x - self.x_ub)
        return float(max(v.max(initial=0.0), vb.max(initial=0.0)))


def row_violation(rows: Rows, x: np.ndarray) -> np.ndarray:
    """Per-row violation ``max(0, lb − Ax) + max(0, Ax − ub)``."""
    ax = rows.A @ x
    with np.errstate(invalid="ignore"):
        return np.maximum(0.0, rows.lb - ax) + np.maximum(0.0, ax - rows.ub)


def row_norms(A: np.ndarray) -> np.ndarray:
    """Euclidean row norms, with all-zero rows reported as exactly 0."""
    norms = np.sqrt(np.vecdot(A, A))
    norms[norms < ZERO_ROW_NORM] = 0.0
    return norms


def _as_rows(rows: Rows | tuple, n: int) -> Rows:
    A, lb, ub = rows
    A = np.asarray(A, dtype=float).reshape(-1, n)
    m = A.shape[0]
    lb = np.full(m, -np.inf) if lb is None else np.asarray(lb, dtype=float).reshape(m)
    ub = np.full(m, np.inf) if ub is None else np.asarray(ub, dtype=float).reshape(m)
    return Rows(A, lb, ub)
