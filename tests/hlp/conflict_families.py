"""Infeasible hard levels by seed, and an irreducibility check that does not use the library.

Each family draws a contradiction and hides it among rows that hold: dependent rows (a row
that is a positive combination of others, duplicated and scaled copies), box conflicts
(multi-variable rows and singleton rows against ``x_lb ≤ x ≤ x_ub``, an inverted box or row,
two sources within rounding of the same bound) and rate-box conflicts. The check decides
feasibility of a named subset with scipy's ``linprog`` on an elastic LP of its own (one slack
per side, rows divided by their norms), never through ``taskstack.hlp``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.settings import RateBounds

FAMILIES = ("dependent", "bounds", "rate")
INFEASIBLE_ABOVE = 1e-6  # total normalised violation: clearly infeasible above this
FEASIBLE_BELOW = 1e-8  # ... and clearly feasible below this (the families keep margins ≥ 1e-3)


@dataclass(frozen=True)
class Case:
    """One infeasible hard level (with a rate box or not) and the family it is from."""

    family: str
    problem: HierarchicalProblem
    rate_bounds: RateBounds | None


def _soft(n: int) -> tuple[Level, ...]:
    return (Level("soft", Rows(np.ones((1, n)), np.array([1.0]), np.array([1.0]))),)


def _consistent_rows(rng: np.random.Generator, x0: np.ndarray, k: int) -> Rows:
    """``k`` random rows that hold at ``x0`` with a margin."""
    A = rng.standard_normal((k, x0.size))
    ax = A @ x0
    lb = ax - rng.uniform(0.5, 3.0, k)
    ub = ax + rng.uniform(0.5, 3.0, k)
    lb[rng.random(k) < 0.3] = -np.inf
    ub[rng.random(k) < 0.3] = np.inf
    return Rows(A, lb, ub)


def _shuffle(rng: np.random.Generator, rows: Rows) -> Rows:
    order = rng.permutation(rows.m)
    return Rows(rows.A[order], rows.lb[order], rows.ub[order])


def _dependent(rng: np.random.Generator) -> Case:
    """``Σ c_j a_j + a_k = 0`` with ``Σ c_j b_j + b_k < 0`` over ``a·x ≤ b``, plus copies."""
    n = int(rng.integers(3, 8))
    k = int(rng.integers(2, 5))
    x0 = rng.uniform(-1, 1, n)
    base = rng.standard_normal((k - 1, n))
    c = rng.uniform(0.5, 2.0, k - 1)
    a_last = -(c @ base)
    A = np.vstack([base, a_last])
    b = A @ x0 + rng.uniform(0.1, 1.0, k)
    b[-1] -= (np.concatenate([c, [1.0]]) @ b) + rng.uniform(0.05, 0.5)  # Σ c b + b_k < 0
    rows = [Rows(A, np.full(k, -np.inf), b)]
    for j in rng.choice(k, size=int(rng.integers(1, k + 1)), replace=True):
        s = rng.uniform(0.5, 3.0)  # a scaled copy, as tight or looser
        looser = rng.choice([0.0, rng.uniform(0.01, 0.2)])
        rows.append(Rows(s * A[j : j + 1], np.array([-np.inf]), np.array([s * (b[j] + looser)])))
    flip = rng.random() < 0.5  # some rows written as −a·x ≥ −b
    if flip:
        rows[0] = Rows(-rows[0].A, -rows[0].ub, np.full(k, np.inf))
    rows.append(_consistent_rows(rng, x0, int(rng.integers(2, 8))))
    hard = _shuffle(rng, Rows.stack(rows, n))
    return Case("dependent", HierarchicalProblem(n, _soft(n), hard), None)


def _singleton(n: int, i: int, lo: float, hi: float, scale: float) -> Rows:
    a = np.zeros((1, n))
    a[0, i] = scale
    lb, ub = (lo * scale, hi * scale) if scale > 0 else (hi * scale, lo * scale)
    return Rows(a, np.array([lb]), np.array([ub]))


def _bounds(rng: np.random.Generator) -> Case:
    """The box against a multi-variable row, singleton rows (copies, near ties), or itself."""
    n = int(rng.integers(2, 7))
    x_lb = rng.uniform(-2.0, -0.5, n)
    x_ub = rng.uniform(0.5, 2.0, n)
    x0 = (x_lb + x_ub) / 2
    rows = [_consistent_rows(rng, x0, int(rng.integers(1, 5)))]
    kind = int(rng.integers(0, 5))
    i = int(rng.integers(n))
    if kind == 0:  # a·x ≥ max over the box + δ
        a = rng.standard_normal(n)
        top = np.where(a > 0, a * x_ub, a * x_lb).sum()
        rows.append(Rows(a[None], np.array([top + rng.uniform(0.05, 0.5)]), np.array([np.inf])))
    elif kind == 1:  # x_i ≥ above the box, twice (scaled copies), maybe a near tie
        v = x_ub[i] + rng.uniform(0.1, 1.0)
        rows.append(_singleton(n, i, v, np.inf, rng.uniform(0.5, 3.0)))
        rows.append(_singleton(n, i, v * (1 - rng.choice([0.0, 1e-7])), np.inf, -2.0))
    elif kind == 2:  # the box itself inverted at i
        x_lb[i], x_ub[i] = x_ub[i] + 0.5, x_ub[i]
        rows.append(_singleton(n, i, x_lb[i], np.inf, 1.0))
    elif kind == 3:  # a singleton row inverted by itself
        rows.append(_singleton(n, i, 0.3, 0.1, rng.choice([-1.5, 1.0])))
    else:  # x_i + x_j ≥ ... with x_i capped by a singleton row below the box too
        j = (i + 1) % n
        cap = x_ub[i] - 0.3
        rows.append(_singleton(n, i, -np.inf, cap, 1.0))
        a = np.zeros(n)
        a[i], a[j] = 1.0, 1.0
        rows.append(Rows(a[None], np.array([cap + x_ub[j] + 0.1]), np.array([np.inf])))
    hard = _shuffle(rng, Rows.stack(rows, n))
    return Case("bounds", HierarchicalProblem(n, _soft(n), hard, x_lb=x_lb, x_ub=x_ub), None)


def _rate(rng: np.random.Generator) -> Case:
    """The rate box against the box, singleton rows or a multi-variable row."""
    n = int(rng.integers(2, 7))
    x_prev = rng.uniform(-1.0, 1.0, n)
    ts = 0.01
    rate = rng.uniform(1.0, 20.0, n)
    rb = RateBounds(x_prev, -rate, rate, ts)
    r_lo, r_hi = rb.box()
    x_lb, x_ub = np.full(n, -np.inf), np.full(n, np.inf)
    rows = [_consistent_rows(rng, x_prev, int(rng.integers(1, 5)))]
    kind = int(rng.integers(0, 4))
    i = int(rng.integers(n))
    if kind == 0:  # a box that excludes the reachable interval
        x_lb = r_lo - 5.0
        x_ub = r_hi + 5.0
        x_lb[i] = r_hi[i] + rng.uniform(0.01, 0.5)
    elif kind == 1:  # a singleton row beyond reach, twice
        v = r_lo[i] - rng.uniform(0.01, 0.5)
        rows.append(_singleton(n, i, -np.inf, v, rng.uniform(0.5, 2.0)))
        rows.append(_singleton(n, i, -np.inf, v, 1.0))
    elif kind == 2:  # a·x beyond what the rate box reaches
        a = rng.standard_normal(n)
        top = np.where(a > 0, a * r_hi, a * r_lo).sum()
        rows.append(Rows(a[None], np.array([top + rng.uniform(0.01, 0.3)]), np.array([np.inf])))
    else:  # box and rate box both below a row
        x_ub = r_hi + rng.uniform(-0.01, 0.01, n)
        rows.append(_singleton(n, i, max(x_ub[i], r_hi[i]) + 0.05, np.inf, 1.0))
    hard = _shuffle(rng, Rows.stack(rows, n))
    problem = HierarchicalProblem(n, _soft(n), hard, x_lb=x_lb, x_ub=x_ub)
    return Case("rate", problem, rb)


def make_case(seed: int) -> Case:
    """The infeasible hard level of ``seed`` (its family is ``seed % 3``)."""
    rng = np.random.default_rng(seed)
    return (_dependent, _bounds, _rate)[seed % 3](rng)


def _constraints(case: Case) -> dict[str, tuple[np.ndarray, float, float]]:
    """Every hard constraint, by its name: ``hard[r]``, ``bounds[i]``, ``rate_bounds[i]``."""
    p = case.problem
    out: dict[str, tuple[np.ndarray, float, float]] = {}
    for r in range(p.hard.m):
        out[f"hard[{r}]"] = (p.hard.A[r], float(p.hard.lb[r]), float(p.hard.ub[r]))
    eye = np.eye(p.n)
    for i in range(p.n):
        out[f"bounds[{i}]"] = (eye[i], float(p.x_lb[i]), float(p.x_ub[i]))
    if case.rate_bounds is not None:
        lo, hi = case.rate_bounds.box()
        for i in range(p.n):
            out[f"rate_bounds[{i}]"] = (eye[i], float(lo[i]), float(hi[i]))
    return out


def least_violation(case: Case, names: Sequence[str]) -> float:
    """Least total normalised violation of the named constraints (0: they hold together)."""
    cons = _constraints(case)
    n = case.problem.n
    sides: list[tuple[np.ndarray, float]] = []  # g·x ≤ h
    const = 0.0  # all-zero rows: a violation no x changes
    for name in names:
        a, lo, hi = cons[name]
        norm = float(np.linalg.norm(a))
        if norm == 0.0:
            const += max(lo, 0.0) + max(-hi, 0.0)
            continue
        if np.isfinite(lo):
            sides.append((-a / norm, -lo / norm))
        if np.isfinite(hi):
            sides.append((a / norm, hi / norm))
    if not sides:
        return const
    G = np.array([g for g, _ in sides])
    h = np.array([v for _, v in sides])
    k = G.shape[0]
    # min Σ s  s.t.  G x − s ≤ h, s ≥ 0
    c = np.concatenate([np.zeros(n), np.ones(k)])
    A_ub = np.hstack([G, -np.eye(k)])
    res = linprog(c, A_ub=A_ub, b_ub=h, bounds=[(None, None)] * n + [(0, None)] * k,
                  method="highs")  # fmt: skip
    assert res.status == 0, res.message
    return const + float(res.fun)


def irreducibility(case: Case, names: Sequence[str]) -> tuple[bool, list[str]]:
    """``(the set is infeasible, [members whose removal leaves it infeasible])``."""
    infeasible = least_violation(case, names) > INFEASIBLE_ABOVE
    extra = [m for m in names if least_violation(case, [x for x in names if x != m])
             > FEASIBLE_BELOW]  # fmt: skip
    return infeasible, extra
