"""The solver's compiled kernels (tasks/hlp/kernels) against the numpy path they replace.

The LP a refresh writes must be the numpy path's bit for bit; the kept-basis check, its dual
solves and the reported violations within ``KERNEL_MATCH_RELATIVE``; whole solves on a dual-arm
sequence and on the random family give the same answers either way.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.hlp.backends.kept_basis import KeptBasis
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Regularization
from taskstack.hlp.solver import Solver
from taskstack.tolerances import KERNEL_MATCH_RELATIVE

from tests.hlp.test_kept_basis import perturbed, random_lp


@pytest.fixture
def numpy_path() -> Iterator[None]:
    """Restores the kernels' switch after a test that flips it."""
    before = kernels.enabled()
    yield
    kernels.set_enabled(before)


def close(a: np.ndarray, b: np.ndarray) -> bool:
    """``a`` and ``b`` agree to ``KERNEL_MATCH_RELATIVE`` (relative to 1 + their size)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = 1.0 + max(float(np.abs(a).max(initial=0.0)), float(np.abs(b).max(initial=0.0)))
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= KERNEL_MATCH_RELATIVE * scale))


def both(fn, *args, **kwargs):  # type: ignore[no-untyped-def]
    """``fn`` run with the kernels, then with the numpy path."""
    kernels.set_enabled(True)
    with_kernels = fn(*args, **kwargs)
    kernels.set_enabled(False)
    return with_kernels, fn(*args, **kwargs)


def test_the_switch_selects_the_path(numpy_path: None) -> None:
    """``set_enabled(False)`` makes ``compiled()`` None; True loads the kernels' module."""
    kernels.set_enabled(False)
    assert kernels.compiled() is None
    kernels.set_enabled(True)
    assert kernels.compiled() is not None
    assert kernels.warm_up() >= 0.0


def test_the_check_and_its_duals_match_the_numpy_path(numpy_path: None) -> None:
    """On LPs perturbed off an optimal basis: the same verdict, point, duals and reduced costs;
    the kernel's factor serves LAPACK's solves (the shared getrf form) and the reverse."""
    from scipy.linalg import lapack

    rng = np.random.default_rng(7)
    verdicts = {True: 0, False: 0}
    for _ in range(60):
        base = random_lp(rng)
        from taskstack.hlp.backends.highs import HighsLP

        lp = HighsLP(check_basis=False)
        lp.load(base)
        assert lp.solve().z is not None
        basis = lp.basis()
        kept = KeptBasis(np.array(basis.col_status, dtype=np.int8),
                         np.array(basis.row_status, dtype=np.int8))  # fmt: skip
        model = perturbed(base, rng, float(rng.choice([1e-6, 1e-3, 0.1])))
        lb = np.concatenate([model.col_lb, model.row_lb])
        ub = np.concatenate([model.col_ub, model.row_ub])
        k_res, n_res = both(kept.check, model.A.copy(), model.c, lb, ub)
        assert (k_res is None) == (n_res is None)
        verdicts[k_res is not None] += 1
        if k_res is None:
            continue
        assert close(k_res.z, n_res.z) and close(k_res.y, n_res.y)
        assert np.array_equal(k_res.open_sign, n_res.open_sign)
        assert abs(k_res.objective - n_res.objective) <= KERNEL_MATCH_RELATIVE * (
            1.0 + abs(n_res.objective)
        )
        rhs = rng.normal(size=kept.basic_cols.size)
        x_k, _ = lapack.dgetrs(k_res.lu, k_res.piv, rhs)
        x_n, _ = lapack.dgetrs(n_res.lu, n_res.piv, rhs)
        assert close(x_k, x_n)
        g = np.zeros(model.c.size)
        g[rng.integers(0, g.size, 3)] = 1.0
        d_k, d_n = both(_column_duals, kept, model.A, n_res, g)
        assert (d_k is None) == (d_n is None)
        if d_k is not None:
            assert close(d_k, d_n)
    assert verdicts[True] and verdicts[False]  # both outcomes were compared


def _column_duals(kept: KeptBasis, A: np.ndarray, factor, g: np.ndarray):  # type: ignore[no-untyped-def]
    return kept.column_duals(A, factor, g.copy(), 1e-6)  # (its gc is overwritten)


def _lp_numbers(el: ElasticLP) -> list[np.ndarray]:
    lb, ub = el.bounds()
    st = el.stats
    return [el.entries()[0].copy(), lb.copy(), ub.copy(), el.slack_cost.copy(),
            el.soft_norms.copy(), np.array(st.norm_sum), np.array(st.norm_min)]  # fmt: skip


@pytest.mark.parametrize("levels", [2, 3, 5])
def test_a_refresh_writes_the_numpy_paths_lp_bit_for_bit(numpy_path: None, levels: int) -> None:
    """Every number of the refreshed LP (entries, bounds, slack costs, level statistics)
    equals the numpy path's exactly, for problems of the random family refreshed in turn."""
    rng = np.random.default_rng(levels)
    first = random_problem(levels, seed=levels, n=12, m=8, rank=6)
    el_k, el_n = both(ElasticLP, first, regularization=Regularization.L1)
    for step in range(8):
        p = _shaken(first, rng, 0.01 * step)
        kernels.set_enabled(True)
        assert el_k.refresh(p)
        kernels.set_enabled(False)
        assert el_n.refresh(p)
        for a, b in zip(_lp_numbers(el_k), _lp_numbers(el_n), strict=True):
            assert np.array_equal(a, b, equal_nan=True)


def _shaken(p: HierarchicalProblem, rng: np.random.Generator, size: float) -> HierarchicalProblem:
    """``p`` with its rows' non-zeros and finite bounds moved by up to ``size`` (same pattern)."""

    def move(r: Rows) -> Rows:
        A = r.A + size * rng.normal(size=r.A.shape) * (r.A != 0)
        shift = size * rng.normal(size=r.lb.size)
        return Rows(A, r.lb + shift, r.ub + shift)

    levels = tuple(Level(lv.name, move(lv.rows), lv.gamma) for lv in p.levels)
    return HierarchicalProblem(p.n, levels, move(p.hard), p.x_lb, p.x_ub)


def test_report_values_match_violations_and_the_hard_level(numpy_path: None) -> None:
    """The compiled report (rows without a direction included) gives ``violations_at`` and
    ``hard_violation_at`` to tolerance, and says when ``x`` is not finite."""
    rng = np.random.default_rng(3)
    base = random_problem(3, seed=3, n=10, m=6, rank=5)
    zero = base.levels[1].rows.A.copy()
    zero[0] = 0.0  # a row with no direction: a constant violation
    lv1 = Rows(zero, base.levels[1].rows.lb - 5.0, base.levels[1].rows.ub - 5.0)
    levels = (base.levels[0], Level(base.levels[1].name, lv1))
    p = HierarchicalProblem(base.n, levels, base.hard, base.x_lb, base.x_ub)
    kernels.set_enabled(False)
    el = ElasticLP(p, regularization=Regularization.L1)
    kernels.set_enabled(True)
    for _ in range(10):
        x = rng.normal(size=p.n)
        ok, viol, hard = el.report_values(x, True)
        assert ok
        assert close(viol, el.violations_at(x))
        assert close([hard], [el.hard_violation_at(x)])
    x[2] = np.nan
    assert not el.report_values(x, True)[0]
    kernels.set_enabled(False)
    assert el.report_values(x, True) is None


def _same_answer(a: SolveResult, b: SolveResult) -> bool:
    if a.status != b.status or (a.x is None) != (b.x is None):
        return False
    return a.x is None or (close(a.x, b.x) and close(a.violations, b.violations))


@pytest.mark.parametrize(("method", "reg"), [("wlp", "l1"), ("wlp-adaptive", "l1"),
                                             ("hqp", "l2"), ("slp", "l1")])  # fmt: skip
def test_a_dual_arm_sequence_solves_the_same_either_way(
    numpy_path: None, method: str, reg: str
) -> None:
    """The dual-arm preset stepped open loop (q integrated from the numpy path's x): the
    kernels' solver and the numpy path's give the same answers, and the kept basis answers
    both."""
    from taskstack.presets import load_preset
    from taskstack.stack.build import compile_stack

    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot)
    state = preset.initial_state_for(robot)
    ts = preset.stack.solver.ts
    fast, ref = Solver(method, regularization=reg), Solver(method, regularization=reg)
    kept = 0
    for _ in range(60):
        problem = stack.fill(state)
        kernels.set_enabled(True)
        a = fast.solve(problem)
        kernels.set_enabled(False)
        b = ref.solve(problem)
        assert _same_answer(a, b), (a.message, b.message)
        kept += a.kept_basis_solves
        assert b.x is not None
        v = b.x[: robot.nv]
        state = replace(state, q=state.q + ts * v, qdot_prev=v, t=state.t + ts)
    assert method == "hqp" or kept > 0


@pytest.mark.parametrize("levels", [2, 3, 4, 6])
def test_the_random_family_solves_the_same_either_way(numpy_path: None, levels: int) -> None:
    """Sequences of the letter's random family, each problem shaken off the last (the kept
    basis mostly holds, sometimes not): wlp-adaptive, wlp and slp answer alike either way."""
    rng = np.random.default_rng(100 + levels)
    first = random_problem(levels, seed=levels, n=12, m=8, rank=6)
    for method in ("wlp-adaptive", "wlp", "slp"):
        fast, ref = Solver(method, regularization="l1"), Solver(method, regularization="l1")
        for step in range(10):
            p = _shaken(first, rng, 1e-3 * (step % 4))
            kernels.set_enabled(True)
            a = fast.solve(p)
            kernels.set_enabled(False)
            b = ref.solve(p)
            assert _same_answer(a, b), (method, step, a.message, b.message)


@pytest.mark.parametrize("reg", ["none", "l2"])
def test_hqp_fills_daqps_arrays_bit_for_bit(numpy_path: None, reg: str) -> None:
    """hqp's hierarchy arrays (matrix, bounds, sense), with a short row moved to the hard part
    and with the ℓ2 damping rows, equal the numpy path's exactly, step after step."""
    rng = np.random.default_rng(11)
    base = random_problem(3, seed=11, n=10, m=6, rank=5)
    small = base.levels[0].rows
    A = small.A.copy()
    A[1] *= 1e-4  # far below its level's largest row: a short row (a residual variable)
    levels = (Level(base.levels[0].name, Rows(A, small.lb, small.ub)), *base.levels[1:])
    first = HierarchicalProblem(base.n, levels, base.hard, base.x_lb, base.x_ub)
    fast, ref = Solver("hqp", regularization=reg), Solver("hqp", regularization=reg)
    for step in range(4):
        p = _shaken(first, rng, 1e-3 * step)
        kernels.set_enabled(True)
        fast.solve(p)
        kernels.set_enabled(False)
        ref.solve(p)
        h_k = fast.implementation._layout.h  # type: ignore[attr-defined]
        h_n = ref.implementation._layout.h  # type: ignore[attr-defined]
        for a, b in ((h_k.A, h_n.A), (h_k.lower, h_n.lower), (h_k.upper, h_n.upper),
                     (h_k.sense, h_n.sense)):  # fmt: skip
            assert np.array_equal(a, b)
    assert fast.implementation._layout._idx.size  # type: ignore[attr-defined]


def test_a_one_shot_solve_imports_no_numba_and_a_second_call_loads_the_kernels() -> None:
    """numba (~0.5 s to import and load) is paid by solvers called again, not by one solve."""
    import os
    import subprocess
    import sys

    code = (
        "import sys\nfrom taskstack import HierarchicalProblem, Level, Rows, Solver\n"
        "p = HierarchicalProblem.build(2, [Level('a', Rows([[1, 0]], [0.5], [0.5]))])\n"
        "s = Solver('wlp')\nassert s.solve(p).ok\nprint('numba' in sys.modules)\n"
        "assert s.solve(p).ok\nprint('numba' in sys.modules)\n"
    )
    env = {**os.environ, "TASKSTACK_KERNELS": "auto"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=120, env=env)  # fmt: skip
    assert done.stdout.split() == ["False", "True"]
    env["TASKSTACK_KERNELS"] = "numba"  # from the first solve on
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=120, env=env)  # fmt: skip
    assert done.stdout.split() == ["True", "True"]


def test_a_result_of_its_fields_is_the_constructors() -> None:
    """``SolveResult._of`` makes the same (equal, frozen) result, and names a missing field."""
    from dataclasses import FrozenInstanceError

    from taskstack.hlp.result import Status

    kw = dict(status=Status.OPTIMAL, method="wlp", regularization="l1", x=None,
              level_names=("a",), violations=(0.0,), hard_violation=0.0, solves=1,
              iterations=0, solver_time_s=0.0, wall_time_s=0.0, weights=None, gammas=None,
              verification=None, infeasible_rows=(), lp_size=None, message="",
              kept_basis_solves=0)  # fmt: skip
    made = SolveResult._of(**kw)
    assert made == SolveResult(**kw) and made.extra == {}
    with pytest.raises(FrozenInstanceError):
        made.solves = 2  # type: ignore[misc]
    del kw["message"]
    with pytest.raises(TypeError, match="message"):
        SolveResult._of(**kw)


def _dual_arm_problems(steps: int) -> list[HierarchicalProblem]:
    """``steps`` dual-arm problems stepped open loop with wlp-adaptive's x (copies)."""
    from copy import deepcopy

    from taskstack.presets import load_preset
    from taskstack.stack.build import compile_stack

    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot)
    state = preset.initial_state_for(robot)
    ts = preset.stack.solver.ts
    solver, out = Solver("wlp-adaptive", regularization="l1"), []
    for _ in range(steps):
        problem = stack.fill(state)
        out.append(deepcopy(problem))
        x = solver.solve(problem).x
        assert x is not None
        v = x[: robot.nv]
        state = replace(state, q=state.q + ts * v, qdot_prev=v, t=state.t + ts)
    return out


def test_adaptives_batched_proofs_equal_the_level_by_level_ones(
    numpy_path: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """wlp-adaptive with its checks proved in one kernel call and with every level through
    ``basis_proves_level``: the same answers, the same proofs and check LPs."""
    from taskstack.hlp.methods import adaptive

    kernels.set_enabled(True)
    problems = _dual_arm_problems(60)

    def run() -> tuple[list[np.ndarray], int, int]:
        s = Solver("wlp-adaptive", regularization="l1")
        xs = [s.solve(p).x for p in problems]
        impl = s.implementation
        return xs, impl.basis_proofs, impl.check_solves  # type: ignore[attr-defined]

    batched = run()
    monkeypatch.setattr(adaptive, "kept_basis_proves_levels", lambda *args: None)
    by_level = run()
    assert batched[1:] == by_level[1:] and batched[1] > 0
    assert all(np.array_equal(a, b) for a, b in zip(batched[0], by_level[0], strict=True))


def test_a_control_loop_calls_each_kernel_with_warm_ups_signature_only() -> None:
    """After ``warm_up``, a dual-arm run of the loop's methods adds no signature to any kernel
    (another one would be a compile in the middle of the loop)."""
    import os
    import subprocess
    import sys

    code = (
        "from dataclasses import replace\nfrom taskstack.hlp import kernels\n"
        "from taskstack.hlp.kernels import _hqp_refresh, _lp, _wlp\n"
        "from taskstack.hlp.solver import Solver\n"
        "from taskstack.presets import load_preset\n"
        "from taskstack.stack.build import compile_stack\n"
        "kernels.warm_up()\nall_ = (*_lp.KERNELS, *_wlp.KERNELS, *_hqp_refresh.KERNELS)\n"
        "warm = {k.__name__: len(k.signatures) for k in all_}\n"
        "preset = load_preset('dual_arm_assembly')\nrobot = preset.make_robot()\n"
        "stack = compile_stack(preset.stack, robot)\n"
        "for m, r in (('wlp', 'l1'), ('wlp-adaptive', 'l1'), ('hqp', 'l2'), ('wlp', 'l2')):\n"
        "    s, state = Solver(m, regularization=r), preset.initial_state_for(robot)\n"
        "    for _ in range(40):\n"
        "        x = s.solve(stack.fill(state)).x[: robot.nv]\n"
        "        state = replace(state, q=state.q + 0.005 * x, qdot_prev=x)\n"
        "print(warm == {k.__name__: len(k.signatures) for k in all_}, set(warm.values()))"
    )
    env = {**os.environ, "TASKSTACK_KERNELS": "numba"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=300, env=env)  # fmt: skip
    assert done.stdout.split()[-2:] == ["True", "{1}"], done.stdout
