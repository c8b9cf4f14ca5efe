"""The compiled duality-trick LP is the former per-call build's LP, and its size is refused.

The reference is :mod:`taskstack.benchmarks.dt_reference` (scipy.sparse, rebuilt per call):
the compiled plan must give the very same LP (matrix, bounds, costs) when it leaves no bound
out, its exact size without building it, and a refusal past ``DT_MAX_ROWS``/``DT_MAX_NNZ``.
"""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.benchmarks.dt_reference import ref_build_dt
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.dt import DualityTrickLP
from taskstack.hlp.methods.dt_plan import (
    REFUSED,
    DTPlan,
    box_classes,
    folded_size,
    problem_folded_size,
    row_classes,
)
from taskstack.hlp.model import LinearModel, RowwiseLP
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.solver import Solver
from taskstack.tolerances import DT_BOX_RELAX, DT_MAX_NNZ, DT_MAX_ROWS

from tests.hlp.dt_cases import one_row_levels, sample_problems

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


def unboxed(p: HierarchicalProblem) -> HierarchicalProblem:
    """``p`` without the x bounds of magnitude ≥ DT_BOX_RELAX (what a relaxed plan leaves out)."""
    lo = np.where(np.abs(p.x_lb) >= DT_BOX_RELAX, -np.inf, p.x_lb)
    hi = np.where(np.abs(p.x_ub) >= DT_BOX_RELAX, np.inf, p.x_ub)
    return HierarchicalProblem(p.n, p.levels, p.hard, lo, hi)


# --- the compiled LP is the former LP --------------------------------------------------------


def test_plan_is_the_reference_lp_entry_for_entry() -> None:
    """The compiled plan is the reference LP entry for entry, its size exactly folded_size."""
    for p, reg in sample_problems():
        el = ElasticLP(p, regularization=reg)
        ref = ref_build_dt(el)
        assert ref is not None
        plan, args = plan_of(el, relax=False)
        assert_same_lp(plan.gather(el), ref.to_model())
        assert folded_size(*args) == (plan.shape[0], plan.shape[1], plan.nnz)


def test_scaled_costs_are_the_reference_lp_with_each_levels_costs_over_their_largest() -> None:
    """With scaled costs the plan is the reference LP with each level's costs over their largest."""
    for p, reg in sample_problems()[:20]:
        el = ElasticLP(p, regularization=reg)
        got = plan_of(el, relax=False, scale_costs=True)[0].gather(el)
        for b in el.blocks:  # the reference reads these views: scale them in place
            b.slack_cost /= b.slack_cost.max(initial=0.0) or 1.0
        ref = ref_build_dt(el)
        assert ref is not None
        assert_same_lp(got, ref.to_model())


def test_relaxed_plan_is_the_reference_lp_without_the_big_bounds() -> None:
    """A relaxed plan is the reference LP of the problem without its ±1e6 box."""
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
    """folded_size stays exact with an all-zero row, fixed x bounds and one-sided rows."""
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


# --- the size limit --------------------------------------------------------------------------


def test_too_large_a_fold_is_refused_before_it_is_built() -> None:
    """A fold over the limits is refused with its size and the limits named, nothing built."""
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
    impl = s.implementation
    assert isinstance(impl, DualityTrickLP) and impl.plan_builds == 0
    assert s.solve(p).message == r.message  # the same key: refused again, nothing rebuilt
    assert impl.plan_builds == 0


@pytest.mark.parametrize("preset", ["dual_arm_assembly", "didactical"])
def test_the_presets_are_well_under_the_limit(preset: str) -> None:
    """The presets' folded LPs are a tenth of the limits or less."""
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
