"""hqp on both QP backends: DAQP's native hierarchy against exact cascades and ProxSuite.

References are computed here with orthonormal nullspace bases (numpy/scipy), independent of
either QP solver: on equality stacks the lexicographic least-squares point is
``x_k = x_{k-1} + Z_{k-1} y`` level by level, with the last level damped by ``δ xᵀQx`` when
regularised (HQP's Tikhonov step) and the minimum-norm point otherwise.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import null_space
from taskstack.hlp.backends.daqp import Hierarchy
from taskstack.hlp.backends.qp import QP_BACKENDS
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Tally
from taskstack.hlp.methods.hqp import LexLeastSquares, build_hierarchy
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows, row_violation
from taskstack.hlp.random_family import make_hierarchy, random_problem
from taskstack.tolerances import HQP_DAMPING


def exact_cascade(
    levels: list[tuple[np.ndarray, np.ndarray]], n: int, damping: float
) -> np.ndarray:
    """Lexicographic least squares of equality levels; ``damping`` δ on the last level."""
    x, Z = np.zeros(n), np.eye(n)
    for k, (A, b) in enumerate(levels):
        AZ = A @ Z
        if k == len(levels) - 1:
            M = np.vstack([AZ, np.sqrt(damping) * Z]) if damping else AZ
            r = np.concatenate([b - A @ x, -np.sqrt(damping) * x]) if damping else b - A @ x
            return x + Z @ np.linalg.lstsq(M, r, rcond=None)[0]  # min-norm y when undamped
        x = x + Z @ np.linalg.lstsq(AZ, b - A @ x, rcond=1e-12)[0]
        Z = Z @ null_space(AZ, rcond=1e-12)
    return x


def equality_stack(seed: int, *, scales: tuple[float, float] = (0.1, 10.0)):
    """Three equality levels (2, 3, 3 rows) on 6 variables; rows scaled by U(scales)."""
    rng = np.random.default_rng(seed)
    n = 6
    eqs = [(rng.standard_normal((m, n)) * rng.uniform(*scales, (m, 1)), rng.standard_normal(m))
           for m in (2, 3, 3)]  # fmt: skip
    levels = tuple(Level(f"L{k}", Rows(A, b, b)) for k, (A, b) in enumerate(eqs))
    return HierarchicalProblem(n, levels, Rows.empty(n)), eqs


def _x(backend: str, p: HierarchicalProblem, reg: str) -> np.ndarray:
    out = LexLeastSquares(backend).solve(ElasticLP(p, regularization=reg), Tally())
    assert out.status == BackendStatus.OPTIMAL and out.x is not None, out.message
    return out.x


@pytest.mark.parametrize("backend", QP_BACKENDS)
@pytest.mark.parametrize("seed", range(12))
def test_damped_hqp_equals_the_exact_damped_cascade(backend: str, seed: int) -> None:
    """Problem units: rows of one level differ in norm up to 100× (DAQP normalises rows)."""
    p, eqs = equality_stack(seed)
    np.testing.assert_allclose(_x(backend, p, "l2"), exact_cascade(eqs, p.n, HQP_DAMPING),
                               atol=1e-7)  # fmt: skip


@pytest.mark.parametrize("seed", range(12))
def test_undamped_daqp_hqp_is_the_minimum_norm_least_squares_point(seed: int) -> None:
    p, eqs = equality_stack(seed)
    np.testing.assert_allclose(_x("daqp", p, "none"), exact_cascade(eqs, p.n, 0.0), atol=1e-7)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_rows_far_shorter_than_their_level_get_residual_variables(backend: str) -> None:
    """Norms 1e-3…10 in one level: short rows take DAQP's residual-variable path."""
    for seed in range(6):
        p, eqs = equality_stack(100 + seed, scales=(1e-3, 10.0))
        np.testing.assert_allclose(_x(backend, p, "l2"), exact_cascade(eqs, p.n, HQP_DAMPING),
                                   atol=1e-7)  # fmt: skip


def _level_ls(p: HierarchicalProblem, x: np.ndarray) -> np.ndarray:
    """Each level's least-squares objective Σ_j v_j², last one with the damping term."""
    v = np.array([float(np.sum(row_violation(lv.rows, x) ** 2)) for lv in p.levels])
    v[-1] += HQP_DAMPING * float(x @ x)
    return v


def test_daqp_matches_the_proxsuite_cascade_on_mixed_stacks() -> None:
    """Equalities, one- and two-sided rows, hard rows, boxes (the strategies family).

    Compared level by level in priority order: DAQP no higher than ProxSuite + 1e-6
    (relative) at each level until the first one where it is lower (by > 1e-8): ProxSuite's
    residuals are accurate to ~1e-7, and a level ~1e-7 too high can buy the next ones ~1e-5
    (measured: where they differed, DAQP was the lower at the first difference; ProxSuite
    failed on 18 of 300 such stacks, DAQP on none).
    """
    daqp, prox = LexLeastSquares("daqp"), LexLeastSquares("proxsuite")
    compared = 0
    for seed in range(150):
        p = make_hierarchy(seed, n=2 + seed % 5, n_levels=1 + seed % 5, integer=bool(seed % 2))
        el = ElasticLP(p, regularization="l2")
        od = daqp.solve(el, Tally())
        assert od.status == BackendStatus.OPTIMAL, f"seed {seed}: {od.message}"
        op = prox.solve(el, Tally())
        if op.status != BackendStatus.OPTIMAL:
            continue
        a, b = _level_ls(p, od.x), _level_ls(p, op.x)
        for k in range(a.size):
            scale = 1.0 + abs(b[k])
            if a[k] < b[k] - 1e-8 * scale:
                break  # DAQP lexicographically better: the lower levels may differ
            assert a[k] <= b[k] + 1e-6 * scale, f"seed {seed}, level {k}: {a[k]!r} > {b[k]!r}"
        assert el.hard_violation_at(od.x) <= 1e-8
        compared += 1
    assert compared >= 120


@pytest.mark.parametrize("regularization", ["l2", "none"])
def test_daqp_hqp_never_fails_on_the_random_family(regularization: str) -> None:
    """The letter's family, 2–10 levels × 100 problems (nearly singular equalities)."""
    hqp = LexLeastSquares("daqp")
    failures = []
    for levels in range(2, 11):
        for seed in range(100):
            el = ElasticLP(random_problem(levels, seed=seed), regularization=regularization)
            out = hqp.solve(el, Tally())
            if out.status != BackendStatus.OPTIMAL:
                failures.append((levels, seed, out.message))
    assert not failures, failures[:5]


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_hard_level_only_gives_its_minimum_norm_point(backend: str) -> None:
    p = HierarchicalProblem.build(3, [], hard=Rows(np.array([[1.0, 1.0, 1.0]]), [3.0], [np.inf]))
    np.testing.assert_allclose(_x(backend, p, "l2"), [1.0, 1.0, 1.0], atol=1e-7)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_all_zero_rows_are_a_constant(backend: str) -> None:
    rows = Rows(np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([1.0, 1.0]), np.array([1.0, 1.0]))
    p = HierarchicalProblem.build(2, [Level("L", rows)])
    np.testing.assert_allclose(_x(backend, p, "l2"), [0.5, 0.5], atol=1e-5)  # δ-damped


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_a_spent_budget_is_a_status(backend: str) -> None:
    p, _ = equality_stack(0)
    out = LexLeastSquares(backend).solve(ElasticLP(p, regularization="l2"), Tally(),
                                         time_limit_s=0.0)  # fmt: skip
    assert out.status == BackendStatus.TIME_LIMIT and out.x is None


def test_unknown_backend() -> None:
    with pytest.raises(ValueError, match="unknown QP backend"):
        LexLeastSquares("osqp")


def _derived_sense(h: Hierarchy) -> tuple[np.ndarray, np.ndarray]:
    """DAQP's sense and break points as solve_hierarchy derives them from a bare hierarchy."""
    first = h.A.shape[1] + h.n_hard
    sense = (h.lower == h.upper).astype(np.intc) * 5
    sense[first:] = 0
    return sense, np.cumsum([first, *h.level_rows], dtype=np.intc)


@pytest.mark.parametrize("regularization", ["l2", "none"])
def test_the_kept_layout_writes_what_build_hierarchy_builds(regularization: str) -> None:
    """A kept solver over a changing stack (same rows, new numbers, one plan): every step's
    hierarchy, written into the kept layout, is build_hierarchy's to the bit — short rows
    (residual variables) and damping included — and the layout is reused."""
    rng = np.random.default_rng(3)
    base, _ = equality_stack(100, scales=(1e-3, 10.0))  # two short rows
    hqp = LexLeastSquares("daqp")
    el: ElasticLP | None = None
    layouts, shorts = set(), 0
    for k in range(8):
        levels = tuple(
            Level(lv.name, Rows(lv.rows.A * (1 + 1e-3 * k * rng.standard_normal(lv.rows.A.shape)),
                                lv.rows.lb + 1e-3 * k, lv.rows.ub + 1e-3 * k))
            for lv in base.levels
        )  # fmt: skip
        p = HierarchicalProblem(base.n, levels, base.hard)
        if el is None or not el.refresh(p):
            el = ElasticLP(p, regularization=regularization)
        damping = None if regularization == "none" else hqp._damping_rows(el)
        got, want = hqp._hierarchy(el, damping), build_hierarchy(el, damping)
        assert got is not None and want is not None
        np.testing.assert_array_equal(got.A, want.A)
        np.testing.assert_array_equal(got.lower, want.lower)
        np.testing.assert_array_equal(got.upper, want.upper)
        assert (got.n_hard, list(got.level_rows)) == (want.n_hard, list(want.level_rows))
        sense, bp = _derived_sense(want)
        np.testing.assert_array_equal(got.sense, sense)
        np.testing.assert_array_equal(got.break_points, bp)
        layouts.add(id(hqp._layout))
        shorts += got.n_hard  # no hard rows here: n_hard counts the residual variables
    assert len(layouts) == 1 and shorts > 0


@pytest.mark.parametrize("norm", [0.0, 1e-13])
def test_a_row_without_direction_takes_the_general_build(norm: float) -> None:
    p, _ = equality_stack(7)
    lv = p.levels[1]
    A = lv.rows.A.copy()
    A[0] *= norm / np.linalg.norm(A[0])  # below ZERO_ROW_NORM: a constant violation, left out
    levels = (p.levels[0], Level(lv.name, Rows(A, lv.rows.lb, lv.rows.ub)), p.levels[2])
    el = ElasticLP(HierarchicalProblem(p.n, levels, p.hard), regularization="l2")
    hqp = LexLeastSquares("daqp")
    got, want = (
        hqp._hierarchy(el, hqp._damping_rows(el)),
        build_hierarchy(el, hqp._damping_rows(el)),
    )
    assert got is not None and want is not None and got.sense is None  # not the kept layout
    np.testing.assert_array_equal(got.A, want.A)
