"""The letter's random benchmark family (Table I, Fig. 3).

``n`` variables; ``m`` equality rows of rank ``r`` and ``m`` two-sided inequality
rows of rank ``r`` (``r`` random rows, ``m − r`` more as random combinations of
them, shuffled). Equalities get ``1e-5·randn`` noise (numerically full rank,
nearly singular), ``b = randn``; inequalities ``ub = randn``, ``lb = ub − 1``.
Every row is normalised with its bounds; ``x`` is boxed at ``±1e6``. ``levels``
counts the hard level: each level takes ``⌊m/levels⌋`` equality and as many
inequality rows, the last level also the remainder.
"""

from __future__ import annotations

import numpy as np

from tasks.hlp.problem import HierarchicalProblem, Level, Rows

EQUALITY_NOISE = 1e-5
X_BOX = 1e6


def _rank_deficient(rng: np.random.Generator, m: int, n: int, r: int) -> np.ndarray:
    B = rng.standard_normal((r, n))
    M = np.vstack([B, rng.standard_normal((m - r, r)) @ B])
    return M[rng.permutation(m)]


def random_problem(
    levels: int, *, seed: int | np.random.Generator = 0, n: int = 25, m: int = 25, rank: int = 15
) -> HierarchicalProblem:
    """One problem of the family with ``levels`` levels, hard level included."""
    if levels < 2:
        raise ValueError("levels counts the hard level and must be ≥ 2")
    rng = np.random.default_rng(seed)
    Ae = _rank_deficient(rng, m, n, rank) + EQUALITY_NOISE * rng.standard_normal((m, n))
    be = rng.standard_normal(m)
    Ai = _rank_deficient(rng, m, n, rank)
    ui = rng.standard_normal(m)
    li = ui - 1.0
    ne = np.linalg.norm(Ae, axis=1)
    ni = np.linalg.norm(Ai, axis=1)
    Ae, be = Ae / ne[:, None], be / ne
    Ai, ui, li = Ai / ni[:, None], ui / ni, li / ni
    per = m // levels
    blocks: list[Rows] = []
    for k in range(levels):
        hi = m if k == levels - 1 else (k + 1) * per
        sl = slice(k * per, hi)
        blocks.append(
            Rows(
                np.vstack([Ae[sl], Ai[sl]]),
                np.concatenate([be[sl], li[sl]]),
                np.concatenate([be[sl], ui[sl]]),
            )
        )
    return HierarchicalProblem(
        n=n,
        levels=tuple(Level(f"L{k}", blocks[k]) for k in range(1, levels)),
        hard=blocks[0],
        x_lb=np.full(n, -X_BOX),
        x_ub=np.full(n, X_BOX),
    )
