"""Random hierarchical problems: the letter's benchmark family and two test families.

* :func:`random_problem`, the letter's family (Table I, Fig. 3): ``n`` variables; ``m``
  equality rows of rank ``r`` and ``m`` two-sided inequality rows of rank ``r`` (``r`` random
  rows, ``m − r`` more as random combinations of them, shuffled). Equalities get
  ``1e-5·randn`` noise (numerically full rank, nearly singular), ``b = randn``; inequalities
  ``ub = randn``, ``lb = ub − 1``. Every row is normalised with its bounds; ``x`` is boxed at
  ``±1e6``. ``levels`` counts the hard level: each level takes ``⌊m/levels⌋`` equality and as
  many inequality rows, the last level also the remainder.
* :func:`feasible_hierarchy`: every size and scale a document may hold, a feasible hard level.
* :func:`make_hierarchy`: small, often conflicting levels with exact ties (degenerate LPs).
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows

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


def feasible_hierarchy(
    seed: int | np.random.Generator,
    *,
    max_n: int = 40,
    max_levels: int = 10,
    max_rows: int = 12,
    magnitude: float = 1e6,
) -> HierarchicalProblem:
    """A random hierarchy with a feasible hard level, of varied size and scale.

    Sizes: ``n`` up to ``max_n`` variables, up to ``max_levels`` relaxable levels of 1 to
    ``max_rows`` rows each — equalities, one- and two-sided inequalities, rank-deficient blocks
    and duplicated rows (degenerate LPs) — and a box on x. Each level is scaled by a factor
    ``10^U(−log m, log m)`` (``m = magnitude``), which leaves its optimal set unchanged: the
    numbers span what a document may hold. The hard level (up to ``n`` rows and the box) holds
    at a random point, so every such problem has an optimum.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, max_n + 1))
    x0 = rng.uniform(-1.0, 1.0, n)
    lg = np.log10(magnitude)

    def block(m: int) -> np.ndarray:
        r = int(rng.integers(1, min(m, n) + 1))  # rank
        B = rng.standard_normal((r, n))
        A = rng.standard_normal((m, r)) @ B if rng.random() < 0.5 else rng.standard_normal((m, n))
        if rng.random() < 0.3 and m > 1:  # a duplicated row
            A[-1] = A[0]
        return A

    mh = int(rng.integers(0, n + 1))
    Ah = block(mh) if mh else np.zeros((0, n))
    ax = Ah @ x0
    hard = Rows(Ah, ax - rng.uniform(0.0, 1.0, mh), ax + rng.uniform(0.0, 1.0, mh))
    levels = []
    for k in range(int(rng.integers(1, max_levels + 1))):
        m = int(rng.integers(1, max_rows + 1))
        A = block(m)
        kind = rng.integers(0, 3, m)  # 0 equality, 1 upper only, 2 two-sided
        centre = A @ rng.uniform(-2.0, 2.0, n)
        lb = np.where(kind == 0, centre, np.where(kind == 1, -np.inf, centre - 0.5))
        ub = np.where(kind == 0, centre, np.where(kind == 1, centre, centre + 0.5))
        s = 10.0 ** rng.uniform(-lg, lg)
        levels.append(Level(f"L{k + 1}", Rows(s * A, s * lb, s * ub)))
    box = float(rng.uniform(2.0, 10.0))
    return HierarchicalProblem(
        n=n, levels=tuple(levels), hard=hard, x_lb=np.full(n, -box), x_ub=np.full(n, box)
    )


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


def hard_lexls_problem(seed: int | np.random.Generator, *, max_n: int = 12) -> HierarchicalProblem:
    """Hierarchies built to break lexicographic least squares, each case on purpose.

    2–7 relaxable levels on ``n ≤ max_n`` variables, each level one of: a rank-deficient block
    (dependent rows), equalities with a tiny entry (``±1e-19…1e-12`` relative to the row: a
    column, never a zero), a copy of a higher level's rows with other targets (a pose split over
    levels, the same frame twice), inequalities (one- and two-sided); every level scaled by
    ``10^U(−6, 6)``. The hard level (a box, sometimes rows) holds at a random point.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, max_n + 1))
    x0 = rng.uniform(-1.0, 1.0, n)
    mh = int(rng.integers(0, 3))
    Ah = rng.standard_normal((mh, n))
    hard = Rows(Ah, Ah @ x0 - rng.uniform(0.0, 1.0, mh), Ah @ x0 + rng.uniform(0.0, 1.0, mh))
    raw: list[np.ndarray] = []
    levels = []
    for k in range(int(rng.integers(2, 8))):
        kind = int(rng.integers(0, 4)) if raw else int(rng.choice([0, 1, 3]))
        m = int(rng.integers(1, 5))
        if kind == 0:  # dependent rows: rank < m
            r = int(rng.integers(1, max(1, min(m, n) - 1) + 1))
            A = rng.standard_normal((m, r)) @ rng.standard_normal((r, n))
        elif kind == 1:  # tiny entries: relative, not absolute
            A = rng.standard_normal((m, n))
            A[rng.random((m, n)) < 0.3] = 0.0
            mask = rng.random((m, n)) < 0.2
            A[mask] = rng.choice([-1.0, 1.0], mask.sum()) * 10.0 ** rng.uniform(
                -19, -12, mask.sum()
            )
        elif kind == 2:  # the same rows as a higher level, other targets
            src = raw[int(rng.integers(len(raw)))]
            A = src[rng.permutation(src.shape[0])[: min(m, src.shape[0])]]
            m = A.shape[0]
        else:
            A = rng.standard_normal((m, n))
        raw.append(A)
        ineq = rng.random(m) < (0.6 if kind == 3 else 0.25)
        side = rng.integers(0, 2, m)
        centre = A @ rng.uniform(-3.0, 3.0, n)
        lb = np.where(ineq & (side == 0), -np.inf, np.where(ineq, centre - 0.3, centre))
        ub = np.where(ineq, centre, centre)
        s = 10.0 ** rng.uniform(-6.0, 6.0)
        levels.append(Level(f"L{k + 1}", Rows(s * A, s * lb, s * ub)))
    box = float(rng.uniform(1.5, 5.0))
    return HierarchicalProblem(
        n=n, levels=tuple(levels), hard=hard, x_lb=np.full(n, -box), x_ub=np.full(n, box)
    )
