"""The kept-basis check (tasks/hlp/backends/kept_basis.py) and HighsLP's use of it.

An accepted basis replaces a HiGHS run, so every acceptance is checked against HiGHS itself:
a fresh model, solved from scratch, on LPs the basis came from a neighbour of (small and large
perturbations of costs, bounds and coefficients). The counts show that both outcomes occur.
"""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.backends.highs import HighsLP
from taskstack.hlp.backends.kept_basis import KeptBasis
from taskstack.hlp.model import BackendStatus, LinearModel
from taskstack.tolerances import LP_PRIMAL_FEASIBILITY

OBJECTIVE_TOL = 1e-7  # relative to 1 + |f|: two optimal vertices of one LP, rounding apart


def random_lp(rng: np.random.Generator, m: int = 12, n: int = 20) -> LinearModel:
    """A feasible, bounded LP: columns boxed or ≥ 0 up to a box, rows around a known point,
    some one-sided, some equalities."""
    A = rng.normal(size=(m, n)) * (rng.random((m, n)) < 0.5)
    x0 = rng.uniform(-0.5, 0.5, n)
    col_lb = np.where(rng.random(n) < 0.3, 0.0, -1.0)
    x0 = np.maximum(x0, col_lb)
    ax = A @ x0
    gap = rng.uniform(0.0, 0.5, (2, m))
    row_lb, row_ub = ax - gap[0], ax + gap[1]
    kind = rng.integers(0, 4, m)
    row_lb[kind == 1] = -np.inf
    row_ub[kind == 2] = np.inf
    row_lb[kind == 3] = row_ub[kind == 3] = ax[kind == 3]
    return LinearModel(rng.normal(size=n), A, row_lb, row_ub, col_lb, np.ones(n))


def perturbed(model: LinearModel, rng: np.random.Generator, size: float) -> LinearModel:
    A = model.A + size * rng.normal(size=model.A.shape) * (model.A != 0)
    shift = size * rng.normal(size=model.row_lb.size)
    return LinearModel(model.c + size * rng.normal(size=model.c.size), A,
                       model.row_lb + shift, model.row_ub + shift,
                       model.col_lb, model.col_ub)  # fmt: skip


def fresh_optimum(model: LinearModel) -> float:
    lp = HighsLP(check_basis=False)
    lp.load(model)
    sol = lp.solve()
    assert sol.status == BackendStatus.OPTIMAL, sol.message
    return sol.objective


def feasibility_error(model: LinearModel, z: np.ndarray) -> float:
    s = model.A @ z
    return float(max(np.max(model.col_lb - z), np.max(z - model.col_ub),
                     np.max(model.row_lb - s), np.max(s - model.row_ub), 0.0))  # fmt: skip


@pytest.mark.parametrize("size", [1e-4, 1e-2, 0.3])
def test_an_accepted_basis_is_optimal_for_the_changed_lp(size: float) -> None:
    """Every basis the check accepts gives HiGHS's optimum of the changed LP; a rejected one
    leaves HiGHS to find it (the kept LP's answer is HiGHS's either way)."""
    rng = np.random.default_rng(int(size * 1e6))
    outcome = {"accepted": 0, "rejected": 0}
    for _ in range(60):
        model = random_lp(rng)
        lp = HighsLP()
        lp.load(model)
        assert lp.solve().status == BackendStatus.OPTIMAL
        changed = perturbed(model, rng, size)
        lp.load(changed)
        sol = lp.solve()
        assert sol.status == BackendStatus.OPTIMAL, sol.message
        best = fresh_optimum(changed)
        assert abs(sol.objective - best) <= OBJECTIVE_TOL * (1.0 + abs(best))
        assert sol.z is not None
        assert feasibility_error(changed, sol.z) <= 10 * LP_PRIMAL_FEASIBILITY
        outcome["accepted" if sol.kept_basis else "rejected"] += 1
    if size <= 1e-2:
        assert outcome["accepted"] >= 30, outcome
    if size >= 1e-2:
        assert outcome["rejected"] >= 5, outcome


def test_the_check_rejects_a_basis_that_is_not_optimal() -> None:
    """Costs flipped: the old basis stays primal feasible but is no longer dual feasible."""
    rng = np.random.default_rng(3)
    rejected = 0
    for _ in range(20):
        model = random_lp(rng)
        lp = HighsLP(check_basis=False)
        lp.load(model)
        assert lp.solve().status == BackendStatus.OPTIMAL
        basis = lp.basis()
        kept = KeptBasis(np.array(basis.col_status, np.int8), np.array(basis.row_status, np.int8))
        lb = np.concatenate([model.col_lb, model.row_lb])
        ub = np.concatenate([model.col_ub, model.row_ub])
        same = kept.check(model.A, model.c, lb, ub)
        assert same is not None  # its own LP: optimal
        assert abs(same.objective - fresh_optimum(model)) <= OBJECTIVE_TOL * (
            1 + abs(same.objective)
        )
        flipped = LinearModel(-model.c, model.A, model.row_lb, model.row_ub, model.col_lb,
                              model.col_ub)  # fmt: skip
        if fresh_optimum(flipped) < -same.objective - 1e-6:
            assert kept.check(model.A, -model.c, lb, ub) is None
            rejected += 1
    assert rejected >= 10


def test_kept_duals_and_btran_describe_the_basis() -> None:
    """After an accepted check, ``row_duals`` satisfy the optimality conditions and ``btran``
    solves ``Bᵀy = rhs`` for the basis that ``basic_variables`` names (what the basis proof
    of adaptive WLP reads)."""
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(30):
        model = random_lp(rng)
        lp = HighsLP()
        lp.load(model)
        lp.solve()
        changed = perturbed(model, rng, 1e-5)
        lp.load(changed)
        sol = lp.solve()
        if not sol.kept_basis:
            continue
        checked += 1
        y = lp.row_duals()
        d = changed.c - changed.A.T @ y
        z = sol.z
        assert z is not None
        at_lo, at_hi = np.isclose(z, changed.col_lb), np.isclose(z, changed.col_ub)
        inner = ~(at_lo | at_hi)
        assert np.all(np.abs(d[inner]) <= 1e-8)
        assert np.all(d[at_lo & ~at_hi] >= -1e-8) and np.all(d[at_hi & ~at_lo] <= 1e-8)
        basic = lp.basic_variables()
        assert basic is not None
        rhs = rng.normal(size=basic.size)
        yb = lp.btran(rhs)
        assert yb is not None
        ncol = changed.A.shape[1]
        bty = np.concatenate([changed.A.T @ yb, yb])  # column j: A_jᵀy; row r: y_r
        var = np.where(basic >= 0, basic, ncol - 1 - basic)
        np.testing.assert_allclose(bty[var], rhs, atol=1e-9)
    assert checked >= 20


def test_a_model_highs_rejects_is_an_error_even_with_a_kept_basis() -> None:
    """The check never answers for numbers HiGHS would refuse or read as infinite."""
    rng = np.random.default_rng(5)
    model = random_lp(rng)
    lp = HighsLP()
    lp.load(model)
    assert lp.solve().status == BackendStatus.OPTIMAL
    A = model.A.copy()
    A[np.nonzero(A)[0][0], np.nonzero(A)[1][0]] = 1e16
    lp.load(LinearModel(model.c, A, model.row_lb, model.row_ub, model.col_lb, model.col_ub))
    sol = lp.solve()
    assert sol.status == BackendStatus.ERROR and not sol.kept_basis
    lp.load(model)
    lp.solve()
    c = model.c.copy()
    c[0] = 1e21  # HiGHS: an infinite cost
    lp.load(LinearModel(c, model.A, model.row_lb, model.row_ub, model.col_lb, model.col_ub))
    assert not lp.solve().kept_basis


@pytest.mark.parametrize("where", ["row", "column"])
def test_a_bound_gone_infinite_under_a_nonbasic_variable_is_rejected_silently(where: str) -> None:
    """A nonbasic row or column whose bound became infinite since its basis was optimal (a
    limit switched off between two steps) is not checked through its infinite value: the
    basis is rejected without a numpy warning and HiGHS finds the optimum."""
    rng = np.random.default_rng(2024)
    changed = 0
    for _ in range(40):
        model = random_lp(rng)
        lp = HighsLP()
        lp.load(model)
        assert lp.solve().status == BackendStatus.OPTIMAL
        basis = lp.basis()
        status = np.array(basis.row_status if where == "row" else basis.col_status, np.int8)
        lower = np.flatnonzero(status == 0)  # nonbasic at its lower bound
        if lower.size == 0:
            continue
        j = int(lower[0])
        bounds = model.row_lb if where == "row" else model.col_lb
        bounds = bounds.copy()
        bounds[j] = -np.inf
        new = LinearModel(model.c, model.A,
                          bounds if where == "row" else model.row_lb, model.row_ub,
                          bounds if where == "column" else model.col_lb,
                          model.col_ub)  # fmt: skip
        lp.load(new)
        sol = lp.solve()  # a RuntimeWarning here fails the test (pyproject filterwarnings)
        changed += 1
        assert not sol.kept_basis
        fresh = HighsLP(check_basis=False)
        fresh.load(new)
        assert sol.status == fresh.solve().status
    assert changed >= 10
