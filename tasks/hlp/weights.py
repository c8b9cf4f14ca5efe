"""Heuristic level weights of the weighted LP (letter eqs. 8–9).

The penalty of a soft row ``j`` of level ``i`` is ``ε_i ‖a_ij‖ · dist_j(x)``; its
gradient norm is ``ε_i ‖a_ij‖``. The gradients of all lower levels together are at
most ``Σ_{k>i} ε_k Σ_j ‖a_kj‖``. Asking every row of level ``i`` to dominate that
sum ``γ_i`` times gives

    ε_p = 1,    ε_i = γ_i · Σ_{k>i} ε_k · N_k / min_j ‖a_ij‖,    N_k = Σ_j ‖a_kj‖,

which is eq. 9 (``N_k = m_k``, ``min = 1``) for unit-norm rows. With ℓ2
regularisation the quadratic ``½ xᵀQx`` (weight 1) sits below level ``p``; its
gradient is bounded by ``‖Q‖₂·R`` (``R`` the radius of the x box), which plays the
role of ``N`` below the last LP level.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

DEFAULT_GAMMA = 200.0  # fixed-γ WLP: the accuracy benchmark's best single value
DEFAULT_ADAPTIVE_GAMMA0 = (
    10.0  # adaptive WLP: starting γ (accuracy benchmark: fewest solves, all exact)
)


def heuristic_weights(
    gammas: Sequence[float],
    norm_sums: Sequence[float],
    norm_mins: Sequence[float],
    *,
    below_last: float = 0.0,
) -> np.ndarray:
    """Weights ``ε`` of eq. 8 for levels ordered highest priority first.

    Args:
        gammas: γ_i per level (the last level's γ only matters with ``below_last``).
        norm_sums: ``N_k = Σ_j ‖a_kj‖`` per level.
        norm_mins: ``min_j ‖a_kj‖`` per level (1 for unit rows).
        below_last: gradient bound of what lies below the last level (the ℓ2
            regulariser); 0 when nothing does, and then ``ε_p = 1``.

    Returns:
        ε per level, ``ε_p = 1`` (or ``γ_p·below_last/min`` with ℓ2 below).
    """
    # Plain floats: the control loop calls this every step for ~5 levels.
    eps = [0.0] * len(gammas)
    below = float(below_last)  # Σ_{k>i} ε_k N_k, growing upward
    for i in range(len(gammas) - 1, -1, -1):
        # Nothing below (last level, or only empty levels below): weight 1.
        nm = float(norm_mins[i])
        e = (float(gammas[i]) * below / nm if nm > 0.0 else np.inf) if below > 0.0 else 1.0
        eps[i] = e
        below += e * float(norm_sums[i])
    return np.array(eps)
