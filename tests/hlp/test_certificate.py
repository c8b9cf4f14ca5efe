"""Certificates of lexicographic optimality: certify → verify, and what must fail."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from taskstack.hlp.certificate import (
    Certificate,
    CertificateError,
    LevelCertificate,
    certify,
    certify_result,
    verify,
    verify_result,
)
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.settings import RateBounds
from taskstack.hlp.solver import Solver, solve

from tests.hlp.strategies import hierarchies

EXACT = ["slp", "wlp-adaptive", "dt"]
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
families = st.builds(random_problem, st.integers(2, 6), seed=st.integers(0, 2**32 - 1))
problems = st.one_of(hierarchies, families)


def _solved(problem: HierarchicalProblem, method: str, reg: str) -> np.ndarray:
    """An optimal answer; a reported failure is another test's subject (test_methods_match_slp)."""
    r = solve(problem, method=method, regularization=reg)
    assume(r.ok)
    assert r.x is not None
    return r.x


def _roundtrip(cert: Certificate) -> Certificate:
    return Certificate.from_json(json.loads(json.dumps(cert.to_json())))


# --- known multipliers: HiGHS's sign conventions, converted to the certificate's --------------


def test_lower_side_and_upper_box_multipliers() -> None:
    """min t s.t. x + t ≥ 1, x ≤ 0: the row acts on its lower side (y = +1), the box on its
    upper side (z = −1); D = lb·y = 1 = v."""
    p = HierarchicalProblem.build(1, [("L1", Rows([[1.0]], [1.0], [np.inf]))], x_ub=[0.0])
    c = certify(p, np.array([0.0]))
    lc = c.levels[0]
    assert lc.rows[0].tolist() == [1.0] and lc.box.tolist() == [-1.0]
    assert lc.lower_bound == pytest.approx(1.0) and verify(p, [0.0], c).ok


def test_upper_side_and_lower_box_multipliers() -> None:
    p = HierarchicalProblem.build(1, [("L1", Rows([[2.0]], [-np.inf], [-1.0]))], x_lb=[0.0])
    c = certify(p, np.array([0.0]))
    lc = c.levels[0]
    # 2x − t ≤ −1 at x = 0: y = −1 (its cap), z = −A ᵀy = 2; D = −ub·1 + l·2 = 1 = v.
    assert lc.rows[0].tolist() == [-1.0] and lc.box.tolist() == [2.0]
    assert verify(p, [0.0], c).ok


def test_hard_row_and_keep_multipliers() -> None:
    """Hard x0 + x1 ≤ 1, L1: x0 = x1 = 1 (v = 1), L2: x0 = 2 (v = 1 at x = (1, 0)).

    Level 1: y_hard = −1 (upper side), y_L1 = (1, 1). Level 2 needs level 1 kept: the only
    way to balance y_L2 = +1 on x0 is through the hard row and level 1's rows, so π > 0.
    """
    hard = Rows([[1.0, 1.0]], [-np.inf], [1.0])
    levels = [("L1", Rows(np.eye(2), [1.0, 1.0], [1.0, 1.0])),
              ("L2", Rows([[1.0, 0.0]], [2.0], [2.0]))]  # fmt: skip
    p = HierarchicalProblem.build(2, levels, hard=hard)
    x = solve(p, method="slp").x
    assert x is not None
    np.testing.assert_allclose(x, [1.0, 0.0], atol=1e-9)
    c = certify(p, x)
    assert c.levels[0].hard.tolist() == [-1.0] and c.levels[0].rows[0].tolist() == [1.0, 1.0]
    assert c.levels[1].rows[1].tolist() == [1.0] and c.levels[1].keep[0] > 0.0
    rep = verify(p, x, c)
    assert rep.ok, rep.messages
    assert [lc.lower_bound for lc in rep.levels] == pytest.approx([1.0, 1.0], abs=1e-12)


# --- every optimal answer verifies ------------------------------------------------------------


@pytest.mark.parametrize("reg", ["none", "l1"])
@pytest.mark.parametrize("method", EXACT)
@PROPERTY
@given(problem=problems)
def test_every_optimal_answer_verifies(problem: HierarchicalProblem, method: str, reg: str) -> None:
    x = _solved(problem, method, reg)
    rep = verify(problem, x, _roundtrip(certify(problem, x, regularization=reg)))
    assert rep.ok, rep.messages
    assert len(rep.levels) == len(problem.levels) + (reg == "l1")


def test_rate_bounds_are_part_of_the_box() -> None:
    """The rate box stops x at 0.1: certified with it; without it that multiplier acts on
    a side that does not exist, so the same certificate fails."""
    p = HierarchicalProblem.build(1, [("L1", Rows([[1.0]], [1.0], [1.0]))])
    rb = RateBounds(np.zeros(1), np.array([-1.0]), np.array([1.0]), 0.1)
    r = solve(p, method="wlp-adaptive", rate_bounds=rb)
    assert r.x is not None and r.x[0] == pytest.approx(0.1)
    c = certify(p, r.x, rate_bounds=rb)
    assert verify(p, r.x, c, rate_bounds=rb).ok
    bad = verify(p, r.x, c)
    assert not bad.ok and "sign condition" in bad.messages[0] and "box[0]" in bad.messages[0]


# --- perturbed answers fail -------------------------------------------------------------------


def _reversed(problem: HierarchicalProblem) -> HierarchicalProblem:
    return HierarchicalProblem(problem.n, problem.levels[::-1], problem.hard, problem.x_lb,
                               problem.x_ub)  # fmt: skip


@pytest.mark.parametrize("method", EXACT)
@settings(PROPERTY, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(problem=problems, s=st.sampled_from([0.5, 1.0]))
def test_a_lexicographically_worse_x_fails(
    problem: HierarchicalProblem, method: str, s: float
) -> None:
    """x' on the segment to the reversed hierarchy's answer is hard-feasible; where it is
    worse at its first differing level k (earlier levels equal to within what the keep
    multipliers make negligible), x*'s certificate must not verify x'."""
    x = _solved(problem, method, "none")
    other = solve(_reversed(problem), method="slp")
    assume(other.ok)
    assert other.x is not None
    x2 = x + s * (other.x - x)
    c = certify(problem, x)
    dv = problem.violations(x2) - problem.violations(x)
    theta = 1e-6 * (1.0 + np.abs(problem.violations(x)))
    diff = np.flatnonzero(np.abs(dv) > theta)
    assume(diff.size > 0)
    k = int(diff[0])
    assume(float(c.levels[k].keep @ np.abs(dv[:k])) < 0.5 * theta[k])
    assert dv[k] > 0.0, "x* is not optimal: x' does better at its first differing level"
    rep = verify(problem, x2, c)
    assert not rep.ok
    failed = [i for i, lc in enumerate(rep.levels) if not lc.ok]
    assert failed and failed[0] <= k, rep.messages


@PROPERTY
@given(problem=problems, side=st.sampled_from(["box", "hard"]), data=st.data())
def test_an_x_off_the_hard_set_fails(problem: HierarchicalProblem, side: str, data) -> None:
    x = _solved(problem, "slp", "none")
    c = certify(problem, x)
    x2 = x.copy()
    if side == "box":
        i = data.draw(st.integers(0, problem.n - 1))
        x2[i] = problem.x_ub[i] + 1e-4 * max(1.0, abs(problem.x_ub[i]))
        word = "box"
    else:
        h = problem.hard
        rows = [r for r in range(h.m) if np.isfinite(h.ub[r]) and np.any(h.A[r])]
        assume(rows)
        r = data.draw(st.sampled_from(rows))
        a = h.A[r]
        x2 = x + (h.ub[r] - a @ x + 1e-4 * max(1.0, abs(h.ub[r]))) * a / (a @ a)
        word = "x violates"
    rep = verify(problem, x2, c)
    assert not rep.ok and any(word in m for m in rep.messages), rep.messages


# --- perturbed multipliers fail ---------------------------------------------------------------


def _replace(lc: LevelCertificate, **kw: object) -> LevelCertificate:
    fields = {f: getattr(lc, f) for f in LevelCertificate.__dataclass_fields__}
    return LevelCertificate(**{**fields, **kw})  # type: ignore[arg-type]


def _with_level(c: Certificate, k: int, lc: LevelCertificate) -> Certificate:
    return Certificate(c.n, c.regularization, (*c.levels[:k], lc, *c.levels[k + 1 :]))


@pytest.mark.parametrize("what", ["rows", "hard", "box", "keep"])
@PROPERTY
@given(problem=problems, data=st.data())
def test_a_perturbed_multiplier_fails(problem: HierarchicalProblem, what: str, data) -> None:
    x = _solved(problem, "wlp-adaptive", "l1")
    c = certify(problem, x, regularization="l1")
    k = data.draw(st.integers(0, len(c.levels) - 1), label="level")
    lc = c.levels[k]
    if what == "rows":
        blocks = [(i, j) for i, y in enumerate(lc.rows) for j in range(y.size)
                  if np.any(_level_rows(problem, i).A[j])]  # fmt: skip
        i, j = data.draw(st.sampled_from(blocks))
        y = lc.rows[i].copy()
        y[j] += 1e-2 * (1.0 + np.abs(y).max())
        lc2 = _replace(lc, rows=(*lc.rows[:i], y, *lc.rows[i + 1 :]))
    elif what == "hard":
        rows = [r for r in range(problem.hard.m) if np.any(problem.hard.A[r])]
        assume(rows)
        r = data.draw(st.sampled_from(rows))
        y = lc.hard.copy()
        y[r] += 1e-2 * (1.0 + np.abs(y).max(initial=0.0))
        lc2 = _replace(lc, hard=y)
    elif what == "box":
        i = data.draw(st.integers(0, problem.n - 1))
        z = lc.box.copy()
        z[i] += 1e-2 * (1.0 + np.abs(z).max())
        lc2 = _replace(lc, box=z)
    else:
        assume(lc.keep.size > 0)
        i = data.draw(st.integers(0, lc.keep.size - 1))
        pi = lc.keep.copy()
        cap = float(np.abs(lc.rows[i]).max(initial=0.0))
        pi[i] = cap - 1e-3 * (1.0 + cap)  # below the |y| it must cover, or negative
        lc2 = _replace(lc, keep=pi)
    rep = verify(problem, x, _with_level(c, k, lc2))
    assert not rep.ok
    assert not rep.levels[k].ok and rep.levels[k].name in rep.messages[0]
    assert all(lv.ok for i, lv in enumerate(rep.levels) if i != k)


def _level_rows(problem: HierarchicalProblem, i: int) -> Rows:
    if i < len(problem.levels):
        return problem.levels[i].rows
    return Rows(np.eye(problem.n), np.zeros(problem.n), np.zeros(problem.n))


def test_the_informational_numbers_are_not_trusted() -> None:
    """``value`` and ``lower_bound`` in the JSON are recomputed: editing them changes nothing."""
    p = random_problem(4, seed=3)
    x = solve(p, method="slp").x
    assert x is not None
    doc = certify(p, x).to_json()
    for lv in doc["levels"]:
        lv["value"], lv["lower_bound"] = -1.0, 1e9
    rep = verify(p, x, doc)
    assert rep.ok and rep.levels[1].lower_bound < 1e9


def test_a_wrong_heuristic_answer_is_caught() -> None:
    """Fixed-γ WLP with a tiny γ lets level 2 win; the certificate names level 1."""
    p = HierarchicalProblem.build(
        1, [("first", Rows([[1.0]], [1.0], [1.0])), ("second", Rows([[1.0]], [0.0], [0.0]))],
        x_lb=[-5.0], x_ub=[5.0],
    )  # fmt: skip
    r = Solver("wlp", gamma=1e-3).solve(p)
    assert r.x is not None and r.violations[0] > 0.5  # the heuristic went wrong
    rep = verify(p, r.x, certify(p, r.x))
    assert not rep.ok and not rep.levels[0].ok and "'first'" in rep.messages[0]
    assert rep.levels[0].lower_bound == pytest.approx(0.0, abs=1e-9)


# --- ℓ2 regularisation ------------------------------------------------------------------------


def test_l2_step_certified_and_a_worse_point_on_the_optimal_face_fails() -> None:
    """L1: x0 = 0.5 leaves x1 free; ℓ2 picks x1 = 0. x' = (0.5, 0.3) keeps L1 exact, so only
    the ℓ2 step can (and must) reject it."""
    p = HierarchicalProblem.build(2, [("L1", Rows([[1.0, 0.0]], [0.5], [0.5]))],
                                  x_lb=[-1.0, -1.0], x_ub=[1.0, 1.0])  # fmt: skip
    x = np.array([0.5, 0.0])
    c = certify(p, x, regularization="l2")
    rep = verify(p, x, _roundtrip(c))
    assert rep.ok, rep.messages
    assert rep.levels[-1].objective == "l2" and rep.levels[-1].value == pytest.approx(0.125)
    bad = verify(p, np.array([0.5, 0.3]), c)
    assert [lc.ok for lc in bad.levels] == [True, False]


def test_l2_needs_a_positive_semidefinite_q() -> None:
    p = HierarchicalProblem.build(1, [("L1", Rows([[1.0]], [0.0], [1.0]))], x_lb=[-1.0],
                                  x_ub=[1.0])  # fmt: skip
    Q = np.array([[-1.0]])
    c = certify(p, np.array([1.0]), regularization="l2", l2_Q=Q)
    rep = verify(p, np.array([1.0]), c, l2_Q=Q)
    assert not rep.ok and "positive semidefinite" in rep.messages[-1]


# --- the JSON and the result helpers ----------------------------------------------------------


def test_malformed_certificates_name_the_field() -> None:
    p = random_problem(3, seed=1)
    x = solve(p, method="slp").x
    assert x is not None
    doc = certify(p, x).to_json()
    bad = json.loads(json.dumps(doc))
    bad["levels"][1]["rows"][0][2] = None
    with pytest.raises(CertificateError, match=r"certificate\.levels\[1\]\.rows\[0\]\[2\]"):
        Certificate.from_json(bad)
    short = json.loads(json.dumps(doc))
    short["levels"][0]["box"] = short["levels"][0]["box"][:-1]
    with pytest.raises(CertificateError, match=r"certificate\.levels\[0\]\.box: 24 entries"):
        verify(p, x, short)
    with pytest.raises(CertificateError, match=r"certificate\.regularization"):
        verify(p, x, doc, regularization="l1")
    with pytest.raises(CertificateError, match=r"certificate\.levels: 1 entries"):
        verify(p, x, doc | {"levels": doc["levels"][:1]})


def test_verify_result_reads_the_result_json() -> None:
    p = random_problem(3, seed=2)
    r = solve(p, method="wlp-adaptive", regularization="l1")
    out = certify_result(p, r)
    assert out["certificate_error"] is None and out["status"] == "optimal"
    assert verify_result(p, json.loads(json.dumps(out))).ok
    assert verify_result(p, r, certificate=out["certificate"]).ok
    with pytest.raises(CertificateError, match=r"result\.certificate"):
        verify_result(p, r.to_json())
    infeasible = HierarchicalProblem.build(
        1, [("L1", Rows([[1.0]], [0.0], [0.0]))], hard=Rows([[1.0], [1.0]], [1.0, -np.inf],
                                                               [np.inf, 0.0]),
    )  # fmt: skip
    none = certify_result(infeasible, solve(infeasible))
    assert none["certificate"] is None and none["certificate_error"] is None
    rep = verify_result(infeasible, none)
    assert not rep.ok and "infeasible_hard" in rep.messages[0]
