"""hqp's compiled refresh and its measured report against the numpy path they replace.

Without the LP's numbers (``ElasticLP(lp_values=False)``) the refresh is one kernel on numpy's
row norms, so the folded box, the unit hard rows and the soft norms must be the numpy path's bit
for bit (and DAQP's answer with them); the result's violations come from hqp's kernel at its
answer and agree with the numpy report to ``KERNEL_MATCH_RELATIVE``, on the dual-arm preset and
on the letter's random family.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import fields, replace

import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.hard import HardInfeasible
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import SolveResult, Status, Verification
from taskstack.hlp.settings import RateBounds
from taskstack.hlp.solver import Solver

from tests.hlp.test_kernels import close


@pytest.fixture
def restore_switch() -> Iterator[None]:
    """The kernels loaded; their switch restored after a test that flips it."""
    before = kernels.enabled()
    kernels.set_enabled(True)
    kernels.warm_up()
    yield
    kernels.set_enabled(before)


class _Counted:
    """Counts the calls of an ``ElasticLP`` method (the numpy path's pieces)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch, name: str) -> None:
        self.calls = 0
        inner = getattr(ElasticLP, name)

        def counted(*args: object, **kwargs: object) -> object:
            self.calls += 1
            return inner(*args, **kwargs)

        monkeypatch.setattr(ElasticLP, name, counted)


def _stacked(p: HierarchicalProblem, hard: Rows | None = None) -> HierarchicalProblem:
    """``p`` with its soft rows also in one buffer (as a control loop's builder gives them)."""
    A = np.ascontiguousarray(np.vstack([lv.rows.A for lv in p.levels]))
    lb = np.concatenate([lv.rows.lb for lv in p.levels])
    ub = np.concatenate([lv.rows.ub for lv in p.levels])
    return HierarchicalProblem(p.n, p.levels, p.hard if hard is None else hard, p.x_lb, p.x_ub,
                               stacked=Rows(A, lb, ub))  # fmt: skip


def _with_hard(p: HierarchicalProblem, rng: np.random.Generator) -> HierarchicalProblem:
    """``p`` whose hard level also has a singleton row, an all-zero row and a multi-entry
    row, all met at x = 0."""
    n = p.n
    single = np.zeros(n)
    single[1] = -2.0
    multi = rng.normal(size=n)
    A = np.vstack([p.hard.A, single, np.zeros(n), multi])
    lb = np.concatenate([p.hard.lb, [-3.0, -1.0, -np.inf]])
    ub = np.concatenate([p.hard.ub, [4.0, 1.0, 5.0]])
    return _stacked(p, Rows(A, lb, ub))


def _state(el: ElasticLP) -> list[np.ndarray]:
    """What hqp reads of a refreshed plan (folded box, unit hard rows, soft norms, the
    zero rows' constant)."""
    hard = el.hard_rows_shared()
    return [el.x_lb.copy(), el.x_ub.copy(), hard.A.copy(), hard.lb.copy(), hard.ub.copy(),
            np.asarray(el.soft_norms).copy(), np.asarray(el.zero_row_violation).copy()]  # fmt: skip


def test_the_refresh_writes_the_numpy_paths_numbers_bit_for_bit(
    restore_switch: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Random problems with singleton, all-zero and multi-entry hard rows, with and without a
    rate box, and a soft row losing its direction: the compiled refresh leaves the plan as
    the numpy refresh does, to the bit, and numpy's fold runs only for the unusual steps."""
    rng = np.random.default_rng(7)
    fold = _Counted(monkeypatch, "_fold")
    for levels in (2, 3, 4):
        base = _with_hard(random_problem(levels, seed=levels, n=9, m=6, rank=5), rng)
        fast = ElasticLP(base, regularization="l2", lp_values=False)
        ref = ElasticLP(base, regularization="l2", lp_values=False)
        for step in range(6):
            p = base
            if step == 3:  # a soft row without direction this step
                st = base.stacked
                assert st is not None
                A = st.A.copy()
                A[0] = 0.0
                p = replace(base, stacked=Rows(A, st.lb, st.ub))
            rate = None if step % 2 else RateBounds(np.zeros(p.n), -np.ones(p.n), np.ones(p.n),
                                                    0.5 + step)  # fmt: skip
            kernels.set_enabled(True)
            fold.calls = 0
            assert fast.refresh(p, rate)
            assert fold.calls == 0  # the kernel refreshed it
            kernels.set_enabled(False)
            assert ref.refresh(p, rate)
            for a, b in zip(_state(fast), _state(ref), strict=True):
                assert a.tobytes() == b.tobytes(), (levels, step)
            assert (fast._keep is None) == (ref._keep is None) == (step != 3)


def test_unusual_steps_take_numpy_refresh_and_say_what(restore_switch: None) -> None:
    """An entry off the hard pattern, crossing bounds and a contradictory all-zero hard row:
    with the kernels the refresh answers as numpy's does (False, or the same error)."""
    rng = np.random.default_rng(8)
    base = _with_hard(random_problem(3, seed=3, n=9, m=6, rank=5), rng)
    hard = base.hard
    off = hard.A.copy()
    off[-2, 0] = 1.0  # the all-zero row gains an entry
    zero_lb = hard.lb.copy()
    zero_lb[-2] = 0.5  # 0 ≥ 0.5: contradictory
    crossed_lb = base.x_lb.copy()
    crossed_lb[0] = base.x_ub[0] + 1.0
    cases = [
        replace(base, hard=Rows(off, hard.lb, hard.ub)),
        replace(base, hard=Rows(hard.A, zero_lb, hard.ub)),
        replace(base, x_lb=crossed_lb),
    ]
    for p in cases:
        got = []
        for on in (True, False):
            kernels.set_enabled(on)
            el = ElasticLP(base, regularization="l2", lp_values=False)
            try:
                got.append(el.refresh(p))
            except HardInfeasible as err:
                got.append(str(err))
        assert got[0] == got[1] and got[0] is not True, got


def _dual_arm(steps: int) -> Iterator[HierarchicalProblem]:
    """The dual-arm preset's problems, stepped open loop with the sent answers' x."""
    from taskstack.presets import load_preset
    from taskstack.stack.build import compile_stack

    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot)
    state = preset.initial_state_for(robot)
    ts = preset.stack.solver.ts
    for _ in range(steps):
        v = yield stack.fill(state)
        state = replace(state, q=state.q + ts * v[: robot.nv], qdot_prev=v[: robot.nv],
                        t=state.t + ts)  # fmt: skip


def _alike(a: SolveResult, b: SolveResult) -> bool:
    """Same status, counts, verification and x (bit for bit: DAQP gets the same arrays);
    violations and hard violation within ``KERNEL_MATCH_RELATIVE``."""
    if (a.status, a.solves, a.level_names, a.verification, a.lp_size) != (
        b.status, b.solves, b.level_names, b.verification, b.lp_size
    ):  # fmt: skip
        return False
    if a.x is None or b.x is None:
        return a.x is None and b.x is None
    return (np.array_equal(a.x, b.x) and close(a.violations, b.violations)
            and close([a.hard_violation], [b.hard_violation]))  # fmt: skip


@pytest.mark.parametrize("reg", ["l2", "l1", "none"])
def test_a_dual_arm_sequence_reports_as_the_numpy_path(
    restore_switch: None, monkeypatch: pytest.MonkeyPatch, reg: str
) -> None:
    """60 dual-arm steps: hqp with the kernels answers what the numpy path does, and its
    kernel measured the report of most of them (no numpy report for those)."""
    report = _Counted(monkeypatch, "report_values")
    fast, ref = Solver("hqp", regularization=reg), Solver("hqp", regularization=reg)
    steps = _dual_arm(60)
    problem = next(steps)
    measured = 0
    try:
        while True:
            kernels.set_enabled(True)
            before = report.calls
            a = fast.solve(problem)
            measured += report.calls == before and a.ok
            kernels.set_enabled(False)
            b = ref.solve(problem)
            assert _alike(a, b), (a.message, b.message)
            assert b.x is not None
            problem = steps.send(b.x)
    except StopIteration:
        pass
    assert measured >= 50


def _shaken(p: HierarchicalProblem, rng: np.random.Generator, size: float) -> HierarchicalProblem:
    """``p`` with its soft rows' non-zeros and finite bounds moved by up to ``size``."""

    def move(r: Rows) -> Rows:
        shift = size * rng.normal(size=r.lb.size)
        return Rows(r.A + size * rng.normal(size=r.A.shape) * (r.A != 0), r.lb + shift,
                    r.ub + shift)  # fmt: skip

    levels = tuple(Level(lv.name, move(lv.rows), lv.gamma) for lv in p.levels)
    return _stacked(replace(p, levels=levels, stacked=None), p.hard)


@pytest.mark.parametrize("levels", [2, 3, 4, 6])
def test_the_random_family_reports_as_the_numpy_path(restore_switch: None, levels: int) -> None:
    """Shaken sequences of the letter's random family, hard rows of every kind: the same
    answers either way, with the kernels' report within tolerance of numpy's."""
    rng = np.random.default_rng(200 + levels)
    first = _with_hard(random_problem(levels, seed=levels, n=12, m=8, rank=6), rng)
    for reg in ("l2", "none"):
        fast, ref = Solver("hqp", regularization=reg), Solver("hqp", regularization=reg)
        for step in range(8):
            p = _shaken(first, rng, 1e-3 * (step % 4))
            kernels.set_enabled(True)
            a = fast.solve(p)
            kernels.set_enabled(False)
            b = ref.solve(p)
            assert _alike(a, b), (reg, step, a.message, b.message)


def test_a_measured_answer_is_the_result_of_makes() -> None:
    """``SolveResult._measured_answer`` sets every field as ``_of`` does with them."""
    x = np.arange(3.0)
    a = SolveResult._measured_answer(
        ("hqp", "l2"),
        x,
        ("a", "regularization"),
        (0.5, 1.0),
        1e-9,
        2,
        7,
        1e-5,
        2e-5,
        Verification.VERIFIED,
        (1, 2, 3),
        "m",
        0,
    )
    b = SolveResult._of(status=Status.OPTIMAL, method="hqp", regularization="l2", x=x,
                        level_names=("a", "regularization"), violations=(0.5, 1.0),
                        hard_violation=1e-9, solves=2, iterations=7, solver_time_s=1e-5,
                        wall_time_s=2e-5, weights=None, gammas=None,
                        verification=Verification.VERIFIED, infeasible_rows=(),
                        lp_size=(1, 2, 3), message="m", kept_basis_solves=0)  # fmt: skip
    for f in fields(SolveResult):
        assert getattr(a, f.name) is getattr(b, f.name) or getattr(a, f.name) == getattr(
            b, f.name
        ), f.name
