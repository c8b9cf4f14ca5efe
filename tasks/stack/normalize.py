"""Row normalisation of the letter (§II-A.2) — the one place it is done.

The stack delivers rows in physical units (see each task's ``row_units``), so the core's
violations ``v_k(x) = Σ_j max(0, lb_kj − a_kj·x) + max(0, a_kj·x − ub_kj)`` are in those units
(m/s for Cartesian rows, rad/s for joint rows, ...). The letter assumes unit-ℓ2-norm rows, for
which a violation is a distance in x-space. :func:`normalize_rows` divides each row and its
bounds by the row's ℓ2 norm and returns the scale, so that

    violation_physical = violation_normalised · scale          (row by row)

An all-zero row (norm below ``ZERO_ROW_NORM``, e.g. a collision row at a configuration where the
two frames do not depend on q) is left unscaled (scale 1): its violation is a constant.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows, row_norms


class NormalizedRows(NamedTuple):
    rows: Rows  # unit-ℓ2-norm rows (zero rows unchanged)
    scale: np.ndarray  # (m,) the original row norms (1 for zero rows)


class NormalizedProblem(NamedTuple):
    problem: HierarchicalProblem
    hard_scale: np.ndarray  # (m_hard,)
    level_scales: tuple[np.ndarray, ...]  # one (m_k,) array per relaxable level


def normalize_rows(rows: Rows) -> NormalizedRows:
    """Divide every row ``lb ≤ a·x ≤ ub`` by ``‖a‖₂`` (all-zero rows are kept as they are)."""
    norms = row_norms(rows.A)
    scale = np.where(norms > 0.0, norms, 1.0)
    return NormalizedRows(Rows(rows.A / scale[:, None], rows.lb / scale, rows.ub / scale), scale)


def normalize_problem(problem: HierarchicalProblem) -> NormalizedProblem:
    """Normalise the hard rows and every level (bounds on x are left as they are)."""
    hard = normalize_rows(problem.hard)
    levels = []
    scales = []
    for lvl in problem.levels:
        nr = normalize_rows(lvl.rows)
        levels.append(Level(lvl.name, nr.rows, lvl.gamma))
        scales.append(nr.scale)
    out = HierarchicalProblem(
        n=problem.n,
        levels=tuple(levels),
        hard=hard.rows,
        x_lb=problem.x_lb.copy(),
        x_ub=problem.x_ub.copy(),
    )
    return NormalizedProblem(out, hard.scale, tuple(scales))
