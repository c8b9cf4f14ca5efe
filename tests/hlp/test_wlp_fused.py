"""The fused kept-basis step of the weighted LP against the unfused path it replaces.

The fused kernel computes the soft rows' norms in a loop where the unfused refresh takes
numpy's, so the two agree to ``KERNEL_MATCH_RELATIVE``; every other number, status and count
must be the same, on the dual-arm preset and on the letter's random family.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.wlp_fused import KeptWLPStep
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import RateBounds
from taskstack.hlp.solver import Solver
from taskstack.tolerances import KERNEL_MATCH_RELATIVE

from tests.hlp.test_kernels import close


@pytest.fixture(autouse=True)
def kernels_on() -> object:
    """The fused step needs the kernels; the switch is restored after each test."""
    before = kernels.enabled()
    kernels.set_enabled(True)
    kernels.warm_up()
    yield
    kernels.set_enabled(before)


def _pair(method: str = "wlp", reg: str = "l1") -> tuple[Solver, Solver]:
    """A solver that takes the fused step and one that never does (else the same)."""
    fused, plain = Solver(method, regularization=reg), Solver(method, regularization=reg)
    plain._fusable = False
    return fused, plain


def _same(a: SolveResult, b: SolveResult) -> bool:
    """Same status, counts, γ and verification; x, violations and weights within
    ``KERNEL_MATCH_RELATIVE``."""
    if (a.status, a.solves, a.kept_basis_solves, a.level_names, a.gammas, a.lp_size,
            a.verification) != (b.status, b.solves, b.kept_basis_solves, b.level_names, b.gammas,
                                b.lp_size, b.verification):  # fmt: skip
        return False
    if a.x is None or b.x is None:
        return a.x is None and b.x is None
    assert a.weights is not None and b.weights is not None
    hard = close([a.hard_violation], [b.hard_violation])
    return close(a.x, b.x) and close(a.violations, b.violations) and close(a.weights, b.weights) \
        and hard  # fmt: skip


def _dual_arm(steps: int):  # type: ignore[no-untyped-def]
    """The dual-arm preset's problems, stepped open loop with the unfused answers' x."""
    from taskstack.presets import load_preset
    from taskstack.stack.build import compile_stack

    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot)
    state = preset.initial_state_for(robot)
    ts = preset.stack.solver.ts
    for _ in range(steps):
        problem = stack.fill(state)
        v = yield problem
        state = replace(state, q=state.q + ts * v[: robot.nv], qdot_prev=v[: robot.nv],
                        t=state.t + ts)  # fmt: skip


@pytest.mark.parametrize(("method", "reg"), [("wlp", "l1"), ("wlp", "none"),
                                             ("wlp-adaptive", "l1")])  # fmt: skip
def test_a_dual_arm_sequence_answers_as_the_unfused_path(method: str, reg: str) -> None:
    """Over 120 dual-arm steps the fused solver answers what the unfused one does (adaptive
    WLP: verified alike), and its kernel answers most of them."""
    fused, plain = _pair(method, reg)
    seq = _dual_arm(120)
    problem = next(seq)
    try:
        while True:
            a, b = fused.solve(problem), plain.solve(problem)
            assert _same(a, b), (a.message, b.message)
            assert b.x is not None
            problem = seq.send(b.x)
    except StopIteration:
        pass
    assert isinstance(fused._fused, KeptWLPStep) and fused._fused.answered > 60
    proofs = [getattr(s.implementation, "basis_proofs", 0) for s in (fused, plain)]
    assert proofs[0] == proofs[1] and (method == "wlp" or proofs[0] > 0)


def _stacked(p: HierarchicalProblem) -> HierarchicalProblem:
    """``p`` with every relaxable row in one buffer, its levels views of it (as a control
    loop's problem is): refilled in place, it stays the same object."""
    A = np.vstack([lv.rows.A for lv in p.levels])
    lb = np.concatenate([lv.rows.lb for lv in p.levels])
    ub = np.concatenate([lv.rows.ub for lv in p.levels])
    levels, start = [], 0
    for lv in p.levels:
        sl = slice(start, start + lv.rows.m)
        levels.append(Level(lv.name, Rows(A[sl], lb[sl], ub[sl]), lv.gamma))
        start = sl.stop
    hard = Rows(p.hard.A.copy(), p.hard.lb.copy(), p.hard.ub.copy())
    return HierarchicalProblem(p.n, tuple(levels), hard, p.x_lb.copy(), p.x_ub.copy(),
                               stacked=Rows(A, lb, ub))  # fmt: skip


@pytest.mark.parametrize("method", ["wlp", "wlp-adaptive"])
@pytest.mark.parametrize("levels", [2, 3, 5])
def test_the_random_family_answers_as_the_unfused_path(levels: int, method: str) -> None:
    """One problem of the letter's family refilled in place, each step shaken off the first so
    that the kept basis holds on some steps and not on others, some with a rate box: the same
    answers either way, and (fixed γ) the kernel answers some of them."""
    rng = np.random.default_rng(7 + levels)
    p = _stacked(random_problem(levels, seed=levels, n=12, m=8, rank=6))
    assert p.stacked is not None
    A0, lb0, ub0 = (a.copy() for a in p.stacked)
    fused, plain = _pair(method)
    last = np.zeros(p.n)
    for step in range(24):
        size = 1e-3 * (step % 4)
        A, lb, ub = p.stacked
        A[:] = A0 + size * rng.normal(size=A0.shape) * (A0 != 0)
        shift = size * rng.normal(size=lb0.size)
        lb[:], ub[:] = lb0 + shift, ub0 + shift
        rate = None
        if step % 3 == 2:  # a rate box around the last answer (letter eq. 10)
            rate = RateBounds(last, np.full(p.n, -50.0), np.full(p.n, 50.0), 0.01)
        a, b = fused.solve(p, rate_bounds=rate), plain.solve(p, rate_bounds=rate)
        assert _same(a, b), (step, a.message, b.message)
        assert b.x is not None
        last = b.x
    assert isinstance(fused._fused, KeptWLPStep)
    assert method != "wlp" or fused._fused.answered > 0


def test_the_kernel_writes_the_lp_the_refresh_and_load_write() -> None:
    """After an answered fused step the compiled LP, its costs and bounds equal what the
    unfused refresh and load write for the same problem (norms to the named tolerance)."""
    fused, plain = _pair()
    seq = _dual_arm(30)
    problem = next(seq)
    for _ in range(29):
        a, b = fused.solve(problem), plain.solve(problem)
        problem = seq.send(b.x)
    a, b = fused.solve(problem), plain.solve(problem)
    assert a.kept_basis_solves == 1
    el_a, el_b = fused.compiled_lp, plain.compiled_lp
    assert isinstance(el_a, ElasticLP) and isinstance(el_b, ElasticLP)
    for u, v in zip(el_a.csr(), el_b.csr(), strict=True):
        assert close(u, v)
    for u, v in zip(el_a.bounds(), el_b.bounds(), strict=True):
        assert np.array_equal(np.isfinite(u), np.isfinite(v))
        assert close(np.where(np.isfinite(u), u, 0.0), np.where(np.isfinite(v), v, 0.0))
    assert close(el_a.slack_cost, el_b.slack_cost)
    assert close(el_a.soft_norms, el_b.soft_norms)
    lp_a, lp_b = fused.highs_lp, plain.highs_lp
    assert lp_a is not None and lp_b is not None and lp_b._model is not None
    assert lp_a._model is not None and close(lp_a._model.c, lp_b._model.c)


def test_a_hard_conflict_is_reported_as_the_unfused_path_does() -> None:
    """A step whose bounds cross (hard level infeasible from its bounds alone) is not answered
    by the kernel: both solvers report the same status and conflicting rows."""
    fused, plain = _pair()
    seq = _dual_arm(10)
    problem = next(seq)
    for _ in range(5):
        a, b = fused.solve(problem), plain.solve(problem)
        problem = seq.send(b.x)
    problem.x_lb[0], problem.x_ub[0] = 1.0, -1.0  # (the stack's own buffer, refilled next step)
    a, b = fused.solve(problem), plain.solve(problem)
    assert a.status == b.status != "optimal"
    assert a.infeasible_rows == b.infeasible_rows and a.x is None


def test_a_kept_basis_answer_sets_every_field() -> None:
    """``SolveResult._kept_basis_answer`` fills every field of the dataclass."""
    r = SolveResult._kept_basis_answer(("wlp", "l1"), np.zeros(2), ("a",), (0.0,), 0.0, 1e-6,
                                       2e-6, (1.0,), (200.0,), (1, 2, 3))  # fmt: skip
    assert set(r.__dict__) == {f.name for f in fields(SolveResult)}
    assert r.ok and r.kept_basis_solves == 1 and r.solves == 1


def test_the_step_keeps_its_factor_in_its_buffers() -> None:
    """An answered fused step leaves HiGHS's LP holding the factor the kernel wrote, whose
    row duals are the unfused check's within the named tolerance."""
    fused, plain = _pair()
    seq = _dual_arm(20)
    problem = next(seq)
    got = 0
    for _ in range(19):
        a, b = fused.solve(problem), plain.solve(problem)
        if a.kept_basis_solves and b.kept_basis_solves and isinstance(fused._fused, KeptWLPStep):
            lp_a, lp_b = fused.highs_lp, plain.highs_lp
            assert lp_a is not None and lp_b is not None
            ya, yb = lp_a.row_duals(), lp_b.row_duals()
            scale = 1.0 + float(np.abs(yb).max())
            assert np.all(np.abs(ya - yb) <= KERNEL_MATCH_RELATIVE * scale)
            got += 1
        problem = seq.send(b.x)
    assert got > 5
