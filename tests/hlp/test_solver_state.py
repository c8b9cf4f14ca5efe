"""What a persistent Solver keeps between calls, and that keeping it changes no answer."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.compare import levels_match
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.solver import Solver, solve


def drifting(steps: int, seed: int = 0) -> list[HierarchicalProblem]:
    """A slowly changing 4-level problem, as a control loop sees it."""
    base = random_problem(4, seed=seed, n=12, m=12, rank=8)
    rng = np.random.default_rng(seed)
    dA = [0.01 * rng.standard_normal(lv.rows.A.shape) for lv in base.levels]
    out = []
    for t in range(steps):
        s = np.sin(0.05 * t)
        levels = tuple(
            Level(lv.name, Rows(lv.rows.A + s * d, lv.rows.lb + 0.01 * s, lv.rows.ub + 0.01 * s))
            for lv, d in zip(base.levels, dA, strict=True)
        )
        out.append(HierarchicalProblem(base.n, levels, base.hard, base.x_lb, base.x_ub))
    return out


@pytest.mark.parametrize("method", ["slp", "wlp", "wlp-adaptive", "dt"])
def test_hot_started_sequence_matches_cold_solves(method: str) -> None:
    problems = drifting(30)
    hot = Solver(method, regularization="l1")
    for p in problems:
        a = hot.solve(p)
        b = solve(p, method=method, regularization="l1")
        assert a.ok and b.ok
        assert levels_match(a.violations, b.violations), method


def test_hot_start_saves_simplex_iterations() -> None:
    problems = drifting(30)
    hot = Solver("wlp", regularization="l1")
    hot_iters = sum(hot.solve(p).iterations for p in problems[1:] if hot)
    cold_iters = sum(solve(p, method="wlp", regularization="l1").iterations for p in problems[1:])
    assert hot_iters < 0.5 * cold_iters


def test_adaptive_checks_every_call_of_a_kept_solver() -> None:
    """A kept solver on a drifting problem: every call checked (no skipped checks) and equal
    to SLP level by level."""
    problems = drifting(30)
    s = Solver("wlp-adaptive", regularization="l1")
    ref = [solve(p, method="slp", regularization="l1") for p in problems]
    for p, r in zip(problems, ref, strict=True):
        got = s.solve(p)
        assert got.verification in (Verification.VERIFIED, Verification.CORRECTED)
        assert levels_match(got.violations, r.violations)


def test_adaptive_gamma_only_grows_where_it_failed() -> None:
    s = Solver("wlp-adaptive")
    p = random_problem(5, seed=3)
    r = s.solve(p)
    g0 = s._impl.gamma0  # type: ignore[union-attr]
    raised = {name for name, g in s._impl.gammas.items() if g > g0}  # type: ignore[union-attr]
    assert r.verification in (Verification.CORRECTED, Verification.SLP_FALLBACK)
    assert raised and raised < set(r.level_names)
    assert levels_match(r.violations, solve(p, method="slp").violations)


def test_result_reports_solves_and_times() -> None:
    r = solve(random_problem(4, seed=2), method="slp", regularization="l1")
    assert r.solves == 4 and r.iterations > 0
    assert 0.0 < r.solver_time_s <= r.wall_time_s
    assert r.lp_size is not None and r.lp_size[1] > 25
    js = r.to_json()
    assert js["status"] == "optimal" and len(js["x"]) == 25 and len(js["violations"]) == 4
