"""The ℓ2 step is *the* minimum-norm point of the lexicographic optimal set.

The reference is independent of the code under test in formulation, algorithm and solver:

* the lexicographic optima ``v_k*`` come from SLP (HiGHS, the project's reference);
* the optimal set is written in x alone, without slacks: ``v_k(x) = Σ_j dist(a_j·x, [l_j, u_j])``
  is the maximum of ``∏_j (1 + #finite sides of row j)`` linear forms, so ``v_k(x) ≤ v_k*`` is
  that many half-spaces (all of them, not a working set: tiny levels keep this small);
* ``min ½ xᵀQx`` over that polyhedron is a least-distance program, solved by Lawson and
  Hanson's LDP algorithm through ``scipy.optimize.nnls`` (an exact finite active-set NNLS,
  not the dual active-set of DAQP nor ProxSuite's augmented Lagrangian). Its answer is
  certified here by the KKT conditions, and the sets are kept at ``v_k*`` exactly.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import nnls
from taskstack.benchmarks.hotstart import Q0, Family, step_problem
from taskstack.hlp.backends.qp import QP_BACKENDS, make_qp
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Tally
from taskstack.hlp.methods.l2 import l2_step
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.random_family import make_hierarchy
from taskstack.hlp.solver import solve

X_TOL = 1e-6  # the ℓ2 answer equals the minimum-norm point to 1e-6 in x


# ---------------------------------------------------------------- the reference
def level_cuts(rows: Rows, vmax: float) -> tuple[np.ndarray, np.ndarray]:
    """``G x ≥ h`` equivalent to ``Σ_j dist(a_j·x, [l_j, u_j]) ≤ vmax`` (all pieces)."""
    A, lb, ub = rows
    keep = np.linalg.norm(A, axis=1) > 1e-12
    pieces = []
    for a, lo, hi in zip(A[keep], lb[keep], ub[keep], strict=True):
        opts = [(np.zeros_like(a), 0.0)]  # the row met: distance ≥ 0
        if np.isfinite(lo):
            opts.append((-a, lo))  # below: lo − a·x
        if np.isfinite(hi):
            opts.append((a, -hi))  # above: a·x − hi
        pieces.append(opts)
    G, h = [], []
    for combo in itertools.product(*pieces):
        g = sum(c[0] for c in combo)
        c = sum(c[1] for c in combo)
        G.append(-g)  # g·x + c ≤ vmax  ⇔  −g·x ≥ c − vmax
        h.append(c - vmax)
    return np.array(G).reshape(-1, A.shape[1]), np.array(h)


def lawson_hanson_ldp(G: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``min ‖y‖ s.t. G y ≥ h`` (Lawson & Hanson, Solving Least Squares Problems, ch. 23)."""
    m, n = G.shape
    E = np.vstack([G.T, h[None, :]])
    f = np.zeros(n + 1)
    f[-1] = 1.0
    u, _ = nnls(E, f, maxiter=50 * max(m, 1))
    r = E @ u - f
    assert np.linalg.norm(r) > 1e-12, "the reference set is empty"
    return -r[:n] / r[n]


def _reference(p: HierarchicalProblem, optima: np.ndarray, Q: np.ndarray | None) -> np.ndarray:
    n = p.n
    Gs, hs = [], []
    A, lb, ub = p.hard
    eye = np.eye(n)
    for G_side, lo, hi in ((A, lb, ub), (eye, p.x_lb, p.x_ub)):
        for a, lo_i, hi_i in zip(G_side, lo, hi, strict=True):
            if np.isfinite(lo_i):
                Gs.append(a[None])
                hs.append([lo_i])
            if np.isfinite(hi_i):
                Gs.append(-a[None])
                hs.append([-hi_i])
    for lv, v in zip(p.levels, optima, strict=True):
        if np.isfinite(v):
            G, h = level_cuts(lv.rows, float(v))
            Gs.append(G)
            hs.append(h)
    G = np.vstack(Gs).reshape(-1, n)
    h = np.concatenate(hs)
    L = np.eye(n) if Q is None else np.linalg.cholesky(Q)  # ½xᵀQx = ½‖Lᵀx‖², y = Lᵀx
    T = np.linalg.inv(L.T)
    x = T @ lawson_hanson_ldp(G @ T, h)
    _certify(G, h, Q if Q is not None else np.eye(n), x)
    return x


def reference_min_norm(
    p: HierarchicalProblem, optima: np.ndarray, Q: np.ndarray | None = None
) -> np.ndarray:
    """The minimiser of ½xᵀQx over {hard rows, box, v_k(x) ≤ optima[k]} (finite optima).

    The optima are kept exactly; only when that set is empty by rounding (HiGHS works to
    1e-9) are they widened once by 1e-9·(1 + v), as SLP itself does.
    """
    try:
        return _reference(p, optima, Q)
    except AssertionError:
        return _reference(p, optima + 1e-9 * (1.0 + np.abs(optima)), Q)


def _certify(G: np.ndarray, h: np.ndarray, Q: np.ndarray, x: np.ndarray) -> None:
    """KKT of min ½xᵀQx s.t. Gx ≥ h: feasible, and Qx = Gᵀμ with μ ≥ 0 on active rows."""
    scale = 1.0 + np.abs(h)
    assert np.all(G @ x >= h - 1e-9 * scale), "reference infeasible"
    act = G @ x <= h + 1e-7 * scale
    _, res = nnls(G[act].T, Q @ x) if act.any() else (None, float(np.linalg.norm(Q @ x)))
    assert res <= 1e-8 * max(1.0, float(np.linalg.norm(Q @ x))), f"reference not KKT ({res:.1e})"


def slp_optima(p: HierarchicalProblem) -> tuple[np.ndarray, np.ndarray, ElasticLP]:
    """SLP's optima per level (HiGHS), in the units ``l2_step`` takes, and SLP's x."""
    r = solve(p, method="slp")
    assert r.ok, r.message
    el = ElasticLP(p, regularization="l2")
    return el.level_values_at(r.x), r.x, el


# ---------------------------------------------------------------- families
def box_hierarchy(seed: int, n: int = 12) -> HierarchicalProblem:
    """12 variables in a box ±1, 3–6 conflicting levels of 1–5 rows, 0–2 hard rows.

    Targets ``A·x̃`` for ``x̃`` up to twice the box make the box and the levels fight, so
    optimal sets are faces with many free directions (where a loose QP stops anywhere).
    """
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(-0.5, 0.5, n)
    mh = int(rng.integers(0, 3))
    Ah = rng.standard_normal((mh, n))
    hard = Rows(Ah, Ah @ x0 - rng.uniform(0, 1, mh), Ah @ x0 + rng.uniform(0, 1, mh))
    levels = []
    for k in range(int(rng.integers(3, 7))):
        m = int(rng.integers(1, 6))
        A = rng.standard_normal((m, n)) * rng.uniform(0.2, 3.0, (m, 1))
        kind = rng.integers(0, 3, m)  # equality, upper only, two-sided
        centre = A @ rng.uniform(-1, 1, n) * rng.uniform(0.5, 2.0)
        lb = np.where(kind == 0, centre, np.where(kind == 1, -np.inf, centre - 0.3))
        ub = np.where(kind == 0, centre, np.where(kind == 1, centre, centre + 0.3))
        levels.append(Level(f"L{k + 1}", Rows(A, lb, ub)))
    return HierarchicalProblem(n, tuple(levels), hard, np.full(n, -1.0), np.full(n, 1.0))


def strategies_hierarchy(seed: int) -> HierarchicalProblem:
    rng = np.random.default_rng(1000 + seed)
    return make_hierarchy(seed, n=int(rng.integers(2, 7)), n_levels=int(rng.integers(1, 6)),
                          integer=bool(seed % 2))  # fmt: skip


# ProxSuite (an augmented Lagrangian) can call a feasible but thin cut QP infeasible; measured
# once on these 24 + 80 hierarchies (box seed 2: 12 variables, 14 rows, every ProxSuite
# setting tried). That must come back as a failure status, never as an x; DAQP never failed.
MAX_FAILURES = {"daqp": 0, "proxsuite": 2}


def _check(
    p: HierarchicalProblem, backend: str, *, seed_x: bool = False, Q: np.ndarray | None = None
) -> float | None:
    """``|x − x_ref|`` of the ℓ2 step (asserted ≤ X_TOL), or None when it failed honestly."""
    optima, x_slp, el = slp_optima(p)
    if Q is not None:
        el = ElasticLP(p, regularization="l2", l2_Q=Q)
    ref = reference_min_norm(p, optima, Q)
    out = l2_step(el, optima, make_qp(backend), Tally(), x0=x_slp if seed_x else None)
    if out.status != BackendStatus.OPTIMAL:
        assert out.x is None, "a failure must not carry an x"
        return None
    assert out.x is not None
    err = float(np.abs(out.x - ref).max())
    assert err <= X_TOL, f"{backend}: |x − x_ref| = {err:.1e} (½‖x‖² {out.x @ out.x / 2:.6g})"
    return err


def _family(backend: str, problems: list[HierarchicalProblem], **kw: object) -> None:
    errs = [_check(p, backend, **kw) for p in problems]  # type: ignore[arg-type]
    failures = sum(e is None for e in errs)
    assert failures <= MAX_FAILURES[backend], f"{backend}: {failures} failures"


# ---------------------------------------------------------------- tests
def test_reference_on_a_case_worked_by_hand() -> None:
    """Level ``x0 + x1 = 4`` in the box [−1, 1]²: optimum 2 at x = (1, 1), the only point."""
    p = HierarchicalProblem.build(2, [Level("L", Rows(np.array([[1.0, 1.0]]), [4.0], [4.0]))],
                                  x_lb=[-1, -1], x_ub=[1, 1])  # fmt: skip
    np.testing.assert_allclose(reference_min_norm(p, np.array([2.0])), [1.0, 1.0], atol=1e-12)
    # Level met with freedom: x0 + x1 ∈ [1, 3] ⇒ min-norm point (0.5, 0.5).
    q = HierarchicalProblem.build(2, [Level("L", Rows(np.array([[1.0, 1.0]]), [1.0], [3.0]))])
    np.testing.assert_allclose(reference_min_norm(q, np.array([0.0])), [0.5, 0.5], atol=1e-12)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_l2_step_is_the_min_norm_point_box_family(backend: str) -> None:
    _family(backend, [box_hierarchy(seed) for seed in range(24)])


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_l2_step_is_the_min_norm_point_strategies_family(backend: str) -> None:
    _family(backend, [strategies_hierarchy(seed) for seed in range(80)])


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_seeding_with_the_lp_point_changes_nothing(backend: str) -> None:
    _family(backend, [box_hierarchy(seed) for seed in range(8)], seed_x=True)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_l2_step_with_a_general_Q(backend: str) -> None:
    rng = np.random.default_rng(7)
    for seed in range(4):
        p = box_hierarchy(seed)
        B = rng.standard_normal((p.n, p.n))
        _family(backend, [p], Q=B @ B.T / p.n + 0.1 * np.eye(p.n))


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_unconstrained_levels_are_ignored(backend: str) -> None:
    """NaN/inf optima: only the hard level (and the constrained levels) shape the set."""
    p = box_hierarchy(3)
    optima, _, el = slp_optima(p)
    free = optima.copy()
    free[1::2] = np.nan
    free[0] = np.inf
    out = l2_step(el, free, make_qp(backend), Tally())
    assert out.x is not None, out.message
    np.testing.assert_allclose(out.x, reference_min_norm(p, free), atol=X_TOL)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_optima_a_hair_too_tight_are_widened_not_failed(backend: str) -> None:
    p = box_hierarchy(5)
    optima, _, el = slp_optima(p)
    tight = optima - 1e-10 * (1.0 + optima)  # below the true optima: S is empty by rounding
    out = l2_step(el, tight, make_qp(backend), Tally())
    assert out.x is not None, out.message
    np.testing.assert_allclose(out.x, reference_min_norm(p, optima), atol=X_TOL)


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_the_backends_agree_on_dual_arm_steps(backend: str) -> None:
    """The dual-arm stack's steps (hotstart benchmark's problems, fixed state): both backends
    equal the reference to 1e-6, hence each other to 2e-6."""
    fam = Family.make(0)
    n = 17
    steps = [step_problem(fam, k * 0.005, Q0.copy(), np.zeros(2), np.zeros(n))
             for k in range(0, 400, 20)]  # fmt: skip
    for k, p in enumerate(steps):
        assert _check(p, backend, seed_x=bool(k % 2)) is not None, f"step {k} failed"


def test_time_budget_is_a_status_not_an_answer() -> None:
    p = box_hierarchy(2)
    optima, _, el = slp_optima(p)
    out = l2_step(el, optima, make_qp("daqp"), Tally(), time_limit_s=0.0)
    assert out.status == BackendStatus.TIME_LIMIT and out.x is None
    tally = Tally(deadline=0.0)  # a call whose budget is already spent
    out = l2_step(el, optima, make_qp("daqp"), tally)
    assert out.status == BackendStatus.TIME_LIMIT and out.x is None


def test_needs_q() -> None:
    p = box_hierarchy(0)
    with pytest.raises(ValueError, match="Q"):
        l2_step(ElasticLP(p), np.zeros(len(p.levels)), make_qp("daqp"), Tally())


def test_each_round_adds_a_new_cut_and_few_are_needed() -> None:
    """The cut loop ends: every QP solve but the last adds ≥ 1 cut (each piece once)."""
    solves = []
    for seed in range(24):
        p = box_hierarchy(seed)
        optima, _, el = slp_optima(p)
        tally = Tally()
        assert l2_step(el, optima, make_qp("daqp"), tally).x is not None
        solves.append(tally.solves)
    assert max(solves) <= 12 and math.fsum(solves) / len(solves) <= 6.0, solves


@pytest.mark.parametrize("backend", QP_BACKENDS)
def test_weighted_l2_step_is_the_min_norm_point_at_the_wlp_levels(backend: str) -> None:
    """Fixed-γ WLP + ℓ2: the minimum-norm point among those at least as good as the weighted
    LP's answer on every level (the reference, with the WLP's level values as the optima)."""
    import dataclasses

    from taskstack.hlp.backends.highs import HighsLP
    from taskstack.hlp.methods.l2 import weighted_l2_step
    from taskstack.hlp.methods.wlp import default_gammas, level_weights

    for seed in range(6):
        p = box_hierarchy(seed)
        el = ElasticLP(p, regularization="l2")
        eps = level_weights(el, default_gammas(el, 200.0))
        lp = HighsLP()
        lp.load(dataclasses.replace(el.model, c=el.weighted_costs(eps)))
        z = lp.solve().z
        assert z is not None
        out = weighted_l2_step(el, z, make_qp(backend), Tally())
        if backend == "proxsuite" and out.x is None:
            continue  # an honest ProxSuite failure (see MAX_FAILURES)
        assert out.x is not None, out.message
        ref = reference_min_norm(p, el.level_values(z))
        np.testing.assert_allclose(out.x, ref, atol=X_TOL)


def test_weighted_qp_keeps_the_l2_term_above_solver_tolerance() -> None:
    """The former scale 1/max ε left ½xᵀQx's gradient ~1e-11, under ProxSuite's 1e-9."""
    from taskstack.hlp.methods.l2 import weighted_qp
    from taskstack.hlp.methods.wlp import default_gammas, level_weights
    from taskstack.tolerances import L2_WQP_GRADIENT

    el = ElasticLP(box_hierarchy(2), regularization="l2")  # 6 levels
    eps = level_weights(el, default_gammas(el, 200.0))
    assert eps.max() > 1e12
    old_grad = el.x_box_radius() / eps.max()  # the former scale 1/max ε
    m = weighted_qp(el, eps)
    assert m.H is not None
    grad_at_box = float(m.H[: el.n, : el.n].diagonal().max()) * el.x_box_radius()
    assert old_grad < 1e-9 < 0.999 * L2_WQP_GRADIENT <= grad_at_box
    np.testing.assert_allclose(m.c[el.n :] / m.H[0, 0], el.weighted_costs(eps)[el.n :])


# Feasible n ≤ 8 hierarchies where ProxSuite's ℓ2 step said PROXQP_PRIMAL_INFEASIBLE (19: n = 5,
# 39) or answered 3.6 % above the minimum of ½‖x‖² (381) while DAQP answered: found by a seed
# search of wlp-adaptive + ℓ2 over 600 of them; DAQP now decides where ProxSuite does not.
@pytest.mark.parametrize("seed", [19, 39, 381])
def test_proxsuite_answers_where_it_said_infeasible(seed: int) -> None:
    """wlp-adaptive + ℓ2 on ProxSuite: the minimum-norm point, as DAQP gives it."""
    from taskstack.hlp.random_family import feasible_hierarchy
    from taskstack.hlp.settings import SolverSettings
    from taskstack.hlp.solver import Solver

    p = feasible_hierarchy(seed, max_n=8, max_levels=5)
    got = Solver(settings=SolverSettings("wlp-adaptive", "l2", qp_backend="proxsuite")).solve(p)
    want = Solver(settings=SolverSettings("wlp-adaptive", "l2", qp_backend="daqp")).solve(p)
    assert got.ok and want.ok, got.message
    assert got.x is not None and want.x is not None
    assert float(np.abs(got.x - want.x).max()) <= X_TOL
    assert _check(p, "proxsuite") is not None
