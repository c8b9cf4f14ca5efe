"""QP certificates (hqp's lexicographic least squares, ℓ2 steps): certify → verify, what must fail.

Genuine answers are hqp's where an independent reference (``lexls_reference``, an SVD and
active-set route) reaches the same value at every level to 1e-9; the families are fresh seeds
of ``hard_lexls_problem`` (dependent rows, tiny entries, a level's rows repeated lower with
other targets, inequalities, levels scaled 10^±6) and ``make_hierarchy`` (integer ties).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator

import numpy as np
import pytest
from taskstack.hlp.certificate import (
    Certificate,
    CertificateError,
    LevelCertificate,
    certify,
    verify,
)
from taskstack.hlp.lexls_reference import lexls_reference, residuals
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.random_family import hard_lexls_problem, make_hierarchy
from taskstack.hlp.solver import solve

LS = "least_squares"
SEEDS = range(810_000, 810_300)  # never used to tune anything
AGREE = 1e-9  # hqp and the reference: the same value at every level, relatively


def values(problem: HierarchicalProblem, x: np.ndarray) -> np.ndarray:
    """½‖r_k(x)‖² per level."""
    return np.array([0.5 * float(r @ r) for r in (residuals(lv.rows, x) for lv in problem.levels)])


def family(seed: int) -> HierarchicalProblem:
    rng = np.random.default_rng(seed)
    if seed % 3:
        return hard_lexls_problem(seed, max_n=8)
    return make_hierarchy(seed, int(rng.integers(2, 7)), int(rng.integers(1, 6)),
                          integer=bool(seed % 2))  # fmt: skip


def genuine() -> Iterator[tuple[int, HierarchicalProblem, np.ndarray]]:
    """(seed, problem, x) where hqp and the reference agree at every level."""
    for seed in SEEDS:
        p = family(seed)
        r, ref = solve(p, method="hqp"), lexls_reference(p)
        if not (r.ok and ref.ok and ref.x is not None):
            continue
        a, b = values(p, r.x), values(p, ref.x)
        if np.all(np.abs(a - b) <= AGREE * (1.0 + np.maximum(a, b))):
            yield seed, p, r.x


@pytest.fixture(scope="module")
def answers() -> list[tuple[int, HierarchicalProblem, np.ndarray, Certificate]]:
    return [(s, p, x, certify(p, x, hierarchy=LS)) for s, p, x in genuine()]


def roundtrip(cert: Certificate) -> Certificate:
    return Certificate.from_json(json.loads(json.dumps(cert.to_json())))


# --- known multipliers -------------------------------------------------------------------------


def test_lower_side_of_a_row_and_upper_side_of_the_box() -> None:
    """min ½(x − 1)² with x ≤ 0: r = −1, so y = +1 (lower side), z = −1 (upper box side),
    D = lb·y − ½y² − u·z⁻ = 1 − ½ − 0 = ½ = the value."""
    p = HierarchicalProblem.build(1, [("L1", Rows([[1.0]], [1.0], [1.0]))], x_ub=[0.0])
    c = certify(p, [0.0], hierarchy=LS)
    lc = c.levels[0]
    assert lc.objective == "ls" and lc.rows[0].tolist() == [1.0] and lc.box.tolist() == [-1.0]
    rep = verify(p, [0.0], c)
    assert rep.ok and rep.levels[0].lower_bound == pytest.approx(0.5, abs=1e-15)


def test_upper_side_of_a_row_held_by_a_hard_row() -> None:
    """min ½(2x − ub)²⁺ with ub = −1, hard x ≥ 0: r = 1, y = −1 (upper side), the hard row's
    y_0 = 2 (lower side); D = −ub·1 − ½ + 0·2 = ½."""
    p = HierarchicalProblem.build(1, [("L1", Rows([[2.0]], [-np.inf], [-1.0]))],
                                  hard=Rows([[1.0]], [0.0], [np.inf]))  # fmt: skip
    c = certify(p, [0.0], hierarchy=LS)
    assert c.levels[0].rows[0].tolist() == [-1.0]
    assert c.levels[0].hard.tolist() == [2.0] and c.levels[0].box.tolist() == [0.0]
    assert verify(p, [0.0], c).levels[0].lower_bound == pytest.approx(0.5, abs=1e-15)


def test_a_kept_level_is_rows_at_its_residuals() -> None:
    """L1: x0 + x1 = 2 with hard x0 ≤ 0.5, x1 ≤ 0.5 leaves r = 1; L2: x0 = 1, kept at L1's
    residual (x0 + x1 ≥ 1) and the hard x0 ≤ 0.5, x0 = 0.5: y_L2 = 0.5 is balanced by the hard
    row alone (−0.5); D = 1·0.5 − ½·0.25 − 0.5·0.5 = 0.125 = ½·0.5²."""
    hard = Rows(np.eye(2), [-np.inf, -np.inf], [0.5, 0.5])
    levels = [("L1", Rows([[1.0, 1.0]], [2.0], [2.0])), ("L2", Rows([[1.0, 0.0]], [1.0], [1.0]))]
    p = HierarchicalProblem.build(2, levels, hard=hard)
    x = np.array([0.5, 0.5])
    c = certify(p, x, hierarchy=LS)
    rep = verify(p, x, roundtrip(c))
    assert rep.ok, rep.messages
    assert [lc.lower_bound for lc in rep.levels] == pytest.approx([0.5, 0.125], abs=1e-12)
    assert c.levels[1].rows[1].tolist() == [0.5] and c.levels[1].keep.size == 0
    assert not verify(p, [0.4, 0.5], c).ok  # below L2's optimum on L1's kept set


def test_the_damped_level_and_its_damping() -> None:
    """hqp with ℓ2 damps its last level by δ·½xᵀQx: certified with δ, refused without it."""
    p = HierarchicalProblem.build(2, [("L1", Rows([[1.0, 1.0]], [1.0], [1.0]))],
                                  x_lb=[-5.0, -5.0], x_ub=[5.0, 5.0])  # fmt: skip
    r = solve(p, method="hqp", regularization="l2")
    assert r.ok and r.x is not None
    c = certify(p, r.x, hierarchy=LS, regularization="l2")
    assert c.damping == pytest.approx(1e-6) and c.to_json()["hierarchy"] == LS
    assert verify(p, r.x, roundtrip(c)).ok
    assert not verify(p, r.x + np.array([0.3, -0.3]), c).ok  # same residual, larger ‖x‖
    with pytest.raises(CertificateError, match=r"certificate\.damping"):
        verify(p, r.x, Certificate(c.n, c.regularization, c.levels, LS, 0.0))
    with pytest.raises(CertificateError, match=r"certificate\.hierarchy"):
        verify(p, r.x, c, hierarchy="l1")


def test_no_relaxable_row_certifies_the_l2_step() -> None:
    """With nothing to damp, hqp + ℓ2 is min ½‖x‖² over the hard level: one ℓ2 step."""
    p = HierarchicalProblem.build(2, [], hard=Rows([[1.0, 1.0]], [1.0], [np.inf]))
    r = solve(p, method="hqp", regularization="l2")
    assert r.ok and r.x is not None
    c = certify(p, r.x, hierarchy=LS, regularization="l2")
    assert [lc.objective for lc in c.levels] == ["l2"]
    rep = verify(p, r.x, c)
    assert rep.ok and rep.levels[0].value == pytest.approx(0.25, rel=1e-9)
    assert not verify(p, np.array([1.0, 0.0]), c).ok


# --- families ----------------------------------------------------------------------------------


def test_genuine_answers_verify_and_round_trip(answers) -> None:
    """Every answer two independent routes agree on verifies, through JSON, level by level."""
    assert len(answers) >= 250
    for seed, p, x, cert in answers:
        again = roundtrip(cert)
        assert again.to_json() == cert.to_json()
        rep = verify(p, x, again)
        assert rep.ok, (seed, rep.messages)
        assert len(rep.levels) == len(p.levels)


def unit(E: np.ndarray) -> np.ndarray:
    """Rows scaled to norm 1 (a row of norm 1e-14 is a direction all the same)."""
    nr = np.linalg.norm(E, axis=1)
    return E[nr > 0] / nr[nr > 0, None]


def face_direction(p: HierarchicalProblem, x: np.ndarray, k: int, rng) -> np.ndarray | None:
    """A direction that keeps the hard rows, the active box and every row of levels < k, and
    moves level k (None if there is none)."""
    n = p.n
    active = (np.abs(x - p.x_lb) <= 1e-7) | (np.abs(x - p.x_ub) <= 1e-7)
    E = unit(np.vstack([p.hard.A, np.eye(n)[active], *[lv.rows.A for lv in p.levels[:k]]]))
    if E.shape[0]:
        _, s, Vt = np.linalg.svd(E)
        N = Vt[int(np.count_nonzero(s > 1e-9 * s[0])) :].T
    else:
        N = np.eye(n)
    if not N.shape[1]:
        return None
    d = N @ rng.standard_normal(N.shape[1])
    d[np.abs(d) < 1e-12 * np.abs(d).max()] = 0.0  # rounding on the active box: no move there
    A = p.levels[k].rows.A
    if np.linalg.norm(A @ d) <= 1e-6 * np.linalg.norm(A) * np.linalg.norm(d):
        return None
    return d / np.linalg.norm(d)


def step_room(p: HierarchicalProblem, x: np.ndarray, d: np.ndarray) -> np.ndarray:
    """How far x may move along d per variable before leaving the box (≥ 0)."""
    with np.errstate(divide="ignore"):
        room = np.where(d > 0, p.x_ub - x, np.where(d < 0, x - p.x_lb, np.inf)) / np.abs(d)
    return np.maximum(room, 0.0)


def test_a_worse_x_fails_at_its_level_and_the_bound_holds(answers) -> None:
    """x' on level k's face (levels < k, hard rows, active box unchanged) is worse at k: the
    certificate proves D_k ≤ f_k(x') and rejects x', naming level k (earlier levels pass)."""
    rng = np.random.default_rng(5)
    done = Counter()
    for seed, p, x, cert in answers:
        for k in rng.permutation(len(p.levels)):
            d = face_direction(p, x, int(k), rng)
            if d is None:
                continue
            room = step_room(p, x, d)
            t = min(0.5 * float(room.min()), 1.0)
            f0 = values(p, x)[k]
            x2 = x + t * d
            dv = values(p, x2)[k] - f0
            if not dv > 1e-6 * (1.0 + f0):
                continue
            rep = verify(p, x2, cert)
            assert rep.levels[k].lower_bound <= values(p, x2)[k] + 1e-9 * (1 + f0), seed
            assert not rep.ok and not rep.levels[k].ok, seed
            assert all(lc.ok for lc in rep.levels[:k]), (seed, rep.messages)
            assert p.levels[k].name in " ".join(rep.messages)
            done["worse"] += 1
            break
    assert done["worse"] >= 200, done


def test_an_x_off_the_hard_set_fails(answers) -> None:
    """A box side or a hard row exceeded by 1e-4 (relative) is named."""
    rng = np.random.default_rng(6)
    count = 0
    for seed, p, x, cert in answers:
        x2 = x.copy()
        h = p.hard
        rows = [r for r in range(h.m) if np.isfinite(h.ub[r]) and np.any(h.A[r])]
        if rows and rng.random() < 0.5:
            r = int(rng.choice(rows))
            a = h.A[r]
            x2 = x + (h.ub[r] - a @ x + 1e-4 * max(1.0, abs(h.ub[r]))) * a / (a @ a)
        else:
            i = int(rng.integers(p.n))
            x2[i] = p.x_ub[i] + 1e-4 * max(1.0, abs(p.x_ub[i]))
        rep = verify(p, x2, cert)
        assert not rep.ok and any("x violates" in m for m in rep.messages), seed
        count += 1
    assert count >= 200


def _replace(lc: LevelCertificate, **kw: object) -> LevelCertificate:
    fields = {f: getattr(lc, f) for f in LevelCertificate.__dataclass_fields__}
    return LevelCertificate(**{**fields, **kw})  # type: ignore[arg-type]


def perturbed(lc: LevelCertificate, p: HierarchicalProblem, k: int, how: str, rng
              ) -> LevelCertificate | None:  # fmt: skip
    """``lc`` with one kind of damage, or None when the level has nothing to damage (its
    multipliers below 1e-3: a level met to rounding, whose bound ~0 any damage keeps). One
    entry is damaged only on a row of norm ≥ 1e-3 of the level's largest (a 1e-14 row's
    multiplier moves stationarity by 1e-14 of it)."""
    top = max(float(np.abs(y).max(initial=0.0)) for y in lc.rows)
    norms = [np.linalg.norm(p.levels[i].rows.A, axis=1) for i in range(len(lc.rows))]
    blocks = [(i, j) for i, y in enumerate(lc.rows) for j in range(y.size)
              if abs(y[j]) >= 1e-2 * top and norms[i][j] >= 1e-3 * norms[i].max()]  # fmt: skip
    if top < 1e-3:
        return None
    rows = [y.copy() for y in lc.rows]
    if how != "scale" and not blocks:
        return None
    if how == "flip":
        i, j = blocks[int(rng.integers(len(blocks)))]
        rows[i][j] = -rows[i][j]
    elif how == "scale":
        # The QP bound D(s·y) moves only to second order in s − 1 (D is concave, stationary at
        # the optimum): a scale of 0.99 may stay within the gap tolerance and still be a proof.
        # So the factors are far from 1 and the level's own multipliers large enough to show it.
        if float(np.dot(lc.rows[k], lc.rows[k])) < 1e-6:
            return None
        s = float(rng.choice([2.0, 0.5]))
        return _replace(lc, rows=tuple(s * y for y in rows), hard=s * lc.hard, box=s * lc.box)
    else:
        i, j = blocks[int(rng.integers(len(blocks)))]
        rows[i][j] += 1e-3 * (1.0 + np.abs(rows[i]).max()) * rng.choice([-1.0, 1.0])
    return _replace(lc, rows=tuple(rows))


@pytest.mark.parametrize("how", ["flip", "scale", "noise"])
def test_perturbed_multipliers_fail(answers, how: str) -> None:
    """A sign flipped, the level scaled, or noise on one multiplier: that level fails, alone."""
    rng = np.random.default_rng(7)
    count = 0
    for seed, p, x, cert in answers:
        for k in range(len(cert.levels)):
            lc = perturbed(cert.levels[k], p, k, how, rng)
            if lc is None:
                continue
            bad = Certificate(cert.n, cert.regularization,
                              (*cert.levels[:k], lc, *cert.levels[k + 1 :]), cert.hierarchy,
                              cert.damping)  # fmt: skip
            rep = verify(p, x, bad)
            assert not rep.ok and not rep.levels[k].ok, (seed, k)
            assert all(lv.ok for i, lv in enumerate(rep.levels) if i != k), seed
            assert rep.levels[k].name in rep.messages[0]
            count += 1
    assert count >= 200


# --- ℓ2 steps of the LP methods ----------------------------------------------------------------


def optimal_face_direction(p: HierarchicalProblem, x: np.ndarray, rng) -> np.ndarray | None:
    """A direction keeping every row (hard and relaxable) and the active box, or None."""
    active = (np.abs(x - p.x_lb) <= 1e-7) | (np.abs(x - p.x_ub) <= 1e-7)
    E = unit(np.vstack([p.hard.A, np.eye(p.n)[active], *[lv.rows.A for lv in p.levels]]))
    _, sv, Vt = np.linalg.svd(E)
    N = Vt[int(np.count_nonzero(sv > 1e-9 * sv[0])) :].T
    if not N.shape[1]:
        return None
    d = N @ rng.standard_normal(N.shape[1])
    d[np.abs(d) < 1e-12 * np.abs(d).max()] = 0.0
    return d / np.linalg.norm(d)


@pytest.mark.parametrize("method", ["slp", "wlp-adaptive"])
def test_l2_steps_verify_and_their_wolfe_bound_holds_on_the_face(method: str) -> None:
    """The ℓ2 step's bound −½x*ᵀQx* + D is ≤ ½x'ᵀQx' for x' on the optimal face (every row,
    hard row and active box side unchanged); a strictly larger ½x'ᵀQx' fails that step."""
    rng = np.random.default_rng(8)
    tally = Counter()
    for seed in range(820_000, 820_060):
        p = make_hierarchy(seed, int(rng.integers(3, 9)), int(rng.integers(1, 3)),
                           integer=bool(seed % 2))  # fmt: skip
        r = solve(p, method=method, regularization="l2")
        if not r.ok:
            continue
        c = certify(p, r.x, regularization="l2")
        rep = verify(p, r.x, roundtrip(c))
        assert rep.ok, (seed, rep.messages)
        tally["genuine"] += 1
        d = optimal_face_direction(p, r.x, rng)
        if d is None:
            continue
        room = step_room(p, r.x, d)
        x2 = r.x + min(0.5 * float(room.min()), 1.0) * d
        bad = verify(p, x2, c)
        assert bad.levels[-1].lower_bound <= 0.5 * float(x2 @ x2) + 1e-12
        assert [lc.ok for lc in bad.levels] == [True] * len(p.levels) + [False], seed
        tally["worse"] += 1
    assert tally["genuine"] >= 50 and tally["worse"] >= 5, tally
