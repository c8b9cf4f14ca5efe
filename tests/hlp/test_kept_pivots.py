"""Dual simplex pivots from a refused kept basis (tasks/hlp/kernels/_pivots.py) in HighsLP.

A pivoted answer replaces a HiGHS run, so every one is held against HiGHS itself (a fresh
model solved cold) and against the LP's own bounds; the starts the pivots must not answer
(dual infeasible, over the cap) fall back to HiGHS from the original basis.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import highspy
import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.hlp.backends import kept_pivots
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.kept_basis import KeptBasis
from taskstack.hlp.kernels import _pivots
from taskstack.hlp.model import BackendSolution, BackendStatus, LinearModel, RowwiseLP
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.solver import Solver
from taskstack.tolerances import KEPT_PIVOT_OBJECTIVE, KEPT_PIVOTS_PER_ROW, LP_PRIMAL_FEASIBILITY

from tests.hlp.test_kept_basis import fresh_optimum, random_lp
from tests.hlp.test_kernels import _shaken


@pytest.fixture
def with_kernels() -> Iterator[None]:
    """The compiled kernels on for the test, the switch restored after it."""
    before = kernels.enabled()
    kernels.set_enabled(True)
    yield
    kernels.set_enabled(before)


def _copy(lp: RowwiseLP) -> LinearModel:
    """The loaded row-wise LP as a dense model (its own arrays)."""
    nrow, ncol = lp.shape
    A = np.zeros((nrow, ncol))
    counts = np.diff(np.append(lp.starts, lp.values.size))
    A[np.repeat(np.arange(nrow), counts), lp.index] = lp.values
    return LinearModel(lp.c.copy(), A, lp.row_lb.copy(), lp.row_ub.copy(), lp.col_lb.copy(),
                       lp.col_ub.copy())  # fmt: skip


def _infeasibility(model: LinearModel, z: np.ndarray) -> float:
    s = model.A @ z
    return float(max(np.max(model.col_lb - z), np.max(z - model.col_ub),
                     np.max(model.row_lb - s), np.max(s - model.row_ub), 0.0))  # fmt: skip


class _Pivoted:
    """Records every pivoted answer of every HighsLP with the LP it answered (its solves' and
    the fused step's)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.answers: list[tuple[LinearModel, BackendSolution]] = []
        solve = HighsLP.solve

        def recording(lp: HighsLP, **kw: float | None) -> BackendSolution:
            sol = solve(lp, **kw)
            if sol.kept_pivots:
                assert lp._model is not None
                self.answers.append((_copy(lp._model), sol))
            return sol

        monkeypatch.setattr(HighsLP, "solve", recording)
        refused = HighsLP.adopt_refused

        def recording_refused(lp: HighsLP, deadline: float | None) -> BackendSolution | None:
            sol = refused(lp, deadline)  # the fused wlp step's pivots
            if sol is not None:
                assert lp._model is not None and sol.kept_pivots
                self.answers.append((_copy(lp._model), sol))
            return sol

        monkeypatch.setattr(HighsLP, "adopt_refused", recording_refused)

    def hold_against_highs(self) -> None:
        for model, sol in self.answers:
            assert sol.status == BackendStatus.OPTIMAL and sol.kept_basis and sol.z is not None
            best = fresh_optimum(model)
            assert abs(sol.objective - best) <= KEPT_PIVOT_OBJECTIVE * (1.0 + abs(best))
            assert _infeasibility(model, sol.z) <= 10 * LP_PRIMAL_FEASIBILITY


def _moved_bounds(model: LinearModel, rng: np.random.Generator, size: float) -> LinearModel:
    """``model`` with its row bounds shifted (costs and matrix as they were)."""
    shift = size * rng.normal(size=model.row_lb.size)
    return replace(model, row_lb=model.row_lb + shift, row_ub=model.row_ub + shift)


@pytest.mark.parametrize("method", ["wlp", "wlp-adaptive", "slp"])
def test_pivoted_answers_on_a_dual_arm_sequence_are_highs_optima(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch, method: str
) -> None:
    """The dual-arm preset stepped open loop: every pivoted answer is a cold HiGHS solve's
    optimum of its LP and primal feasible, and pivots do answer."""
    from taskstack.presets import load_preset
    from taskstack.stack.build import compile_stack

    pivoted = _Pivoted(monkeypatch)
    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot)
    state = preset.initial_state_for(robot)
    ts = preset.stack.solver.ts
    solver = Solver(method, regularization="l1")
    for _ in range(150):
        result = solver.solve(stack.fill(state))
        assert result.x is not None, result.message
        v = result.x[: robot.nv]
        state = replace(state, q=state.q + ts * v, qdot_prev=v, t=state.t + ts)
    pivoted.hold_against_highs()
    assert len(pivoted.answers) > 0


@pytest.mark.parametrize("levels", [2, 3, 4, 6])
def test_pivoted_answers_on_the_random_family_are_highs_optima(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch, levels: int
) -> None:
    """Shaken sequences of the letter's random family through wlp, wlp-adaptive and slp:
    every pivoted answer is a cold HiGHS solve's optimum and primal feasible."""
    pivoted = _Pivoted(monkeypatch)
    rng = np.random.default_rng(200 + levels)
    first = random_problem(levels, seed=levels, n=12, m=8, rank=6)
    for method in ("wlp", "wlp-adaptive", "slp"):
        solver = Solver(method, regularization="l1")
        for step in range(12):
            solver.solve(_shaken(first, rng, 1e-3 * (step % 4)))
    pivoted.hold_against_highs()
    assert len(pivoted.answers) > 0


def test_moved_row_bounds_are_pivoted_to_highs_optimum(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Random LPs whose row bounds moved (the start dual feasible, primal infeasible): the
    pivots answer most of them, each with HiGHS's optimum, and HiGHS the rest."""
    pivoted = _Pivoted(monkeypatch)
    rng = np.random.default_rng(7)
    for _ in range(60):
        model = random_lp(rng)
        lp = HighsLP()
        lp.load(model)
        assert lp.solve().status == BackendStatus.OPTIMAL
        changed = _moved_bounds(model, rng, 0.2)
        lp.load(changed)
        sol = lp.solve()
        assert sol.status == BackendStatus.OPTIMAL, sol.message
        best = fresh_optimum(changed)
        assert abs(sol.objective - best) <= KEPT_PIVOT_OBJECTIVE * (1.0 + abs(best))
    pivoted.hold_against_highs()
    assert len(pivoted.answers) >= 20


def _refused_start(rng: np.random.Generator, *, pivots: int) -> tuple[HighsLP, LinearModel]:
    """A kept LP whose next load (row bounds moved) the pivots answer in ``pivots`` or more."""
    for _ in range(500):
        model = random_lp(rng)
        probe = HighsLP()
        probe.load(model)
        probe.solve()
        changed = _moved_bounds(model, rng, 0.2)
        probe.load(changed)
        sol = probe.solve()
        if sol.kept_pivots and sol.iterations >= pivots:
            lp = HighsLP()
            lp.load(model)
            lp.solve()
            return lp, changed
    raise AssertionError(f"no LP of the family took {pivots} pivots")


def test_the_cap_is_per_row_and_what_the_budget_affords() -> None:
    """``KEPT_PIVOTS_PER_ROW`` pivots per row with time to spare; fewer when the budget pays
    for fewer at the per-pivot cost, none without a budget (HiGHS then gets it all)."""
    assert kept_pivots.pivot_cap(35) == KEPT_PIVOTS_PER_ROW * 35
    each = kept_pivots.PIVOT_SECONDS_PER_ROW3 * 35**3
    assert kept_pivots.pivot_cap(35, 3.5 * each) == 3
    assert kept_pivots.pivot_cap(35, 0.0) == 0 and kept_pivots.pivot_cap(35, -1.0) == 0


def test_a_dual_infeasible_start_falls_back_to_highs(with_kernels: None) -> None:
    """Costs flipped: the kept basis stays primal feasible but not dual feasible, so the pivots
    refuse to start and HiGHS, hot-started from it, answers with its optimum."""
    rng = np.random.default_rng(3)
    fell_back = 0
    for _ in range(20):
        model = random_lp(rng)
        lp = HighsLP()
        lp.load(model)
        assert lp.solve().status == BackendStatus.OPTIMAL
        flipped = replace(model, c=-model.c)
        lp.load(flipped)
        sol = lp.solve()
        assert sol.status == BackendStatus.OPTIMAL and not sol.kept_pivots
        best = fresh_optimum(flipped)
        assert abs(sol.objective - best) <= KEPT_PIVOT_OBJECTIVE * (1.0 + abs(best))
        fell_back += lp.pivot_outcomes[_pivots.DUAL_INFEASIBLE]
        assert lp.pivot_outcomes[_pivots.ACCEPTED] == 0
    assert fell_back >= 10


def test_the_pivot_cap_falls_back_to_highs(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A start that takes two pivots or more, given a cap of one: the kernel stops at the cap
    and HiGHS, hot-started from the original basis, answers with its optimum."""
    rng = np.random.default_rng(17)
    lp, changed = _refused_start(rng, pivots=2)
    monkeypatch.setattr(kept_pivots, "pivot_cap", lambda nrow, budget_s: 1)
    lp.load(changed)
    sol = lp.solve()
    assert lp.pivot_outcomes[_pivots.CAPPED] == 1 and not sol.kept_pivots
    assert sol.status == BackendStatus.OPTIMAL and sol.iterations >= 2
    best = fresh_optimum(changed)
    assert abs(sol.objective - best) <= KEPT_PIVOT_OBJECTIVE * (1.0 + abs(best))


@pytest.mark.parametrize("cost", [np.nan, 1e21])
def test_a_cost_highs_reads_as_infinite_or_nan_is_left_to_highs(
    with_kernels: None, cost: float
) -> None:
    """A cost that is NaN or ≥ 1e20 (infinite to HiGHS) with moved row bounds: the pivots
    stop at once (not finite) and HiGHS answers as it does without them."""
    rng = np.random.default_rng(31)
    lp, changed = _refused_start(rng, pivots=1)
    c = changed.c.copy()
    c[0] = cost
    bad = replace(changed, c=c)
    lp.load(bad)
    sol = lp.solve()
    assert not sol.kept_pivots and not sol.kept_basis
    assert lp.pivot_outcomes[_pivots.SINGULAR] == 1 and sum(lp.pivot_outcomes) == 1
    ref = HighsLP(check_basis=False)
    ref.load(bad)
    assert sol.status == ref.solve().status


def test_a_pivoted_basis_is_highs_optimal_basis_and_keeps_its_duals(with_kernels: None) -> None:
    """After a pivoted answer the kept basis is a basis HiGHS takes and finds optimal (0
    iterations, the same objective), ``kept_duals`` has its reduced costs with the optimality
    signs, and the next call checks it instead of pausing."""
    rng = np.random.default_rng(23)
    lp, changed = _refused_start(rng, pivots=1)
    lp.load(changed)
    sol = lp.solve()
    assert sol.kept_pivots and sol.iterations >= 1
    basis = lp.basis()
    assert isinstance(basis, highspy.HighsBasis) and basis.valid
    fresh = HighsLP(check_basis=False)
    fresh.load(changed)
    fresh.set_basis(basis)
    again = fresh.solve()
    assert again.iterations == 0 and abs(again.objective - sol.objective) <= 1e-9
    duals = lp.kept_duals()
    assert duals is not None
    g = duals.duals(np.concatenate([changed.c, np.zeros(changed.row_lb.size)]), 1e-9)
    assert g is not None and np.all(g * duals.open_sign >= -1e-9)
    lp.load(changed)
    assert not lp.pause.paused
    assert lp.solve().kept_basis  # the pivoted basis, checked
    assert lp.pivot_outcomes[_pivots.ACCEPTED] == 1


def test_a_pivoted_basis_has_the_constructors_index_sets(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The basis the pivots hand back (its sets from the kernel, the rest made on first use)
    equals the constructor's of the same statuses, attribute by attribute."""
    pivoted = _Pivoted(monkeypatch)
    rng = np.random.default_rng(29)
    made: list[KeptBasis] = []
    for _ in range(30):
        lp, changed = _refused_start(rng, pivots=1)
        lp.load(changed)
        assert lp.solve().kept_pivots and lp._kept is not None
        made.append(lp._kept)
    for kept in made:
        ncol = kept.shape[1]
        ref = KeptBasis(kept.status[:ncol], kept.status[ncol:])
        assert kept.usable == ref.usable and kept.shape == ref.shape
        for name in ("basic_cols", "basic_rows", "rows", "_row_vars", "_src", "sign", "free",
                     "at_lower", "at_upper", "_square", "_col_pos", "basic_variables"):  # fmt: skip
            assert np.array_equal(getattr(kept, name), getattr(ref, name)), name
        assert np.array_equal(ref.status, kept.status)
    pivoted.hold_against_highs()


def test_the_numpy_path_runs_highs_as_before(monkeypatch: pytest.MonkeyPatch) -> None:
    """With the kernels off (``TASKSTACK_KERNELS=numpy``) no pivots run: a refused basis goes
    to HiGHS exactly as without them."""
    before = kernels.enabled()
    kernels.set_enabled(False)
    try:
        rng = np.random.default_rng(7)
        ran = 0
        for _ in range(20):
            model = random_lp(rng)
            lp = HighsLP()
            lp.load(model)
            lp.solve()
            lp.load(_moved_bounds(model, rng, 0.05))
            sol = lp.solve()
            assert not sol.kept_pivots and sum(lp.pivot_outcomes) == 0
            ran += not sol.kept_basis
        assert ran > 0
    finally:
        kernels.set_enabled(before)


def test_a_pivoted_basis_is_handed_to_highs_only_when_it_runs(with_kernels: None) -> None:
    """The pivots leave their basis unbuilt as a ``HighsBasis`` (the next check reads the kept
    form), and a later HiGHS run gets it: a hot start from it takes 0 iterations."""
    rng = np.random.default_rng(29)
    lp, changed = _refused_start(rng, pivots=1)
    lp.load(changed)
    sol = lp.solve()
    assert sol.kept_pivots and lp._basis is None and lp._lazy
    lp.load(changed)  # the same numbers again: the check answers from the kept form
    assert lp.solve().kept_basis and lp._basis is None
    lp.load(changed)
    lp.check_basis = False  # HiGHS runs: it is handed the pivots' basis
    lp._try_check = False
    run = lp.solve()
    assert not run.kept_basis and run.iterations == 0
    assert abs(run.objective - sol.objective) <= 1e-9 * (1.0 + abs(sol.objective))
