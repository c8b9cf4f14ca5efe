"""hqp on DAQP: its compiled kernels against the numpy path, and the level check's retry.

The fused fill must write DAQP's arrays bit for bit as the numpy path does, whatever the step
(short rows changing, a row losing its direction); the answer's judge (hard violation and the
gradient test) agrees with ``hard_violation_at`` and ``kkt_holds`` within
``KERNEL_MATCH_RELATIVE``, and so does the report it measures there. Four recorded dual-arm
states whose first DAQP answer sits a few 1e-10 off stationarity are verified by the next
attempt, not by the exact cascade.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.hlp.backends.daqp import Hierarchy, solve_hierarchy
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.lexls_reference import lexls_reference
from taskstack.hlp.methods import hqp_check
from taskstack.hlp.methods.hqp import LexLeastSquares
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import Verification
from taskstack.hlp.solver import Solver
from taskstack.tolerances import (
    HQP_CHECK_FLOOR,
    HQP_DAQP_ATTEMPTS,
    HQP_HARD_RETRY,
    KERNEL_MATCH_RELATIVE,
)

from tests.hlp.test_kernels import close

DATA = Path(__file__).parent / "data" / "hqp_dual_arm_check_retry.npz"


@pytest.fixture
def numpy_path() -> Iterator[None]:
    """Restores the kernels' switch after a test that flips it."""
    before = kernels.enabled()
    yield
    kernels.set_enabled(before)


def recorded_states() -> list[HierarchicalProblem]:
    """The four dual-arm states of ``bench step`` (recorded with the kernels) on which DAQP's
    first answer failed the level check: their rows stacked as the control loop stacks them."""
    data = np.load(DATA)
    sizes, names = data["sizes"].tolist(), data["names"].tolist()
    out = []
    for k in range(4):
        A, lb, ub = (data[f"s{k}_{f}"] for f in ("A", "lb", "ub"))
        n = A.shape[1]
        ends = np.cumsum(sizes)
        levels = tuple(Level(str(name), Rows(A[e - m : e], lb[e - m : e], ub[e - m : e]))
                       for name, m, e in zip(names, sizes, ends, strict=True))  # fmt: skip
        out.append(HierarchicalProblem(n, levels, Rows.empty(n), data[f"s{k}_x_lb"],
                                       data[f"s{k}_x_ub"], stacked=Rows(A, lb, ub)))  # fmt: skip
    return out


@pytest.mark.parametrize("compiled", [False, True])
def test_a_first_answer_off_stationarity_is_verified_by_the_next_attempt(
    numpy_path: None, monkeypatch: pytest.MonkeyPatch, compiled: bool
) -> None:
    """On the four recorded states the second DAQP attempt's answer passes the level check:
    two hierarchy solves, VERIFIED, the exact cascade never run (it took ~10 ms, over the
    2 ms budget), and each level's norm the cascade's."""
    kernels.set_enabled(compiled)
    problems = recorded_states()
    best = [lexls_reference(hqp_check.folded_problem(_plan(p))).norms for p in problems]

    def no_cascade(*args: object, **kwargs: object) -> None:
        raise AssertionError("the exact cascade ran")

    monkeypatch.setattr(hqp_check, "lexls_reference", no_cascade)
    for p, norms in zip(problems, best, strict=True):
        solver = Solver("hqp", regularization="l2")
        r = solver.solve(p)
        assert r.ok and r.verification == Verification.VERIFIED and r.solves == 2, r.message
        assert r.x is not None
        folded = hqp_check.folded_problem(solver.compiled_lp)  # type: ignore[arg-type]
        got = hqp_check.level_norms(folded, r.x)
        assert hqp_check.first_mismatch(folded, r.x, got[:3], norms[:3]) is None


def test_the_first_answer_itself_fails_the_check_on_those_states() -> None:
    """What the retry is for: DAQP's first answer there is not shown stationary (so before
    the retry, every one of these steps ran the cascade)."""
    rho, primal_tol = HQP_DAQP_ATTEMPTS[0]
    for p in recorded_states():
        el = _plan(p)
        impl = LexLeastSquares()
        h = impl._hierarchy(el, impl._damping_rows(el))
        assert h is not None
        sol = solve_hierarchy(h, rho_soft=rho, primal_tol=primal_tol)
        assert sol.status == BackendStatus.OPTIMAL and sol.z is not None
        x = sol.z[: el.n]
        assert el.hard_violation_at(x) <= HQP_HARD_RETRY
        assert not hqp_check.kkt_holds(el, x, hqp_check.judged_levels(el))


def test_the_fused_fill_writes_the_numpy_paths_arrays_bit_for_bit(numpy_path: None) -> None:
    """Steps whose short rows change (the layout reshaped) and whose row loses its direction
    (the general build) between plain steps: the hierarchy DAQP gets is the numpy path's."""
    base = random_problem(3, seed=5, n=10, m=6, rank=5)
    rows = base.levels[1].rows

    def variant(scale_row: float | None) -> HierarchicalProblem:
        A = rows.A.copy()
        if scale_row is not None:
            A[2] *= scale_row
        levels = (base.levels[0], Level(base.levels[1].name, Rows(A, rows.lb, rows.ub)),
                  *base.levels[2:])  # fmt: skip
        return HierarchicalProblem(base.n, levels, base.hard, base.x_lb, base.x_ub)

    steps = [None, 1.0 + 1e-3, 1e-4, 1e-4 * (1 + 1e-3), 0.0, None, 1e-4]
    for reg in ("none", "l2"):
        fast, ref = Solver("hqp", regularization=reg), Solver("hqp", regularization=reg)
        for scale in steps:
            p = variant(scale)
            kernels.set_enabled(True)
            fast.solve(p)
            h_k = _hierarchy_of(fast)
            kernels.set_enabled(False)
            ref.solve(p)
            h_n = _hierarchy_of(ref)
            assert h_k.n_hard == h_n.n_hard and list(h_k.level_rows) == list(h_n.level_rows)
            for a, b in ((h_k.A, h_n.A), (h_k.lower, h_n.lower), (h_k.upper, h_n.upper)):
                assert np.array_equal(a, b), (reg, scale)
            if h_k.sense is not None and h_n.sense is not None:
                assert np.array_equal(h_k.sense, h_n.sense)


def test_the_judge_matches_the_hard_violation_and_the_gradient_test(
    numpy_path: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """At DAQP's answers and at points moved off them (dual-arm states, the random family):
    the kernel's hard violation is ``hard_violation_at``'s and its gradient verdict
    ``kkt_holds``'s first test (the active-set part switched off)."""
    from taskstack.hlp.kernels import _hqp

    kernels.set_enabled(True)
    problems = [*recorded_states(), *(random_problem(k, seed=k, n=12, m=8, rank=6)
                                      for k in (2, 3, 4, 6))]  # fmt: skip
    monkeypatch.setattr(hqp_check, "_active_stationary", lambda *args: False)
    monkeypatch.setattr(hqp_check, "_compiled_holds", lambda *args: False)
    rng = np.random.default_rng(3)
    verdicts = set()
    for p in problems:
        for reg in ("none", "l2"):
            s = Solver("hqp", regularization=reg)
            r = s.solve(p)
            el = s.compiled_lp
            assert el is not None and r.x is not None
            rows = hqp_check.level_rows(el)
            if rows is None:  # (no judged level with rows)
                continue
            m, starts = rows
            hard_A, row_lb, row_ub = el.hard_rows_shared()
            soft = el.soft_rows_shared()
            for shift in (0.0, 1e-12, 1e-6, 1e-2):
                x = r.x + shift * rng.standard_normal(r.x.size)
                hard, flat = _hqp.hqp_point(x, el.soft_norms, el.n, el.x_lb, el.x_ub, hard_A,
                                            row_lb, row_ub, soft.A, soft.lb, soft.ub, starts, m,
                                            HQP_CHECK_FLOOR)  # fmt: skip
                want = el.hard_violation_at(x)
                assert abs(hard - want) <= KERNEL_MATCH_RELATIVE * (1.0 + abs(want))
                assert flat == hqp_check.kkt_holds(el, x, hqp_check.judged_levels(el))
                verdicts.add(flat)
    assert verdicts == {True, False}


def _plan(p: HierarchicalProblem) -> ElasticLP:
    """The compiled plan hqp solves ``p`` on (ℓ2, as the dual-arm loop's hqp)."""
    return ElasticLP(p, regularization="l2", lp_values=False)


def _hierarchy_of(solver: Solver) -> Hierarchy:
    """The hierarchy the solver's hqp hands DAQP for its last problem (filled again)."""
    impl = solver.implementation
    el = solver.compiled_lp
    assert isinstance(impl, LexLeastSquares) and el is not None
    damping = None if el.regularization.value == "none" else impl._damping_rows(el)
    h = impl._hierarchy(el, damping)
    assert h is not None
    return h


def test_the_answer_kernel_reports_the_numpy_paths_violations(numpy_path: None) -> None:
    """At DAQP's answers and points moved off them (dual-arm states, the random family, each
    regularisation): ``hqp_answer`` judges as ``hqp_point`` does, and its report is
    ``violations_at`` (with ``l2_value`` last for ℓ2) within ``KERNEL_MATCH_RELATIVE``; it
    reports nothing at a non-finite x or with a soft row that has no direction."""
    from taskstack.hlp.kernels import _hqp

    kernels.set_enabled(True)
    problems = [*recorded_states(), *(random_problem(k, seed=k, n=12, m=8, rank=6)
                                      for k in (2, 3, 4, 6))]  # fmt: skip
    rng = np.random.default_rng(4)
    reported = 0
    for p in problems:
        for reg in ("none", "l1", "l2"):
            s = Solver("hqp", regularization=reg)
            r = s.solve(p)
            impl, el = s.implementation, s.compiled_lp
            assert isinstance(impl, LexLeastSquares) and el is not None and r.x is not None
            args = impl._point_args(el)
            if args is None:  # (no judged level with rows)
                continue
            for shift in (0.0, 1e-6, 1e-2):
                x = r.x + shift * rng.standard_normal(r.x.size)
                hard, flat, ok = _hqp.hqp_answer(x, el.soft_norms, *args)
                assert (hard, flat) == _hqp.hqp_point(x, el.soft_norms, *args[:12])
                assert ok
                want = el.violations_at(x).tolist()
                if reg == "l2":
                    want.append(el.l2_value(x))
                out = args[-4]
                assert isinstance(out, np.ndarray)
                assert close(out, want), (reg, shift)
                reported += 1
            x = r.x.copy()
            x[0] = np.inf
            assert not _hqp.hqp_answer(x, el.soft_norms, *args)[2]
            norms = el.soft_norms.copy()
            norms[-1] = 0.0
            assert not _hqp.hqp_answer(r.x, norms, *args)[2]
    assert reported > 0
