"""hqp judged level by level by routes that did not produce it.

Fresh seeds of the hard families (dependent rows, tiny entries, rows repeated at two levels,
inequalities, levels scaled 10^±6) and of the feasible-hierarchy family; on both QP backends
an answer reported optimal must match the reference at every level and have no explicit
dominating point (the descent-LP judge of ``lexls_judge``: an answer the cascade corrected is
judged by it too). A failure status is counted, never accepted as a match.
"""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.lexls_judge import dominated_at, dominating_point, judge
from taskstack.hlp.lexls_reference import lexls_reference
from taskstack.hlp.methods import hqp_check
from taskstack.hlp.methods.hqp_check import first_mismatch, level_norms
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.random_family import feasible_hierarchy, hard_lexls_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import SolverSettings
from taskstack.hlp.solver import solve

SEEDS = range(91_000, 91_060)


def _judge(p: HierarchicalProblem, backend: str) -> str:
    ref = lexls_reference(p)
    assert ref.ok, ref.message
    r = solve(p, settings=SolverSettings("hqp", "none", qp_backend=backend))
    if not r.ok:
        return "failed"
    assert r.verification in (Verification.VERIFIED, Verification.CORRECTED)
    bad = first_mismatch(p, r.x, level_norms(p, r.x), ref.norms)
    assert bad is None, (bad, level_norms(p, r.x).tolist(), ref.norms)
    assert judge(p, r.x, [ref.x]) == "correct"
    return "correct"


@pytest.mark.parametrize("backend", ["daqp", "proxsuite"])
def test_hard_family_matches_the_reference_level_by_level(backend: str) -> None:
    """Every answer reported optimal matches the reference; at most one failure in sixty."""
    verdicts = [_judge(hard_lexls_problem(s), backend) for s in SEEDS]
    assert verdicts.count("failed") <= (0 if backend == "daqp" else 1)


def test_feasible_family_matches_the_reference_level_by_level() -> None:
    """The feasible-hierarchy family (up to 7 levels, 12 variables) on DAQP: all correct."""
    verdicts = [_judge(feasible_hierarchy(s, max_n=12, max_levels=7), "daqp") for s in SEEDS]
    assert verdicts.count("correct") == len(verdicts)


def test_the_reference_finds_the_known_lexicographic_optimum() -> None:
    """x₀ + x₁ = 2 first, then x₀ = 3 and x₁ = 0 (dependent, conflicting): v = (0, √2·…)."""
    A1, A2 = np.array([[1.0, 1.0]]), np.array([[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]])
    b2 = np.array([3.0, 0.0, 6.0])
    p = HierarchicalProblem.build(2, [("sum", Rows(A1, [2.0], [2.0])), ("pt", Rows(A2, b2, b2))])
    ref = lexls_reference(p)
    # on x₀ + x₁ = 2: minimise (x₀−3)² + x₁² + (2x₀−6)² → x₀ = 2 + 1/6·…; solved in closed form
    t = np.linspace(-5, 5, 200_001)  # x₀ = t, x₁ = 2 − t
    best = np.sqrt(np.min((t - 3) ** 2 + (2 - t) ** 2 + (2 * t - 6) ** 2))
    assert ref.ok and ref.norms[0] == pytest.approx(0.0, abs=1e-12)
    assert ref.norms[1] == pytest.approx(best, rel=1e-8)


def test_a_tiny_entry_is_a_column_not_a_zero() -> None:
    """A −8e-19 entry at level 1 must not lock x₁ for level 2 (the ComTask case)."""
    A1 = np.array([[1.0, -8e-19]])
    A2 = np.array([[0.0, 1.0]])
    p = HierarchicalProblem.build(
        2, [("com", Rows(A1, [0.5], [0.5])), ("post", Rows(A2, [1.0], [1.0]))]
    )
    r = solve(p, method="hqp")
    assert r.ok and r.verification is not None
    np.testing.assert_allclose(r.x, [0.5, 1.0], atol=1e-8)


def test_an_unverifiable_answer_is_a_failure(monkeypatch: pytest.MonkeyPatch) -> None:
    """When the cheap check fails and the cascade cannot finish, the answer is a failure."""
    from taskstack.hlp.lexls_reference import LexReference

    monkeypatch.setattr(
        hqp_check,
        "lexls_reference",
        lambda p, start=None, deadline=None: LexReference(False, None, (), "stalled"),
    )
    monkeypatch.setattr(hqp_check, "kkt_holds", lambda el, x, levels: False)
    r = solve(hard_lexls_problem(3), method="hqp")
    assert not r.ok and r.x is None and "could not be verified" in r.message


def test_a_repair_past_the_calls_deadline_is_a_time_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    """The cascade stops at its deadline; a repair that did not finish is time_limit, no x."""
    import time

    from taskstack.hlp.lexls_reference import TIME_LIMIT_MESSAGE

    late = lexls_reference(hard_lexls_problem(3), deadline=time.perf_counter() - 1.0)
    assert not late.ok and late.message == TIME_LIMIT_MESSAGE
    real = hqp_check.lexls_reference
    monkeypatch.setattr(hqp_check, "kkt_holds", lambda el, x, levels: False)
    monkeypatch.setattr(
        hqp_check,
        "lexls_reference",
        lambda p, start=None, deadline=None: real(p, start, time.perf_counter() - 1),
    )
    r = solve(hard_lexls_problem(3), method="hqp")
    assert r.status.value == "time_limit" and r.x is None


def test_a_wrong_answer_is_corrected(monkeypatch: pytest.MonkeyPatch) -> None:
    """A backend answer worse at a level is replaced by the cascade's and marked CORRECTED."""
    from taskstack.hlp.methods import hqp
    from taskstack.hlp.methods.common import Outcome
    from taskstack.hlp.model import BackendStatus

    p = HierarchicalProblem.build(2, [("a", Rows(np.eye(2), [1.0, 2.0], [1.0, 2.0]))])
    monkeypatch.setattr(
        hqp.LexLeastSquares,
        "_solve_daqp",
        lambda self, el, t, d: Outcome(BackendStatus.OPTIMAL, np.zeros(2)),
    )
    r = solve(p, method="hqp")
    assert r.ok and r.verification == Verification.CORRECTED
    np.testing.assert_allclose(r.x, [1.0, 2.0], atol=1e-9)


def test_a_row_numerically_zero_at_its_level_binds_nothing() -> None:
    """A row of norm 1e-9 beside rows of 1e5 (hard seed 14's case) does not pin x for the level
    below: the reference reaches the point hqp finds (417.09, not 561.26, at level 2)."""
    p = hard_lexls_problem(14)
    ref = lexls_reference(p)
    r = solve(p, settings=SolverSettings("hqp", "none"))
    assert ref.ok and r.ok
    assert ref.norms[1] == pytest.approx(level_norms(p, r.x)[1], rel=1e-8)
    assert dominating_point(p, ref.x) is None


def test_the_judge_shows_a_wrong_answer_by_a_dominating_point() -> None:
    """x = 0 on ``x₀ = 1`` then ``x₁ = 2``: a descent point keeps nothing worse and improves."""
    p = HierarchicalProblem.build(
        2, [("a", Rows(np.array([[1.0, 0.0]]), [1.0], [1.0])),
            ("b", Rows(np.array([[0.0, 1.0]]), [2.0], [2.0]))]
    )  # fmt: skip
    y = dominating_point(p, np.zeros(2))
    assert y is not None and dominated_at(p, np.zeros(2), y) == 0
    assert judge(p, np.zeros(2)) == "wrong"
    assert judge(p, np.array([1.0, 2.0])) == "correct"


def test_an_equal_norm_with_another_residual_is_not_domination() -> None:
    """Level a (x₀ = 1 and x₀ = −1) is optimal only at x₀ = 0; moving x₀ by δ = 1e-5 keeps
    its norm to 5e-11 (second order) and gains δ at level b (x₀ = 1): not a dominating point."""
    a = Rows(np.array([[1.0, 0.0], [1.0, 0.0]]), [1.0, -1.0], [1.0, -1.0])
    b = Rows(np.array([[1.0, 0.0]]), [1.0], [1.0])
    p = HierarchicalProblem.build(2, [("a", a), ("b", b)])
    x, y = np.zeros(2), np.array([1e-5, 0.0])
    assert level_norms(p, y)[0] == pytest.approx(level_norms(p, x)[0], rel=1e-10)
    assert level_norms(p, y)[1] < level_norms(p, x)[1] - 5e-6
    assert dominated_at(p, x, y) is None
    assert judge(p, x, [y]) == "correct"
    assert dominated_at(p, y, x) is None  # nor the other way: y is worse only at second order
