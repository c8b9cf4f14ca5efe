"""Property: on random mink stacks the adapter's answer is lexicographically optimal.

The reference is built here, independently of the adapter: every task's ``compute_error`` and
``compute_jacobian`` (rows of non-zero cost), every limit's ``compute_qp_inequalities``, solved
by the sequential LP (SLP, one LP per level). The adapter (kept ``wlp-adaptive`` solver, a short
closed loop per example so its hot start is used) must match it level by level within the
project's LEVEL_MATCH tolerances (1e-5 + 1e-5·|v|; tighter ones count the reference's own noise:
a level left 7e-9 above its optimum by SLP moved the next one by 3e-5, measured). mink's weighted
answer misses the first level by far more (10 of 10 stacks below).
"""

from __future__ import annotations

import mink
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog
from taskstack import HierarchicalProblem, Level, Rows, Solver
from taskstack.hlp.compare import level_mismatch
from taskstack.integrations.mink import StrictIK

from tests.integrations.mink_scenes import configuration, joint_names, model, random_pose, random_q

SITES = ("left_tool", "right_tool", "left_flange", "right_flange")
STEPS = 3  # calls per example, one kept solver
PROPERTY = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _cost(rng: np.random.Generator, k: int) -> np.ndarray:
    kind = rng.integers(0, 3)
    c = np.ones(k) if kind == 0 else rng.uniform(0.1, 3.0, k)
    if kind == 2:  # a cost mask
        c[rng.random(k) < 0.4] = 0.0
        if not c.any():
            c[rng.integers(k)] = 1.0
    return c


# Distinct tasks only (no two tasks with the same rows and different targets: exact ties
# between levels make the lexicographic optimum numerically fragile, not wrong).
MENU = (
    [("frame", s) for s in SITES]
    + [("axis", s) for s in SITES[:2]]
    + [
        ("posture", ""),
        ("com", ""),
        ("relative", ""),
    ]
)


def _task(rng: np.random.Generator, cfg: mink.Configuration, kind: str, site: str) -> mink.Task:
    gain = float(rng.uniform(0.1, 1.0))
    if kind == "frame":
        c = _cost(rng, 6)
        t = mink.FrameTask(site, "site", position_cost=c[:3], orientation_cost=c[3:], gain=gain)
        t.set_target(random_pose(rng, cfg, site, float(rng.uniform(0.005, 0.4))))
    elif kind == "posture":
        t = mink.PostureTask(model(), cost=_cost(rng, model().nv), gain=gain)
        t.set_target(random_q(rng))
    elif kind == "com":
        t = mink.ComTask(cost=_cost(rng, 3), gain=gain)
        t.set_target(rng.uniform(-0.5, 0.5, 3) + np.array([0.0, 0.15, 0.5]))
    elif kind == "axis":
        t = mink.AxisAlignTask(site, "site", axis=rng.standard_normal(3), gain=gain)
        t.set_target(rng.standard_normal(3))
    else:
        c = _cost(rng, 6)
        t = mink.RelativeFrameTask(
            "left_tool",
            "site",
            "right_tool",
            "site",
            position_cost=c[:3],
            orientation_cost=c[3:],
            gain=gain,
        )
        t.set_target(mink.SE3.exp(0.3 * rng.standard_normal(6)))
    return t


def make_stack(seed: int, n_levels: int):
    """A random configuration, ``n_levels`` levels of 1–3 distinct tasks, random limits."""
    rng = np.random.default_rng(seed)
    cfg = configuration(random_q(rng))
    sizes = rng.integers(1, 4 if n_levels <= 2 else 3, n_levels)
    sizes = np.minimum(sizes, 1 + (len(MENU) - n_levels) // n_levels)
    picks = iter(rng.permutation(len(MENU))[: sizes.sum()])
    levels = [[_task(rng, cfg, *MENU[next(picks)]) for _ in range(m)] for m in sizes]
    names = joint_names()
    limited = [n for n in names if rng.random() < 0.7]
    limits: list[mink.Limit] = [
        mink.ConfigurationLimit(model(), gain=float(rng.uniform(0.5, 1.0))),
        mink.VelocityLimit(model(), {n: float(rng.uniform(0.3, 2.0)) for n in limited}),
    ]
    dt = float(rng.choice([0.005, 0.01, 0.02]))
    return cfg, levels, limits, dt


def reference(cfg: mink.Configuration, levels, limits, dt: float) -> HierarchicalProblem:
    """The hierarchy from mink's own calls (nothing of the adapter)."""
    lv = []
    for k, tasks in enumerate(levels):
        A, b = [], []
        for t in tasks:
            keep = np.asarray(t.cost) != 0.0
            A.append(t.compute_jacobian(cfg)[keep])
            b.append(-t.gain * t.compute_error(cfg)[keep])
        lv.append(Level(f"L{k}", Rows(np.vstack(A), np.concatenate(b), np.concatenate(b))))
    cons = [lim.compute_qp_inequalities(cfg, dt) for lim in limits]
    cons = [c for c in cons if not c.inactive]
    G = np.vstack([c.G for c in cons])
    h = np.concatenate([c.h for c in cons])
    return HierarchicalProblem(
        n=model().nv, levels=tuple(lv), hard=Rows(G, np.full(h.size, -np.inf), h)
    )


def independent_slp(problem: HierarchicalProblem, keep: float) -> np.ndarray | None:
    """Level values of a second sequential LP (scipy's HiGHS on the raw rows, tolerances 1e-10).

    Each level minimises its ℓ1 (slacks p, q ≥ 0: A Δq − p + q = b) with every higher level's
    slack sum kept at its optimum + ``keep``·(1 + |optimum|) (widened ×10, ×100 when an LP
    fails); the ℓ1 regularisation ``Δq = 0`` is last. None when an LP still fails.
    """
    n = problem.n
    blocks = [(lv.rows.A, lv.rows.lb) for lv in problem.levels] + [(np.eye(n), np.zeros(n))]
    G, h = problem.hard.A, problem.hard.ub
    vals: list[float] = []
    for k in range(len(blocks)):
        for widen in (1.0, 10.0, 100.0):  # as SLP: widen the keeps only when the LP fails
            value = _level_lp(n, blocks[: k + 1], G, h, vals, keep * widen)
            if value is not None:
                break
        else:
            return None
        vals.append(value)
    return np.array(vals)


def _level_lp(n: int, blocks, G, h, vals: list[float], keep: float) -> float | None:
    """min ℓ1 of the last block, the earlier ones kept at ``vals`` (+ keep·(1 + |v|))."""
    ms = [A.shape[0] for A, _ in blocks]
    ncol = n + 2 * sum(ms)
    A_eq = np.zeros((sum(ms), ncol))
    A_ub = [np.hstack([G, np.zeros((G.shape[0], ncol - n))])]
    b_ub = [h]
    c = np.zeros(ncol)
    r = 0
    for j, (A, _) in enumerate(blocks):
        m = A.shape[0]
        cols = slice(n + 2 * r, n + 2 * (r + m))
        A_eq[r : r + m, :n] = A
        A_eq[r : r + m, cols] = np.hstack([-np.eye(m), np.eye(m)])
        s = np.zeros(ncol)
        s[cols] = 1.0
        if j < len(blocks) - 1:
            A_ub.append(s[None])
            b_ub.append(np.array([vals[j] + keep * (1.0 + abs(vals[j]))]))
        else:
            c = s
        r += m
    res = linprog(
        c,
        A_ub=np.vstack(A_ub),
        b_ub=np.concatenate(b_ub),
        A_eq=A_eq,
        b_eq=np.concatenate([b for _, b in blocks]),
        bounds=[(None, None)] * n + [(0.0, None)] * (ncol - n),
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    return float(res.fun) if res.status == 0 else None


def check_step(problem: HierarchicalProblem, dq: np.ndarray) -> str:
    """``"match"`` (SLP agrees), ``"ill-posed"`` (skipped) or raises AssertionError.

    On a mismatch with SLP a second SLP is solved twice, keeping each level to 1e-10 and to
    1e-8 of its optimum. The answer must match it, except at a level whose optimum the two
    keeps already move beyond LEVEL_MATCH (near a kinematic singularity, measured: a level left
    2e-8 high buys 3e-3 in the next, σ_min ~ 1e-6): there every exact method, SLP included,
    agrees only to the LP tolerance times that gain, and that level is not judged. The first
    level never is excused.
    """
    got = [*problem.violations(dq), float(np.abs(dq).sum())]
    ref = Solver("slp", regularization="l1").solve(problem)
    assert ref.ok, ref.message
    if level_mismatch(got, ref.violations) is None:
        return "match"
    tight, loose = independent_slp(problem, 1e-10), independent_slp(problem, 1e-8)
    assert tight is not None and loose is not None, "second SLP failed"
    bad = level_mismatch(got, tight)
    if bad is None:
        return "match"
    undetermined = level_mismatch(loose, tight)
    if undetermined is not None and undetermined <= bad:
        return "ill-posed"
    raise AssertionError(f"level {bad}: {got} vs SLP {list(ref.violations)}, second SLP {tight}")


@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), n_levels=st.integers(1, 4))
def test_adapter_is_lexicographically_optimal(seed: int, n_levels: int) -> None:
    cfg, levels, limits, dt = make_stack(seed, n_levels)
    # Kept across the steps (hot start).
    solver = Solver("wlp-adaptive", regularization="l1")
    ik = StrictIK(levels, limits=limits, solver=solver)
    for _ in range(STEPS):
        problem = reference(cfg, levels, limits, dt)
        sol = ik.solve(cfg, dt)
        assert sol.ok and sol.dq is not None, (sol.status, sol.result.message)
        event(check_step(problem, sol.dq))
        np.testing.assert_allclose(
            sol.violations, problem.violations(sol.dq), rtol=1e-7, atol=1e-10
        )
        assert problem.hard_violation(sol.dq) <= 1e-9
        cfg.integrate_inplace(sol.v, dt)


def test_kept_default_solver_is_exact_on_a_changed_problem() -> None:
    """A reproducer of the adaptive shortcut that skipped its checks on an unchanged active
    set: step 1 came back with its only level 3 % above the optimum (0.035420 vs SLP
    0.035313). Every call is checked now."""
    cfg, levels, limits, dt = make_stack(219605097, 1)
    ik = StrictIK(levels, limits=limits)
    for _ in range(STEPS):
        problem = reference(cfg, levels, limits, dt)
        sol = ik.solve(cfg, dt)
        assert sol.dq is not None
        assert check_step(problem, sol.dq) == "match"
        cfg.integrate_inplace(sol.v, dt)


def test_weighted_mink_is_not_lexicographically_optimal_here() -> None:
    """The check above can fail: mink's weighted answer on such stacks misses the first level."""
    for seed in range(10):
        cfg, levels, limits, dt = make_stack(seed, 3)
        problem = reference(cfg, levels, limits, dt)
        flat = [t for lv in levels for t in lv]
        dq = mink.solve_ik(cfg, flat, dt, solver="daqp", limits=limits) * dt
        ref = Solver("slp", regularization="l1").solve(problem)
        got = [*problem.violations(dq), float(np.abs(dq).sum())]
        assert level_mismatch(got, ref.violations) == 0, seed
        with pytest.raises(AssertionError, match="level 0"):
            check_step(problem, dq)


@pytest.mark.parametrize("factor", ["highs", "refactored"])
@pytest.mark.parametrize(
    ("seed", "n_levels"), [(18, 2), (1, 4), (9, 3), (1830, 2), (1722, 3), (1779, 4)]
)
def test_basis_proofs_with_a_violated_level_above_stay_exact(
    seed: int, n_levels: int, factor: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Stacks where adaptive WLP proves a level from its basis with a violated level above
    (tasks/hlp/methods/basis_proof.py); every proof is confirmed by its check LP, after a HiGHS
    run on HiGHS's own factor or on its basis refactored as a kept one (each level one at a
    time). Two false proofs were found here: a tolerance scaled by that level's multiplier λ
    (level 2 left 8e-7 above its optimum at seed 18), and the duals of c_i + λ c_k combined
    from the two levels' instead of solved afresh (λ ≈ 2e14 magnified their rounding: 1.6e-4
    at seed 1830)."""
    import functools

    from taskstack.hlp.methods import adaptive, basis_proof, highs_basis

    from tests.hlp.test_basis_proof import check_lp_optimum

    monkeypatch.setattr(
        adaptive,
        "highs_basis_proves_levels",
        (lambda *args: None) if factor == "highs"
        else functools.partial(highs_basis.highs_basis_proves_levels, batched=False),
    )  # fmt: skip

    proved = []

    def confirmed(el, basic, btran, z, i, v, margins, kept=None, weights=None):  # type: ignore[no-untyped-def]
        ok = basis_proof.basis_proves_level(
            el, basic, btran, z, i, v, margins, kept=kept, weights=weights
        )
        if ok:
            proved.append(kept is not None)
            assert check_lp_optimum(el, i, v) >= v[i] - margins[i]
        return ok

    monkeypatch.setattr(adaptive, "basis_proves_level", confirmed)
    cfg, levels, limits, dt = make_stack(seed, n_levels)
    ik = StrictIK(levels, limits=limits, solver=Solver("wlp-adaptive", regularization="l1"))
    for _ in range(STEPS):
        problem = reference(cfg, levels, limits, dt)
        sol = ik.solve(cfg, dt)
        assert sol.ok and sol.dq is not None
        assert check_step(problem, sol.dq) in ("match", "ill-posed")
        cfg.integrate_inplace(sol.v, dt)
    assert proved
