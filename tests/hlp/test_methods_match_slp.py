"""Every exact method matches the sequential reference level by level."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from taskstack.hlp.compare import level_mismatch
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import make_hierarchy, random_problem
from taskstack.hlp.solver import Solver, solve

from tests.hlp.strategies import hierarchies

EXACT = [
    ("wlp-adaptive", {}),
    ("wlp-adaptive", {"adaptive_pin": False}),
    ("dt", {}),
]
PROPERTY = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _check(problem: HierarchicalProblem, method: str, kwargs: dict, reg: str) -> None:
    ref = solve(problem, method="slp", regularization=reg)
    assert ref.ok, ref.message
    got = Solver(method, regularization=reg, **kwargs).solve(problem)
    if method == "dt" and not got.ok:
        # The folded LP is badly scaled by construction (HiGHS may end 'Unknown'):
        # a reported failure is allowed, a wrong x is not.
        assert got.x is None and got.status.value == "solver_error", got.message
        return
    assert got.ok, f"{method}: {got.status} {got.message}"
    bad = level_mismatch(got.violations, ref.violations)
    assert bad is None, (
        f"{method} {kwargs}: level {got.level_names[bad]} "
        f"{got.violations[bad]!r} vs slp {ref.violations[bad]!r}"
    )
    assert got.hard_violation <= 1e-7


@pytest.mark.parametrize(("method", "kwargs"), EXACT)
@PROPERTY
@given(problem=hierarchies)
def test_exact_methods_match_slp(problem: HierarchicalProblem, method: str, kwargs: dict) -> None:
    _check(problem, method, kwargs, "none")


@pytest.mark.parametrize(("method", "kwargs"), EXACT)
@PROPERTY
@given(problem=hierarchies)
def test_exact_methods_match_slp_with_l1(
    problem: HierarchicalProblem, method: str, kwargs: dict
) -> None:
    _check(problem, method, kwargs, "l1")


@PROPERTY
@given(problem=hierarchies)
def test_l2_regularised_methods_match_slp(problem: HierarchicalProblem) -> None:
    """The ℓ2 step is unique: x itself must agree, not only the level violations.

    ProxSuite can fail on degenerate optimum sets (~0.3 % of these problems,
    measured); a failure must then be reported, never returned as an x.
    """
    ref = solve(problem, method="slp", regularization="l2")
    for method in ("wlp-adaptive", "dt"):
        got = solve(problem, method=method, regularization="l2")
        for r in (ref, got):
            assert r.ok or (r.x is None and r.status.value != "optimal"), r.message
        if ref.ok and got.ok:
            assert level_mismatch(got.violations[:-1], ref.violations[:-1]) is None, method
            np.testing.assert_allclose(got.x, ref.x, atol=1e-3, err_msg=method)


def test_l2_step_failures_are_rare() -> None:
    failures = 0
    for seed in range(100):
        p = make_hierarchy(seed, n=2 + seed % 5, n_levels=1 + seed % 5, integer=bool(seed % 2))
        failures += not solve(p, method="wlp-adaptive", regularization="l2").ok
    assert failures <= 3


def test_fixed_gamma_wlp_is_exact_on_easy_problems() -> None:
    """Fixed-γ WLP is a heuristic (letter §III-A); on 2–3 levels of the family it is exact."""
    for seed in range(10):
        for levels in (2, 3):
            p = random_problem(levels, seed=seed)
            ref, got = solve(p, method="slp"), solve(p, method="wlp", gamma=500.0)
            assert level_mismatch(got.violations, ref.violations) is None, (levels, seed)


def test_fixed_gamma_wlp_can_fail_and_adaptive_repairs_it() -> None:
    """A known failure of γ = 200 at 5 levels (seed 3): adaptive finds and fixes it."""
    p = random_problem(5, seed=3)
    ref = solve(p, method="slp")
    fixed = solve(p, method="wlp", gamma=200.0)
    adaptive = solve(p, method="wlp-adaptive")
    assert level_mismatch(fixed.violations, ref.violations) is not None
    assert level_mismatch(adaptive.violations, ref.violations) is None
    assert adaptive.verification is not None and adaptive.verification.value != "verified"


@pytest.mark.parametrize("levels", [2, 4, 6])
def test_dt_matches_slp_on_the_letters_dt_family(levels: int) -> None:
    """Letter Fig. 3 family (20 variables, rank 10): DT's per-level optima = SLP's (1e-6)."""
    for seed in range(5):
        p = random_problem(levels, seed=seed, n=20, m=20, rank=10)
        ref, got = solve(p, method="slp"), solve(p, method="dt")
        if not got.ok:  # ill-scaled folded LPs: reported, never silently wrong
            assert got.x is None and got.status.value == "solver_error"
            continue
        assert level_mismatch(got.violations, ref.violations, abs_tol=1e-6, rel_tol=1e-6) is None
        assert got.lp_size is not None and got.lp_size[0] > ref.lp_size[0]  # type: ignore[index]
