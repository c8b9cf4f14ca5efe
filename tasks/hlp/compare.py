"""Is a result lexicographically equal to the reference, level by level?"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, row_norms
from taskstack.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL


def level_mismatch(
    violations: Sequence[float],
    reference: Sequence[float],
    *,
    abs_tol: float = LEVEL_MATCH_ABS,
    rel_tol: float = LEVEL_MATCH_REL,
    scales: Sequence[float] | None = None,
) -> int | None:
    """Index of the first level whose violation differs from the reference, else None.

    Level ``k`` matches when ``|v_k − v_k^ref| ≤ abs_tol·s_k + rel_tol·|v_k^ref|``, with
    ``s_k`` the level's scale — its ``Σ‖a‖`` (:func:`level_scales`) for problems whose levels
    differ in size by decades — or 1.
    """
    v = np.asarray(violations, dtype=float)
    ref = np.asarray(reference, dtype=float)
    if v.shape != ref.shape:
        raise ValueError(f"{v.size} levels against {ref.size} in the reference")
    s = np.ones_like(ref) if scales is None else np.asarray(scales, dtype=float)
    bad = ~(np.abs(v - ref) <= abs_tol * s + rel_tol * np.abs(ref))  # NaN counts as bad
    hits = np.flatnonzero(bad)
    return int(hits[0]) if hits.size else None


def level_scales(problem: HierarchicalProblem, *, l1: bool = False) -> np.ndarray:
    """Each level's ``Σ_j ‖a_j‖`` [document units per unit of normalised violation]; with
    ``l1`` the regularisation level ``x = 0`` (n unit rows) last."""
    s = [float(row_norms(lv.rows.A).sum()) for lv in problem.levels]
    return np.array([*s, float(problem.n)] if l1 else s)


def levels_match(violations: Sequence[float], reference: Sequence[float], **tol: float) -> bool:
    """True when every level matches (see ``level_mismatch``)."""
    return level_mismatch(violations, reference, **tol) is None
