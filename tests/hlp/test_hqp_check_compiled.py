"""hqp's level check compiled: explicit multipliers for the constraints active at x.

On the mink stacks with a limit active or the tool targets out of reach, a level's gradient
is balanced only by dependent active rows with signed multipliers: the numpy check then ran
scipy's bounded least squares (~100 µs a level). The compiled check finds such multipliers
itself; it may only ever verify what the numpy check verifies, and the answers it verifies on
the recorded mink states are the exact cascade's level by level.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize
from taskstack.hlp import kernels
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.lexls_reference import lexls_reference
from taskstack.hlp.methods import hqp_check
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.solver import Solver

DATA = Path(__file__).parent / "data" / "hqp_mink_active_check.npz"
ZERO_STEP = Path(__file__).parent / "data" / "hqp_mink_zero_multiplier.npz"


@pytest.fixture
def compiled_on() -> Iterator[None]:
    """The kernels on for the test, the switch restored after it."""
    before = kernels.enabled()
    kernels.set_enabled(True)
    kernels.want()
    yield
    kernels.set_enabled(before)


def _problem(data: Mapping[str, np.ndarray], pre: str = "") -> HierarchicalProblem:
    """The problem stored under ``pre`` (levels ``L0…``, hard rows, column bounds)."""
    names = data["names"].tolist()
    levels = tuple(
        Level(str(name), Rows(*(data[f"{pre}L{i}_{f}"] for f in ("A", "lb", "ub"))))
        for i, name in enumerate(names)
    )
    hard = Rows(*(data[f"{pre}hard_{f}"] for f in ("A", "lb", "ub")))
    n = hard.A.shape[1]
    return HierarchicalProblem(n, levels, hard, data[f"{pre}x_lb"], data[f"{pre}x_ub"])


def mink_states() -> list[HierarchicalProblem]:
    """Nine states of ``bench mink`` (six ``tracking``, three ``clearance``) on which the
    gradient test alone does not verify hqp's answer."""
    data = np.load(DATA)
    return [_problem(data, f"s{k}_") for k in range(int(data["count"]))]


def _numpy_verdict(el: ElasticLP, x: np.ndarray, monkeypatch: pytest.MonkeyPatch) -> bool:
    """``kkt_holds`` with the compiled part switched off."""
    with monkeypatch.context() as mp:
        mp.setattr(hqp_check, "_compiled_holds", lambda *args: False)
        return hqp_check.kkt_holds(el, x, hqp_check.judged_levels(el))


def test_the_mink_states_are_verified_without_the_bounded_least_squares(
    compiled_on: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On the recorded mink states hqp's answer is VERIFIED by the compiled check alone (no
    numpy active-set part, no scipy solve), and each judged level's norm is the exact
    cascade's."""
    states = mink_states()
    assert len(states) == 9

    def forbidden(*args: object, **kwargs: object) -> None:
        raise AssertionError("the numpy active-set check ran")

    for p in states:
        solver = Solver("hqp", regularization="l2")
        solver.solve(p)  # (a second call: the kernels' path, as in a loop)
        with monkeypatch.context() as mp:
            mp.setattr(hqp_check, "_active_stationary", forbidden)
            mp.setattr(scipy.optimize, "lsq_linear", forbidden)
            r = solver.solve(p)
        assert r.ok and r.verification == Verification.VERIFIED, r.message
        assert r.x is not None and r.solves == 1
        el = solver.compiled_lp
        assert el is not None
        folded = hqp_check.folded_problem(el)
        judged = hqp_check.judged_levels(el)
        best = lexls_reference(folded).norms
        got = hqp_check.level_norms(folded, r.x)
        assert hqp_check.first_mismatch(folded, r.x, got[:judged], best[:judged]) is None
        assert _numpy_verdict(el, r.x, monkeypatch)


def test_the_compiled_check_verifies_only_what_the_numpy_check_verifies(
    compiled_on: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """At hqp's answers and at points moved off them (mink states, the random family): a
    compiled True is always the numpy check's True, and both verdicts occur."""
    problems = [*mink_states(), *(random_problem(k, seed=k, n=12, m=8, rank=6)
                                  for k in (2, 3, 4, 6))]  # fmt: skip
    rng = np.random.default_rng(5)
    seen = set()
    for p in problems:
        for reg in ("none", "l2"):
            s = Solver("hqp", regularization=reg)
            r = s.solve(p)
            el = s.compiled_lp
            assert el is not None and r.x is not None
            rows = hqp_check.level_rows(el)
            if rows is None:
                continue
            m, starts = rows
            for shift in (0.0, 1e-12, 1e-9, 1e-6, 1e-2):
                x = np.ascontiguousarray(r.x + shift * rng.standard_normal(r.x.size))
                fast = hqp_check._compiled_holds(el, x, m, starts)
                if fast:
                    assert _numpy_verdict(el, x, monkeypatch)
                seen.add(fast)
    assert seen == {True, False}


def test_a_multiplier_of_the_wrong_sign_is_not_a_verdict(compiled_on: None) -> None:
    """One column in [0, 1], its level asking x = −1: at x = 0 the lower bound balances the
    gradient (λ ≤ 0) and the check verifies; at x = 1 only λ < 0 at the upper bound would,
    and it does not."""
    level = Level("target", Rows(np.array([[1.0]]), np.array([-1.0]), np.array([-1.0])))
    p = HierarchicalProblem(1, (level,), Rows.empty(1), np.array([0.0]), np.array([1.0]))
    el = ElasticLP(p, regularization="none", lp_values=False)
    m, starts = hqp_check.level_rows(el)  # type: ignore[misc]
    assert hqp_check._compiled_holds(el, np.array([0.0]), m, starts)
    assert not hqp_check._compiled_holds(el, np.array([1.0]), m, starts)
    assert not hqp_check.kkt_holds(el, np.array([1.0]), 1)


def test_a_signed_row_at_zero_with_a_zero_step_ends_the_search(compiled_on: None) -> None:
    """A mink-family stack (seven levels, 48 hard rows) where a signed multiplier and its
    least-squares value are both 0: the search drops the row instead of dividing 0 by 0 (the
    solve had ended in a ZeroDivisionError), and the answer is the exact cascade's."""
    p = _problem(np.load(ZERO_STEP))
    solver = Solver("hqp", regularization="none")
    for _ in range(2):  # (the second call as in a loop)
        r = solver.solve(p)
        assert r.ok and r.verification == Verification.VERIFIED, r.message
    el = solver.compiled_lp
    assert el is not None and r.x is not None
    folded = hqp_check.folded_problem(el)
    got = hqp_check.level_norms(folded, r.x)
    assert hqp_check.first_mismatch(folded, r.x, got, lexls_reference(folded).norms) is None
