"""What a persistent Solver keeps between calls, and that keeping it changes no answer."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.compare import levels_match
from taskstack.hlp.methods.adaptive import AdaptiveWLP
from taskstack.hlp.methods.dt import DualityTrickLP
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.hlp.solver import METHODS, Solver, solve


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
    impl = s.implementation
    assert isinstance(impl, AdaptiveWLP)
    raised = {name for name, g in impl.gammas.items() if g > impl.gamma0}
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


def test_every_method_has_a_builder_and_settings_build_the_same_solver() -> None:
    """The dispatch table covers the enum; Solver(settings=…) answers as the keywords do."""
    assert set(METHODS) == set(Method)
    problem = drifting(1)[0]
    for method in Method:
        settings = SolverSettings(method, Regularization.L1)
        by_settings = Solver.from_settings(settings).solve(problem)
        by_keywords = Solver(method, regularization=Regularization.L1).solve(problem)
        assert by_settings.method == method.value and by_settings.status == by_keywords.status
        assert levels_match(by_settings.violations, by_keywords.violations)


def test_settings_name_the_bad_field_and_what_exists() -> None:
    """A wrong method, field or γ is refused naming it; JSON round-trips."""
    with pytest.raises(ValueError, match=r"method: unknown 'simplex'; one of: slp, wlp, "):
        SolverSettings("simplex")
    with pytest.raises(ValueError, match="gama: unknown field; fields: gamma, method"):
        SolverSettings.from_json({"gama": 1.0})
    with pytest.raises(ValueError, match="gamma: must be a finite number > 0"):
        SolverSettings(gamma=0.0)
    with pytest.raises(TypeError, match="either settings or"):
        Solver(Method.SLP, settings=SolverSettings())
    s = SolverSettings("wlp-adaptive", "l2", "proxsuite", 50.0)
    assert s.method is Method.WLP_ADAPTIVE and SolverSettings.from_json(s.to_json()) == s
    assert Solver.from_settings(s).settings == s


def test_a_given_implementation_is_the_one_that_runs() -> None:
    """Solver(implementation=…) runs that object (a DT without fallback) under the method label."""
    dt = DualityTrickLP(fallback=False)
    s = Solver(Method.DT, regularization=Regularization.L1, implementation=dt)
    r = s.solve(drifting(1)[0])
    assert s.implementation is dt and dt.plan_builds == 1
    assert r.ok and r.method == Method.DT.value
    assert isinstance(Solver(Method.DT).implementation, DualityTrickLP)
