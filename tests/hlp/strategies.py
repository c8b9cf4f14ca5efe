"""Small random hierarchies for property tests (feasible hard level by construction)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows


def make_hierarchy(
    seed: int, n: int, n_levels: int, *, integer: bool = True, box: float = 2.0
) -> HierarchicalProblem:
    """Random levels of 1–4 rows (equalities, one- and two-sided), often conflicting.

    The hard level (box ±``box`` and up to 2 rows) holds at a random ``x0``.
    Integer coefficients make exact ties (degenerate LPs) common on purpose.
    """
    rng = np.random.default_rng(seed)

    def matrix(m: int) -> np.ndarray:
        if integer:
            A = rng.integers(-3, 4, size=(m, n)).astype(float)
            A[np.all(A == 0, axis=1), rng.integers(n)] = 1.0
            return A
        return rng.standard_normal((m, n))

    x0 = rng.uniform(-0.5 * box, 0.5 * box, n)
    mh = int(rng.integers(0, 3))
    Ah = matrix(mh)
    slack = rng.uniform(0.0, 1.0, mh)
    hard = Rows(Ah, Ah @ x0 - slack, Ah @ x0 + rng.uniform(0.0, 1.0, mh))
    levels = []
    for k in range(n_levels):
        m = int(rng.integers(1, 5))
        A = matrix(m)
        kind = rng.integers(0, 3, m)  # 0 equality, 1 upper only, 2 two-sided
        centre = rng.uniform(-3.0, 3.0, m)
        lb = np.where(kind == 0, centre, np.where(kind == 1, -np.inf, centre - 0.5))
        ub = np.where(kind == 0, centre, np.where(kind == 1, centre, centre + 0.5))
        levels.append(Level(f"L{k + 1}", Rows(A, lb, ub)))
    return HierarchicalProblem(
        n=n, levels=tuple(levels), hard=hard, x_lb=np.full(n, -box), x_ub=np.full(n, box)
    )


hierarchies = st.builds(
    make_hierarchy,
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 6),
    n_levels=st.integers(1, 5),
    integer=st.booleans(),
)
