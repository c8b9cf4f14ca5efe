"""The compiled duality-trick LP answers as SLP does, level by level, and its failures are few.

On the letter's DT family the folded LP alone may fail numerically (never with a wrong x); the
SLP fallback answers those. Every bound on failures is stated with what it was measured on.
"""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.compare import level_mismatch, level_scales
from taskstack.hlp.methods.dt import DualityTrickLP
from taskstack.hlp.methods.dt_plan import REFUSED, problem_folded_size
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import feasible_hierarchy, make_hierarchy, random_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.solver import Solver, solve
from taskstack.tolerances import DT_BOX_RELAX

from tests.hlp.dt_cases import drifting, dt_solver, legacy_solver, sample_problems

# The folded LP's numerical failures on the DT family (fallback off, seeds 0…9), by level count:
# none measured at 2, 3 and 4 levels; at 7, none or one (seed 9, "Primal infeasible or
# unbounded"): the family's nearly dependent rows make the count move with floating-point
# rounding (the DualityTrickLP docstring gives the mechanism).
DT_FAMILY_FOLD_FAILURES = {2: 0, 3: 0, 4: 0, 7: 1}


@pytest.mark.parametrize("levels", list(DT_FAMILY_FOLD_FAILURES))
def test_answers_match_reference_and_slp_on_the_dt_family(levels: int) -> None:
    """The letter's DT family: the folded LP alone answers SLP's levels or fails with a status
    and no x (never a wrong answer), at most as often as measured; with the fallback every
    problem is answered with SLP's levels."""
    failures = 0
    for seed in range(10):
        p = random_problem(levels, seed=seed, n=20, m=20, rank=10)
        slp = solve(p, method="slp")
        new = dt_solver(fallback=False).solve(p)
        if not new.ok:
            assert new.x is None and new.message.startswith("DT:"), (seed, new.message)
            failures += 1
            full = dt_solver().solve(p)
            assert full.ok and full.verification == Verification.SLP_FALLBACK, full.message
            assert level_mismatch(full.violations, slp.violations) is None, (levels, seed)
            continue
        assert level_mismatch(new.violations, slp.violations) is None, (levels, seed)
        old = legacy_solver().solve(p)
        if old.ok:  # the reference fails on some of these (the ±1e6 box), never wrongly
            assert level_mismatch(new.violations, old.violations) is None, (levels, seed)
            assert new.violations[-1] == pytest.approx(old.violations[-1], abs=1e-6)
    assert failures <= DT_FAMILY_FOLD_FAILURES[levels], failures


def test_answers_match_reference_and_slp_on_random_hierarchies() -> None:
    """On small random hierarchies the folded LP alone answers SLP's and the reference's levels."""
    for p, reg in sample_problems():
        slp = solve(p, method="slp", regularization=reg)
        new = dt_solver(reg, fallback=False).solve(p)
        old = legacy_solver(reg).solve(p)
        assert new.ok and old.ok and slp.ok, (new.message, old.message)
        assert level_mismatch(new.violations, slp.violations) is None
        assert level_mismatch(new.violations, old.violations) is None
        assert new.hard_violation <= 1e-7


def test_refreshed_sequence_matches_the_reference_with_one_compilation() -> None:
    """A drifting problem is answered as SLP and the reference do, from one compiled plan."""
    hot = Solver("dt", regularization="l1")
    legacy = legacy_solver("l1")
    for p in drifting(40):
        a, b = hot.solve(p), legacy.solve(p)
        ref = solve(p, method="slp", regularization="l1")
        assert a.ok and b.ok, (a.message, b.message)
        assert level_mismatch(a.violations, b.violations) is None
        assert level_mismatch(a.violations, ref.violations) is None
        assert a.lp_size is not None and a.lp_size[:2] == b.lp_size[:2]  # type: ignore[index]
        assert a.verification is None
    impl = hot.implementation
    assert isinstance(impl, DualityTrickLP)
    assert hot.plan_builds == 1 and impl.plan_builds == 1


def test_a_changed_key_rebuilds_the_plan() -> None:
    """An equality turning two-sided, a row vanishing, an x bound fixed: values only for the
    elastic LP (refreshed in place), a new fold for DT — and the right answer each time."""
    A = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, -1.0]])
    box = (np.full(3, -2.0), np.full(3, 2.0))

    def problem(lb1: float, ub1: float, a2: float, x2_fixed: bool) -> HierarchicalProblem:
        lo, hi = box[0].copy(), box[1].copy()
        if x2_fixed:
            lo[2] = hi[2] = 0.25
        levels = (Level("L1", Rows(A[:1], [lb1], [ub1])),
                  Level("L2", Rows(a2 * A[1:], [0.5], [0.5])),
                  Level("L3", Rows(np.eye(3)[:1], [3.0], [3.0])))  # fmt: skip
        return HierarchicalProblem(3, levels, Rows(np.zeros((0, 3)), [], []), lo, hi)

    steps = [problem(1.0, 1.0, 1.0, False), problem(0.5, 1.5, 1.0, False),
             problem(0.5, 1.5, 0.0, False), problem(0.5, 1.5, 1.0, True),
             problem(0.5, 1.5, 1.0, True)]  # fmt: skip
    hot = Solver("dt")
    for p in steps:
        got, ref = hot.solve(p), solve(p, method="slp")
        assert got.ok, got.message
        assert level_mismatch(got.violations, ref.violations) is None
    impl = hot.implementation
    assert isinstance(impl, DualityTrickLP)
    assert hot.plan_builds == 1  # one elastic structure throughout
    assert impl.plan_builds == 4  # the last step has the key of the one before


def test_a_missed_left_out_bound_is_solved_again_with_it() -> None:
    """Bounds of magnitude ≥ DT_BOX_RELAX are left out; an answer beyond one is re-solved."""
    big = 2.0 * DT_BOX_RELAX
    p = HierarchicalProblem.build(2, [("far", Rows([[1.0, 0.0]], [3 * big], [3 * big])),
                                      ("x1", Rows([[0.0, 1.0]], [1.0], [1.0]))],
                                  x_lb=[-big, -big], x_ub=[big, big])  # fmt: skip
    s = Solver("dt")
    r, ref = s.solve(p), solve(p, method="slp")
    assert r.ok and r.x is not None
    assert r.x[0] == pytest.approx(big) and level_mismatch(r.violations, ref.violations) is None
    impl = s.implementation
    assert isinstance(impl, DualityTrickLP) and impl.plan_builds == 2
    s.solve(p)  # the bound is kept from now on: no third plan
    assert impl.plan_builds == 2


# The folded LP alone failed numerically on 8 to 10 of these 30 problems at 5 levels (the
# family's nearly dependent equalities; the count moves with changes that only perturb
# rounding), the former build on 11; every failure was answered by the SLP fallback.
DT_FAMILY_LP_FAILURES = 10


def test_numerical_failures_are_bounded_and_answered_by_slp() -> None:
    """At 5 levels the folded LP fails at most as often as measured, and SLP answers each."""
    lp_failures = 0
    for i in range(30):
        p = random_problem(5, seed=1000 + i, n=20, m=20, rank=10)
        ref = solve(p, method="slp")
        alone = dt_solver(fallback=False).solve(p)
        lp_failures += not alone.ok
        r = Solver("dt").solve(p)
        assert r.ok, r.message
        assert (r.verification == Verification.SLP_FALLBACK) == (not alone.ok)
        if not alone.ok:
            assert "answered by SLP" in r.message
            assert r.lp_size == alone.lp_size  # the folded LP stays the largest reported
        elif level_mismatch(r.violations, ref.violations) is not None:
            # SLP keeps each level to 1e-9 more than its optimum; on this family that can move
            # a later level by > 1e-5 (measured). adaptive WLP then arbitrates.
            adaptive = solve(p, method="wlp-adaptive")
            assert level_mismatch(r.violations, adaptive.violations) is None
    assert lp_failures <= DT_FAMILY_LP_FAILURES


def test_feasible_hierarchies_are_solved_or_refused_up_front() -> None:
    """On test_robustness's family the folded LP alone answers as SLP does or refuses up front.

    On seeds 0…199: 131 solved, 69 refused, none failed (the former build failed 35 of the 131).
    """
    refused = 0
    for seed in range(40):
        p = feasible_hierarchy(seed)
        size = problem_folded_size(p, regularization="l1")
        r = dt_solver("l1", fallback=False).solve(p)
        if size is not None and size.over_limit:
            assert r.message.startswith(REFUSED) and r.x is None
            refused += 1
            continue
        ref = solve(p, method="slp", regularization="l1")
        assert r.ok, (seed, r.message)
        # Levels scaled by up to 10^±6: compared in normalised units, as tests/hlp/test_robustness
        # does on this family (in problem units a level with Σ‖a‖ = 3.2e7 can differ by 5e-4).
        scales = level_scales(p, l1=True)
        assert level_mismatch(r.violations, ref.violations, scales=scales) is None, seed
    assert 0 < refused < 20


def test_no_failures_on_random_hierarchies() -> None:
    """The folded LP alone solves every small random hierarchy, without and with ℓ1."""
    for seed in range(200):
        p = make_hierarchy(seed, n=2 + seed % 5, n_levels=1 + seed % 5, integer=bool(seed % 2))
        for reg in ("none", "l1"):
            r = dt_solver(reg, fallback=False).solve(p)
            assert r.ok, (seed, reg, r.message)
