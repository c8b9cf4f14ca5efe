"""Is a result lexicographically equal to the reference, level by level?"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tasks.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL


def level_mismatch(
    violations: Sequence[float],
    reference: Sequence[float],
    *,
    abs_tol: float = LEVEL_MATCH_ABS,
    rel_tol: float = LEVEL_MATCH_REL,
) -> int | None:
    """Index of the first level whose violation differs from the reference, else None.

    Level ``k`` matches when ``|v_k − v_k^ref| ≤ abs_tol + rel_tol·|v_k^ref|``.
    """
    v = np.asarray(violations, dtype=float)
    ref = np.asarray(reference, dtype=float)
    if v.shape != ref.shape:
        raise ValueError(f"{v.size} levels against {ref.size} in the reference")
    bad = ~(np.abs(v - ref) <= abs_tol + rel_tol * np.abs(ref))  # NaN counts as bad
    hits = np.flatnonzero(bad)
    return int(hits[0]) if hits.size else None


def levels_match(violations: Sequence[float], reference: Sequence[float], **tol: float) -> bool:
    """True when every level matches (see ``level_mismatch``)."""
    return level_mismatch(violations, reference, **tol) is None
