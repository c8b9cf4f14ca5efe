"""The basis proof of adaptive WLP's level checks (tasks/hlp/methods/basis_proof.py).

A proof replaces a check LP, so every proof is checked here against that LP, solved
independently (a fresh HiGHS model, the higher levels kept at their values), on the letter's
random family and on the robustness family (levels scaled by up to 10^±6), with and without ℓ1
regularisation. The counts show that every path runs: proofs, proofs with a violated level above
(a λ) and with several (the WLP's weights), and checks the basis could not prove (then the LP
runs).
"""

from __future__ import annotations

import functools
from collections import Counter

import numpy as np
import pytest
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods import adaptive
from taskstack.hlp.methods.basis_proof import _roomiest_lambda, basis_proves_level
from taskstack.hlp.methods.common import kept_bound, level_scales
from taskstack.hlp.methods.highs_basis import highs_basis_proves_levels
from taskstack.hlp.methods.wlp import level_weights
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import feasible_hierarchy, random_problem
from taskstack.hlp.solver import Solver
from taskstack.tolerances import ADAPT_IMPROVEMENT, ADAPT_IMPROVEMENT_REL


def check_lp_optimum(el: ElasticLP, i: int, v: np.ndarray) -> float:
    """Level ``i``'s check LP, solved from scratch."""
    lp = HighsLP()
    lp.load(el.rowwise(el.level_costs(i)))
    lp.set_row_bounds(el.sum_rows[:i], np.full(i, -np.inf), [kept_bound(x) for x in v[:i]])
    sol = lp.solve()
    assert sol.status.value == "optimal", sol.message
    return sol.objective


def margins_of(el: ElasticLP, v: np.ndarray) -> np.ndarray:
    return ADAPT_IMPROVEMENT * level_scales(el) + ADAPT_IMPROVEMENT_REL * np.abs(v)


@pytest.fixture
def proofs(monkeypatch: pytest.MonkeyPatch) -> Counter:
    """Every proof adaptive WLP takes, confirmed by its check LP (counts by kind)."""
    seen: Counter = Counter()

    def confirmed(el, basic, btran, z, i, v, margins, kept=None, weights=None):  # type: ignore[no-untyped-def]
        ok = basis_proves_level(el, basic, btran, z, i, v, margins, kept=kept, weights=weights)
        if ok:
            seen["proved from the kept basis" if kept is not None else "proved by HiGHS"] += 1
        v, margins = np.asarray(v), np.asarray(margins)  # (the solver passes plain floats)
        loud = bool((v[:i] > margins[:i]).any())
        seen["proved" if ok else "not proved"] += 1
        if ok:
            seen["proved with a violated level above"] += loud
            seen["proved with several violated levels above"] += int(
                (v[:i] > margins[:i]).sum() > 1
            )
            best = check_lp_optimum(el, i, v)
            assert best >= v[i] - margins[i], (i, v[i], best, margins[i])
        return ok

    monkeypatch.setattr(adaptive, "basis_proves_level", confirmed)
    # every level through basis_proves_level (its kernel, one level at a time), confirmed
    monkeypatch.setattr(adaptive, "kept_basis_proves_levels", lambda *args: None)
    monkeypatch.setattr(adaptive, "highs_basis_proves_levels",
                        functools.partial(highs_basis_proves_levels, batched=False))  # fmt: skip
    return seen


@pytest.mark.parametrize("regularization", ["none", "l1"])
def test_every_proof_is_confirmed_by_its_check_lp(proofs: Counter, regularization: str) -> None:
    problems = [random_problem(levels, seed=500 + s) for levels in (2, 4, 7) for s in range(12)]
    problems += [feasible_hierarchy(seed=900 + s) for s in range(40)]
    for p in problems:
        res = Solver("wlp-adaptive", regularization=regularization).solve(p)
        assert res.ok, res.message
    assert proofs["proved"] >= 30, proofs
    assert proofs["not proved"] >= 10, proofs
    assert proofs["proved with a violated level above"] >= 5, proofs
    assert proofs["proved with several violated levels above"] >= 3, proofs


def nudged(p: HierarchicalProblem, rng: np.random.Generator, size: float) -> HierarchicalProblem:
    """``p`` with its level rows' entries and bounds moved by ``size`` (same pattern): the
    next step of a slowly changing task stack."""

    def rows(r: Rows) -> Rows:
        A = r.A + size * rng.normal(size=r.A.shape) * (r.A != 0)
        shift = size * rng.normal(size=r.m)
        return Rows(A, r.lb + shift, r.ub + shift)

    levels = tuple(Level(lv.name, rows(lv.rows), lv.gamma) for lv in p.levels)
    return HierarchicalProblem(p.n, levels, p.hard, x_lb=p.x_lb, x_ub=p.x_ub)


@pytest.mark.parametrize("regularization", ["none", "l1"])
def test_proofs_from_the_kept_basis_are_confirmed(proofs: Counter, regularization: str) -> None:
    """A kept Solver on slowly changing problems: the kept-basis check answers the WLP, and
    the proof reads that check's statuses and LU; each proof confirmed by its check LP."""
    rng = np.random.default_rng(7)
    for s in range(24):
        base = random_problem(4, seed=700 + s)
        solver = Solver("wlp-adaptive", regularization=regularization)
        for k in range(6):
            res = solver.solve(nudged(base, rng, 1e-5 * k))
            assert res.ok, res.message
    assert proofs["proved from the kept basis"] >= 20, proofs


def two_levels(gamma: float) -> tuple[ElasticLP, HighsLP, np.ndarray, np.ndarray]:
    """x = 1 (level 1) against ten rows x = 0 (level 2), solved as a WLP with ``gamma``: with
    γ < 1 the weights let level 2 outweigh level 1 (a hierarchy failure)."""
    one = Rows(np.ones((1, 1)), np.ones(1), np.ones(1))
    ten = Rows(np.ones((10, 1)), np.zeros(10), np.zeros(10))
    p = HierarchicalProblem(1, (Level("one", one), Level("ten", ten)), Rows.empty(1),
                            x_lb=np.array([-5.0]), x_ub=np.array([5.0]))  # fmt: skip
    el = ElasticLP(p)
    lp = HighsLP()
    lp.load(el.rowwise(el.weighted_costs(level_weights(el, np.array([gamma, gamma])))))
    sol = lp.solve()
    assert sol.z is not None
    return el, lp, sol.z, el.level_values(sol.z)


def test_a_hierarchy_failure_is_not_proved() -> None:
    el, lp, z, v = two_levels(0.05)
    assert v[0] == pytest.approx(1.0)  # the WLP gave up level 1 for level 2
    basic = lp.basic_variables()
    assert basic is not None
    assert not basis_proves_level(el, basic, lp.btran, z, 0, v, margins_of(el, v))


def test_a_right_answer_is_proved_without_a_solve() -> None:
    el, lp, z, v = two_levels(10.0)
    assert v[0] == pytest.approx(0.0, abs=1e-12) and v[1] == pytest.approx(10.0)
    basic = lp.basic_variables()
    assert basic is not None
    assert basis_proves_level(el, basic, lp.btran, z, 1, v, margins_of(el, v))


def test_lambda_is_taken_where_it_has_room() -> None:
    """At the interval's ends some reduced cost is exactly 0 (rounding then fails the
    proof): the λ taken leaves every entry room when the interval has an interior."""
    a = np.array([-1.0, 4.0, 0.5])
    b = np.array([1.0, -1.0, 0.0])  # feasible λ: [1, 4]
    lam = _roomiest_lambda(a, b)
    assert lam is not None and 1.0 < lam < 4.0
    assert (a + lam * b).min() > 0.0
    assert _roomiest_lambda(np.array([-1.0]), np.array([0.0])) is None  # b = 0, a < 0
    assert _roomiest_lambda(np.array([-1.0, 0.5]), np.array([1.0, -1.0])) is None  # lo > hi
