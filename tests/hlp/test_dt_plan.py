"""The compiled duality-trick LP: the same LP as the former per-call build, refreshed per call.

The reference below is the former ``tasks/hlp/methods/dt.py`` build (scipy.sparse, rebuilt on
every call), copied unchanged apart from names. The compiled plan must give the very same LP
(matrix, bounds, costs) when it leaves no bound out, and answers that match it and SLP level
by level. Failure counts were measured when the tests were written (see each test).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.sparse as sp
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.proxsuite import ProxQP
from taskstack.hlp.compare import level_mismatch, level_scales
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Outcome, Tally, failed
from taskstack.hlp.methods.dt import (
    REFUSED,
    DTPlan,
    DualityTrickLP,
    box_classes,
    folded_size,
    problem_folded_size,
    row_classes,
)
from taskstack.hlp.methods.slp import l2_step
from taskstack.hlp.model import BackendStatus, LinearModel, RowwiseLP
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import feasible_hierarchy, random_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.solver import Solver, solve
from taskstack.tolerances import DT_BOX_RELAX, DT_MAX_NNZ, DT_MAX_ROWS

from tests.hlp.strategies import make_hierarchy

# --- the reference: the former per-call build (scipy.sparse) --------------------------------


@dataclass
class GeneralLP:
    """``min cᵀz  s.t.  E z = e,  G z ≥ h,  z[P] ≥ 0``."""

    c: np.ndarray
    E: sp.csr_matrix
    e: np.ndarray
    G: sp.csr_matrix
    h: np.ndarray
    nonneg: np.ndarray  # bool per column

    @property
    def ncol(self) -> int:
        return self.c.size

    def to_model(self) -> LinearModel:
        A = sp.vstack([self.E, self.G], format="csr")
        inf = np.full(self.h.size, np.inf)
        col_lb = np.where(self.nonneg, 0.0, -np.inf)
        return LinearModel(
            self.c, A, np.concatenate([self.e, self.h]), np.concatenate([self.e, inf]),
            col_lb, np.full(self.ncol, np.inf),
        )  # fmt: skip


def _rows_to_general(A: np.ndarray, lb: np.ndarray, ub: np.ndarray):  # type: ignore[no-untyped-def]
    eq = lb == ub
    lo = ~eq & np.isfinite(lb)
    hi = ~eq & np.isfinite(ub)
    G = np.vstack([A[lo], -A[hi]])
    h = np.concatenate([lb[lo], -ub[hi]])
    return A[eq], lb[eq], G, h


def _level_rows(el: ElasticLP, k: int) -> np.ndarray:
    rows = el.blocks[k].rows
    return np.arange(rows.start, rows.stop)


def ref_first_level(el: ElasticLP, k: int) -> GeneralLP:
    n = el.n
    M, rlb, rub = el.model.A, el.model.row_lb, el.model.row_ub
    b = el.blocks[k]
    cols = np.concatenate([np.arange(n), b.slack_cols])
    rows = _level_rows(el, k)
    A = np.vstack([M[: el.n_hard_rows][:, cols], M[rows][:, cols]])
    lb = np.concatenate([rlb[: el.n_hard_rows], rlb[rows]])
    ub = np.concatenate([rub[: el.n_hard_rows], rub[rows]])
    E, e, G, h = _rows_to_general(A, lb, ub)
    ncol = cols.size
    eye = np.eye(ncol)[:n]
    fixed = el.x_lb == el.x_ub
    lo = ~fixed & np.isfinite(el.x_lb)
    hi = ~fixed & np.isfinite(el.x_ub)
    E = np.vstack([E, eye[fixed]])
    e = np.concatenate([e, el.x_lb[fixed]])
    G = np.vstack([G, eye[lo], -eye[hi]])
    h = np.concatenate([h, el.x_lb[lo], -el.x_ub[hi]])
    c = np.concatenate([np.zeros(n), b.slack_cost])
    nonneg = np.concatenate([np.zeros(n, bool), np.ones(b.slack_cols.size, bool)])
    return GeneralLP(c, sp.csr_matrix(E), e, sp.csr_matrix(G), h, nonneg)


def ref_fold(lp: GeneralLP, el: ElasticLP, k: int) -> GeneralLP:
    nz, ne, ng = lp.ncol, lp.e.size, lp.h.size
    n = el.n
    b = el.blocks[k]
    rows = _level_rows(el, k)
    A_k = el.model.A[rows][:, :n]
    S = el.model.A[rows][:, b.slack_cols]
    lb_k, ub_k = el.model.row_lb[rows], el.model.row_ub[rows]
    ns, s_cost = b.slack_cols.size, b.slack_cost
    Ak_full = sp.hstack([sp.csr_matrix(A_k), sp.csr_matrix((A_k.shape[0], nz - n)),
                         sp.csr_matrix(S), sp.csr_matrix((A_k.shape[0], ne + ng))])  # fmt: skip
    Ek, ek, Gk, hk = _rows_to_general(Ak_full.toarray(), lb_k, ub_k)
    zeros = lambda r, c: sp.csr_matrix((r, c))  # noqa: E731
    E_old = sp.hstack([lp.E, zeros(ne, ns + ne + ng)])
    G_old = sp.hstack([lp.G, zeros(ng, ns + ne + ng)])
    D = sp.hstack([zeros(nz, nz + ns), lp.E.T, lp.G.T], format="csr")
    free = ~lp.nonneg
    E_dual, e_dual = D[np.flatnonzero(free)], lp.c[free]
    G_dual, h_dual = -D[np.flatnonzero(lp.nonneg)], -lp.c[lp.nonneg]
    gap = sp.csr_matrix(np.concatenate([-lp.c, np.zeros(ns), lp.e, lp.h])[None, :])
    E = sp.vstack([E_old, sp.csr_matrix(Ek), E_dual], format="csr")
    e = np.concatenate([lp.e, ek, e_dual])
    G = sp.vstack([G_old, sp.csr_matrix(Gk), G_dual, gap], format="csr")
    h = np.concatenate([lp.h, hk, h_dual, [0.0]])
    c = np.concatenate([np.zeros(nz), s_cost, np.zeros(ne + ng)])
    nonneg = np.concatenate([lp.nonneg, np.ones(ns, bool), np.zeros(ne, bool), np.ones(ng, bool)])
    return GeneralLP(c, E, e, G, h, nonneg)


def ref_build_dt(el: ElasticLP) -> GeneralLP | None:
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    if not active:
        return None
    lp = ref_first_level(el, active[0])
    for k in active[1:]:
        lp = ref_fold(lp, el, k)
    return lp


class LegacyDualityTrickLP:
    """The former DT method: the folded LP rebuilt with scipy.sparse on every call."""

    def __init__(self) -> None:
        self._lp = HighsLP()
        self._qp = ProxQP()

    def solve(self, el: ElasticLP, tally: Tally) -> Outcome:
        lp = ref_build_dt(el)
        if lp is None:
            if el.Q is not None:
                return l2_step(el, np.full(el.p, np.inf), self._qp, tally)
            self._lp.load(el.rowwise(np.zeros(el.shape[1])))
            sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "DT")
            return Outcome(sol.status, sol.z[: el.n].copy())  # type: ignore[index]
        model = lp.to_model()
        tally.lp_size = (*model.A.shape, int(model.A.nnz))
        self._lp.load(model)
        sol = tally.add(self._lp.solve(time_limit_s=tally.remaining()))
        if sol.status == BackendStatus.OPTIMAL and el.Q is not None:
            return l2_step(el, el.level_values_at(sol.z[: el.n]), self._qp, tally)  # type: ignore[index]
        if sol.status != BackendStatus.OPTIMAL:
            return failed(sol, "DT")
        return Outcome(BackendStatus.OPTIMAL, sol.z[: el.n].copy())  # type: ignore[index]


def legacy_solver(regularization: str = "none") -> Solver:
    s = Solver("dt", regularization=regularization)
    s._impl = LegacyDualityTrickLP()  # type: ignore[assignment]
    return s


def dt_solver(regularization: str = "none", **kwargs: object) -> Solver:
    s = Solver("dt", regularization=regularization)
    s._impl = DualityTrickLP(**kwargs)  # type: ignore[arg-type]
    return s


# --- helpers ---------------------------------------------------------------------------------


def dense(lp: RowwiseLP) -> np.ndarray:
    nrow, ncol = lp.shape
    M = np.zeros((nrow, ncol))
    starts = np.append(lp.starts, lp.values.size)
    rows = np.repeat(np.arange(nrow), np.diff(starts))
    M[rows, lp.index] = lp.values
    return M


def plan_of(el: ElasticLP, relax: bool, scale_costs: bool = False) -> tuple[DTPlan, tuple]:
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    args = (el, active, row_classes(el), box_classes(el, relax))
    return DTPlan(*args, scale_costs=scale_costs), args


def assert_same_lp(got: RowwiseLP, ref: LinearModel) -> None:
    """Entry for entry (the plan keeps explicit zeros, so only the dense forms compare)."""
    np.testing.assert_array_equal(dense(got), ref.A.toarray())
    for a, b in ((got.row_lb, ref.row_lb), (got.row_ub, ref.row_ub), (got.c, ref.c),
                 (got.col_lb, ref.col_lb), (got.col_ub, ref.col_ub)):  # fmt: skip
        np.testing.assert_array_equal(a, b)


def sample_problems() -> list[tuple[HierarchicalProblem, str]]:
    out = []
    for seed in range(40):
        p = make_hierarchy(seed, n=2 + seed % 5, n_levels=1 + seed % 5, integer=bool(seed % 2))
        out.append((p, ("none", "l1")[seed % 2]))
    for seed in range(10):
        out.append((random_problem(2 + seed % 4, seed=seed, n=12, m=12, rank=8), "none"))
    return out


def unboxed(p: HierarchicalProblem) -> HierarchicalProblem:
    """``p`` without the x bounds of magnitude ≥ DT_BOX_RELAX (what a relaxed plan leaves out)."""
    lo = np.where(np.abs(p.x_lb) >= DT_BOX_RELAX, -np.inf, p.x_lb)
    hi = np.where(np.abs(p.x_ub) >= DT_BOX_RELAX, np.inf, p.x_ub)
    return HierarchicalProblem(p.n, p.levels, p.hard, lo, hi)


def one_row_levels(levels: int, n: int = 7, seed: int = 0) -> HierarchicalProblem:
    rng = np.random.default_rng(seed)
    lv = [Level(f"L{k}", Rows(rng.standard_normal((1, n)), [-np.inf], [rng.standard_normal()]))
          for k in range(levels)]  # fmt: skip
    empty = Rows(np.zeros((0, n)), np.zeros(0), np.zeros(0))
    return HierarchicalProblem(n, tuple(lv), empty, np.full(n, -1.0), np.full(n, 1.0))


# --- the compiled LP is the former LP --------------------------------------------------------


def test_plan_is_the_reference_lp_entry_for_entry() -> None:
    for p, reg in sample_problems():
        el = ElasticLP(p, regularization=reg)
        ref = ref_build_dt(el)
        assert ref is not None
        plan, args = plan_of(el, relax=False)
        assert_same_lp(plan.gather(el), ref.to_model())
        assert folded_size(*args) == (plan.shape[0], plan.shape[1], plan.nnz)


def test_scaled_costs_are_the_reference_lp_with_each_levels_costs_over_their_largest() -> None:
    for p, reg in sample_problems()[:20]:
        el = ElasticLP(p, regularization=reg)
        got = plan_of(el, relax=False, scale_costs=True)[0].gather(el)
        for b in el.blocks:  # the reference reads these views: scale them in place
            b.slack_cost /= b.slack_cost.max(initial=0.0) or 1.0
        ref = ref_build_dt(el)
        assert ref is not None
        assert_same_lp(got, ref.to_model())


def test_relaxed_plan_is_the_reference_lp_without_the_big_bounds() -> None:
    for seed in range(6):
        p = random_problem(2 + seed % 4, seed=seed, n=12, m=12, rank=8)  # box ±1e6
        el = ElasticLP(p)
        plan, args = plan_of(el, relax=True)
        ref = ref_build_dt(ElasticLP(unboxed(p)))
        assert ref is not None
        assert_same_lp(plan.gather(el), ref.to_model())
        assert folded_size(*args) == (plan.shape[0], plan.shape[1], plan.nnz)
        assert plan.left_out_lo.all() and plan.left_out_hi.all()


def test_folded_size_is_exact_with_zero_rows_and_fixed_bounds() -> None:
    rng = np.random.default_rng(3)
    A = rng.standard_normal((3, 4))
    A[1] = 0.0  # an all-zero row: free this step
    L1 = Rows(A, np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0]))
    L2 = Rows(rng.standard_normal((2, 4)), np.array([-np.inf, 1.0]), np.array([0.5, np.inf]))
    levels = (Level("L1", L1), Level("L2", L2))
    hard = Rows(rng.standard_normal((2, 4)), np.array([-1.0, -np.inf]), np.array([1.0, 2.0]))
    p = HierarchicalProblem(4, levels, hard, np.array([-1.0, 0.3, -np.inf, -2.0]),
                            np.array([1.0, 0.3, 1.0, np.inf]))  # fmt: skip
    for reg in ("none", "l1"):
        el = ElasticLP(p, regularization=reg)
        plan, args = plan_of(el, relax=False)
        assert folded_size(*args) == (plan.shape[0], plan.shape[1], plan.nnz)
        ref = ref_build_dt(el)
        assert ref is not None
        assert_same_lp(plan.gather(el), ref.to_model())


# --- answers: the reference's, SLP's ---------------------------------------------------------


# The folded LP's numerical failures on the DT family (fallback off), by level count: none at 2,
# 3 and 4 levels on the machines measured; at 7, none on the one of 2026-12-15 and one (seed 9,
# "Primal infeasible or unbounded") on an AMD EPYC (AVX2) on 2026-12-23 — the family's nearly
# dependent rows meet each machine's rounding (module docstring of taskstack.hlp.methods.dt).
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
    for p, reg in sample_problems():
        slp = solve(p, method="slp", regularization=reg)
        new = dt_solver(reg, fallback=False).solve(p)
        old = legacy_solver(reg).solve(p)
        assert new.ok and old.ok and slp.ok, (new.message, old.message)
        assert level_mismatch(new.violations, slp.violations) is None
        assert level_mismatch(new.violations, old.violations) is None
        assert new.hard_violation <= 1e-7


def drifting(steps: int, seed: int = 0) -> list[HierarchicalProblem]:
    """A slowly changing 4-level problem, as a control loop sees it (box ±2: kept)."""
    base = make_hierarchy(seed + 11, n=6, n_levels=4, integer=False)
    rng = np.random.default_rng(seed)
    dA = [0.05 * rng.standard_normal(lv.rows.A.shape) for lv in base.levels]
    out = []
    for t in range(steps):
        s = np.sin(0.1 * t)
        levels = tuple(
            Level(lv.name, Rows(lv.rows.A + s * d, lv.rows.lb + 0.05 * s, lv.rows.ub + 0.05 * s))
            for lv, d in zip(base.levels, dA, strict=True)
        )
        out.append(HierarchicalProblem(base.n, levels, base.hard, base.x_lb, base.x_ub))
    return out


def test_refreshed_sequence_matches_the_reference_with_one_compilation() -> None:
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
    impl = hot._impl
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
    impl = hot._impl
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
    impl = s._impl
    assert isinstance(impl, DualityTrickLP) and impl.plan_builds == 2
    s.solve(p)  # the bound is kept from now on: no third plan
    assert impl.plan_builds == 2


# --- the size limit --------------------------------------------------------------------------


def test_too_large_a_fold_is_refused_before_it_is_built() -> None:
    p = one_row_levels(14)  # + ℓ1: 15 LP levels, ~0.8 M non-zeros
    el = ElasticLP(p, regularization="l1")
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    size = folded_size(el, active, row_classes(el), box_classes(el, True))
    assert size.nnz > DT_MAX_NNZ or size.rows > DT_MAX_ROWS
    assert size.over_limit and problem_folded_size(p, regularization="l1") == size
    small = problem_folded_size(one_row_levels(5), regularization="l1")
    assert small is not None and not small.over_limit
    s = Solver("dt", regularization="l1")
    r = s.solve(p)
    assert r.status.value == "solver_error" and r.x is None
    assert r.message.startswith(REFUSED)
    for part in (f"{size.rows} rows", f"{size.nnz} non-zeros", f"{DT_MAX_ROWS} rows",
                 f"{DT_MAX_NNZ} non-zeros"):  # fmt: skip
        assert part in r.message, r.message
    impl = s._impl
    assert isinstance(impl, DualityTrickLP) and impl.plan_builds == 0
    assert s.solve(p).message == r.message  # the same key: refused again, nothing rebuilt
    assert impl.plan_builds == 0


@pytest.mark.parametrize("preset", ["dual_arm_assembly", "didactical"])
def test_the_presets_are_well_under_the_limit(preset: str) -> None:
    from taskstack.presets import load_preset
    from taskstack.stack import StackState, compile_stack

    pre = load_preset(preset)
    robot = pre.make_robot()
    state = pre.initial_state_for(robot)
    stack = compile_stack(pre.stack, robot)
    p = stack.fill(StackState(state.q, np.zeros(robot.nv), dict(state.s), 0.0))
    r = Solver("dt", regularization="l1").solve(p)
    assert r.ok, r.message
    assert r.lp_size is not None
    assert 10 * r.lp_size[2] < DT_MAX_NNZ and 10 * r.lp_size[0] < DT_MAX_ROWS


# --- failures, counted -----------------------------------------------------------------------

# Measured when written (fixed seeds below): the folded LP alone failed numerically on 8 to 10
# of the 30 problems at 5 levels (the family's nearly dependent equalities; the count moved with
# changes that only perturb rounding), the former build on 11; every failure was answered by
# the SLP fallback. No failure on the random hierarchies.
DT_FAMILY_LP_FAILURES = 10


def test_numerical_failures_are_bounded_and_answered_by_slp() -> None:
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
    """tests/hlp/test_robustness.py's family (sizes and scales a document may hold): measured
    on seeds 0…199, 131 solved by the folded LP alone, 69 refused, none failed; the former
    build failed 35 of those 131 (29 errors, 6 at the 10 s time limit)."""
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
        # does on this family (seed 36 on an AMD EPYC: level 1, Σ‖a‖ = 3.2e7, 5.5e-4 vs 2.8e-8).
        scales = level_scales(p, l1=True)
        assert level_mismatch(r.violations, ref.violations, scales=scales) is None, seed
    assert 0 < refused < 20


def test_no_failures_on_random_hierarchies() -> None:
    for seed in range(200):
        p = make_hierarchy(seed, n=2 + seed % 5, n_levels=1 + seed % 5, integer=bool(seed % 2))
        for reg in ("none", "l1"):
            r = dt_solver(reg, fallback=False).solve(p)
            assert r.ok, (seed, reg, r.message)
