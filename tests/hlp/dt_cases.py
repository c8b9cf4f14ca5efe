"""Problems and solvers shared by the duality-trick tests (the compiled plan, its answers)."""

from __future__ import annotations

import numpy as np
from taskstack.benchmarks.dt_reference import LegacyDualityTrickLP
from taskstack.hlp.methods.dt import DualityTrickLP
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import make_hierarchy, random_problem
from taskstack.hlp.solver import Solver


def legacy_solver(regularization: str = "none") -> Solver:
    """A ``Solver("dt")`` running the former per-call build."""
    return Solver("dt", regularization=regularization, implementation=LegacyDualityTrickLP())


def dt_solver(regularization: str = "none", **kwargs: object) -> Solver:
    """A ``Solver("dt")`` whose DualityTrickLP takes ``kwargs`` (e.g. ``fallback=False``)."""
    return Solver("dt", regularization=regularization,
                  implementation=DualityTrickLP(**kwargs))  # type: ignore[arg-type]  # fmt: skip


def sample_problems() -> list[tuple[HierarchicalProblem, str]]:
    """Small random hierarchies (without and with ℓ1) and letter-family problems."""
    out = []
    for seed in range(40):
        p = make_hierarchy(seed, n=2 + seed % 5, n_levels=1 + seed % 5, integer=bool(seed % 2))
        out.append((p, ("none", "l1")[seed % 2]))
    for seed in range(10):
        out.append((random_problem(2 + seed % 4, seed=seed, n=12, m=12, rank=8), "none"))
    return out


def drifting(steps: int, seed: int = 0) -> list[HierarchicalProblem]:
    """A slowly changing 4-level problem, as a control loop sees it (box ±2: kept)."""
    base = make_hierarchy(seed + 11, n=6, n_levels=4, integer=False)
    rng = np.random.default_rng(seed)
    dA = [0.05 * rng.standard_normal(lv.rows.A.shape) for lv in base.levels]
    out = []
    for t in range(steps):
        s = np.sin(0.1 * t)
        levels = tuple(
            Level(lv.name, Rows(lv.rows.A + s * d, lv.rows.lb + 0.05 * s, lv.rows.ub + 0.05 * s))
            for lv, d in zip(base.levels, dA, strict=True)
        )
        out.append(HierarchicalProblem(base.n, levels, base.hard, base.x_lb, base.x_ub))
    return out


def one_row_levels(levels: int, n: int = 7, seed: int = 0) -> HierarchicalProblem:
    """``levels`` levels of one random inequality row each, in a ±1 box (deep but small)."""
    rng = np.random.default_rng(seed)
    lv = [Level(f"L{k}", Rows(rng.standard_normal((1, n)), [-np.inf], [rng.standard_normal()]))
          for k in range(levels)]  # fmt: skip
    empty = Rows(np.zeros((0, n)), np.zeros(0), np.zeros(0))
    return HierarchicalProblem(n, tuple(lv), empty, np.full(n, -1.0), np.full(n, 1.0))
