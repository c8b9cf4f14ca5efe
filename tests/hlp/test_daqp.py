"""The QP backends' contract: answers, statuses, budgets (DAQP and ProxSuite)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import taskstack.hlp.backends.daqp as daqp_backend
from taskstack.hlp.backends.daqp import DaqpQP, Hierarchy, solve_hierarchy
from taskstack.hlp.backends.proxsuite import ProxQP
from taskstack.hlp.backends.qp import DEFAULT_QP_BACKEND, QP_BACKENDS, make_qp
from taskstack.hlp.model import BackendStatus, LinearModel
from taskstack.hlp.settings import QPBackend as QPBackendName
from taskstack.tolerances import QP_MIN_ITER_IN, QP_STRICT_RETRY_ITER


def projection_qp() -> LinearModel:
    """min ½‖z − (2, 2)‖² s.t. z0 + z1 ≤ 1, z1 = 0.25, −1 ≤ z ≤ 1: z* = (0.75, 0.25)."""
    return LinearModel(
        c=np.array([-2.0, -2.0]),
        A=np.array([[1.0, 1.0], [0.0, 1.0]]),
        row_lb=np.array([-np.inf, 0.25]),
        row_ub=np.array([1.0, 0.25]),
        col_lb=np.full(2, -1.0),
        col_ub=np.full(2, 1.0),
        H=np.eye(2),
    )


@pytest.mark.parametrize("name", QP_BACKENDS)
def test_both_backends_solve_a_known_qp(name: str) -> None:
    sol = make_qp(name).solve(projection_qp(), time_limit_s=1.0)
    assert sol.status == BackendStatus.OPTIMAL
    np.testing.assert_allclose(sol.z, [0.75, 0.25], atol=1e-7)
    assert sol.solver_time_s > 0.0


@pytest.mark.parametrize("name", QP_BACKENDS)
def test_infeasible_is_reported(name: str) -> None:
    m = projection_qp()
    m.row_lb[0], m.row_ub[0] = 5.0, np.inf  # z0 + z1 ≥ 5 inside the box: impossible
    sol = make_qp(name).solve(m, time_limit_s=0.2)
    # DAQP proves it; ProxSuite may instead run to its (budgeted) iteration cap.
    allowed = {BackendStatus.INFEASIBLE}
    if name == "proxsuite":
        allowed |= {BackendStatus.ITERATION_LIMIT, BackendStatus.TIME_LIMIT}
    assert sol.status in allowed and sol.z is None, sol.status


def test_make_qp_names() -> None:
    assert DEFAULT_QP_BACKEND == "daqp"
    assert isinstance(make_qp(), DaqpQP)
    assert isinstance(make_qp(QPBackendName.PROXSUITE), ProxQP)  # the settings enum works
    with pytest.raises(ValueError, match="gurobi"):
        make_qp("gurobi")


@pytest.mark.parametrize(
    ("flag", "status"),
    [(1, BackendStatus.OPTIMAL), (2, BackendStatus.OPTIMAL), (-1, BackendStatus.INFEASIBLE),
     (-2, BackendStatus.ERROR), (-3, BackendStatus.UNBOUNDED),
     (-4, BackendStatus.ITERATION_LIMIT), (-5, BackendStatus.ERROR), (-6, BackendStatus.ERROR),
     (-7, BackendStatus.TIME_LIMIT), (-8, BackendStatus.ERROR), (-99, BackendStatus.ERROR)],
)  # fmt: skip
def test_every_daqp_exitflag_maps_to_a_status(
    monkeypatch: pytest.MonkeyPatch, flag: int, status: BackendStatus
) -> None:
    def fake(*args: object, **kwargs: object) -> tuple:
        return np.zeros(2), 0.0, flag, {"iterations": 3}

    monkeypatch.setattr(daqp_backend.daqp, "solve", fake)
    sol = DaqpQP().solve(projection_qp())
    assert sol.status == status
    assert (sol.z is not None) == (status == BackendStatus.OPTIMAL)


def test_daqp_iteration_limit_is_a_status() -> None:
    sol = DaqpQP(iter_limit=1).solve(projection_qp())
    assert sol.status == BackendStatus.ITERATION_LIMIT and sol.z is None


def test_daqp_time_limit_is_a_status() -> None:
    rng = np.random.default_rng(0)
    n, m = 120, 400
    A = rng.standard_normal((m, n))
    ub = rng.standard_normal(m)
    big = LinearModel(rng.standard_normal(n), A, ub - 1e-3, ub, np.full(n, -10.0),
                      np.full(n, 10.0), np.eye(n))  # fmt: skip
    sol = DaqpQP().solve(big, time_limit_s=1e-6)
    assert sol.status == BackendStatus.TIME_LIMIT and sol.z is None


def _stack(scale: float) -> Hierarchy:
    """Level 1: x0 + x1 = 2; level 2: rows x0 = 0 and scale·x1 = 0 (they conflict with L1)."""
    A = np.array([[1.0, 1.0], [1.0, 0.0], [0.0, scale]])
    lb = ub = np.array([2.0, 0.0, 0.0])
    col = np.full(2, np.inf)
    return Hierarchy(A, np.concatenate([-col, lb]), np.concatenate([col, ub]), 0, [1, 2])


def test_daqp_hierarchy_normalises_rows() -> None:
    """The quirk the HQP method works around: DAQP weighs a row by 1/‖a‖².

    In problem units, level 2 is min x0² + (s·x1)² on x0 + x1 = 2, i.e. x1 = 2/(1 + s²);
    DAQP gives x1 = 1 for every s (each row weighted to unit norm).
    """
    for s in (1.0, 3.0, 10.0):
        sol = solve_hierarchy(_stack(s))
        assert sol.status == BackendStatus.OPTIMAL
        np.testing.assert_allclose(sol.z, [1.0, 1.0], atol=1e-8)


@pytest.mark.parametrize(
    ("iterations", "elapsed_over", "status"),
    [(10_000, False, BackendStatus.ITERATION_LIMIT), (5, True, BackendStatus.TIME_LIMIT),
     (5, False, BackendStatus.ERROR)],
)  # fmt: skip
def test_hierarchy_exitflag_3_is_a_failure_never_an_answer(
    monkeypatch: pytest.MonkeyPatch, iterations: int, elapsed_over: bool, status: BackendStatus
) -> None:
    clock = iter([0.0, 10.0 if elapsed_over else 0.0])

    def fake(*args: object, **kwargs: object) -> tuple:
        return np.zeros(2), 0.0, 3, {"iterations": iterations}

    monkeypatch.setattr(daqp_backend.daqp, "solve", fake)
    monkeypatch.setattr(daqp_backend.time, "perf_counter", lambda: next(clock))
    sol = solve_hierarchy(_stack(1.0), time_limit_s=1.0, iter_limit=10_000)
    assert sol.status == status and sol.z is None


def _stalling_qp() -> LinearModel:
    rng = np.random.default_rng(1)
    n, m = 60, 200
    H = np.zeros((n, n))
    H[:10, :10] = np.eye(10)  # mostly an LP: ProxSuite needs many outer iterations
    C = rng.standard_normal((m, n))
    ub = rng.standard_normal(m)
    return LinearModel(np.ones(n), C, ub - 1e-3, ub, np.full(n, -1e3), np.full(n, 1e3), H)


def test_proxsuite_budget_caps_its_outer_iterations() -> None:
    """A stalling-size QP under a small budget (2 ms: a few inner iterations at the prior
    rate): one outer iteration of QP_MIN_ITER_IN inner ones, reported as TIME_LIMIT."""
    sol = ProxQP().solve(_stalling_qp(), time_limit_s=2e-3)
    assert sol.status == BackendStatus.TIME_LIMIT and sol.z is None
    assert f"caps 1×{QP_MIN_ITER_IN})" in sol.message


def test_proxsuite_setup_is_paid_from_the_budget() -> None:
    """A budget the QP's init uses up: TIME_LIMIT without a solve (no iterations); the next
    call, with a budget, iterates."""
    qp = ProxQP()
    sol = qp.solve(_stalling_qp(), time_limit_s=1e-7)
    assert sol.status == BackendStatus.TIME_LIMIT and sol.z is None and sol.iterations == 0
    assert "setup" in sol.message
    again = qp.solve(_stalling_qp(), time_limit_s=2e-3)
    assert again.status == BackendStatus.TIME_LIMIT and again.iterations > 0


def test_proxsuite_keeps_an_infeasible_verdict_when_the_strict_test_stalls() -> None:
    """A dual-arm ℓ2 cut QP that is empty by rounding (DAQP: infeasible): ProxSuite's default
    test says infeasible, the strict retry runs to its QP_STRICT_RETRY_ITER cap, and the
    answer stays INFEASIBLE — so the ℓ2 step widens its set rather than failing the step."""
    data = np.load(Path(__file__).parent / "data" / "l2_step_empty_by_rounding.npz")
    model = LinearModel(*(data[k] for k in ("c", "A", "row_lb", "row_ub", "col_lb", "col_ub",
                                             "H")))  # fmt: skip
    assert DaqpQP().solve(model).status == BackendStatus.INFEASIBLE
    sol = ProxQP().solve(model, time_limit_s=1.0)
    assert sol.status == BackendStatus.INFEASIBLE and sol.z is None
    assert f"({QP_STRICT_RETRY_ITER} outer iterations" in sol.message
