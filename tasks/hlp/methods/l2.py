"""The ℓ2 step: the minimum of ½ xᵀQx over the lexicographic optimal set, and the weighted QP.

**The set.** With unit-normalised rows ``â_j = a_j/‖a_j‖`` (bounds ``l̂_j, û_j`` likewise),
level ``k``'s ℓ1 violation is the convex piecewise-linear function

    v_k(x) = Σ_j ‖a_j‖ d_j(x),    d_j(x) = max(0, l̂_j − â_j·x, â_j·x − û_j),

and, given every constrained level's optimum ``v_k*``, the lexicographic optimal set is the
polyhedron ``S = {x : hard rows and box, v_k(x) ≤ u_k for all k}`` with ``u_k = v_k*`` (kept
exactly; widened by ``kept_bound`` only when the QP finds ``S`` empty by rounding). For
``Q ≻ 0`` the minimiser of ½ xᵀQx over ``S`` is unique.

Why not the sum-row QP nor the weighted QP, the cuts and the acceptance: :func:`l2_step`.
"""

from __future__ import annotations

import time

import numpy as np
from taskstack.hlp.backends.daqp import DaqpQP
from taskstack.hlp.backends.qp import QPSolver
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Outcome, Tally, failed, kept_bound
from taskstack.hlp.model import BackendStatus, LinearModel
from taskstack.hlp.problem import row_norms
from taskstack.tolerances import (
    L2_CUT,
    L2_HARD,
    L2_MAX_ROUNDS,
    L2_POLISH_ACTIVE,
    L2_POLISH_FEASIBLE,
    L2_SATISFIED,
    L2_WQP_GRADIENT,
    QP_TIME_LIMIT,
    SLP_KEEP_ABS,
    SLP_MAX_WIDEN,
)

__all__ = ["l2_step", "weighted_l2_step", "weighted_qp"]


class _Pieces:
    """The cut levels' unit-normalised rows, all in one block (one pass per check).

    Row ``r`` belongs to cut level ``lid[r]``; level ``i`` owns rows ``sl[i]``.
    """

    def __init__(self, A: np.ndarray, lb: np.ndarray, ub: np.ndarray, c: np.ndarray,
                 sizes: list[int], optima: list[float]) -> None:  # fmt: skip
        self.A, self.lb, self.ub, self.c = A, lb, ub, c
        ends = np.cumsum(sizes)
        self.sl = [slice(int(e - m), int(e)) for m, e in zip(sizes, ends, strict=True)]
        self.lid = np.repeat(np.arange(len(sizes)), sizes)
        self.norm_sum = np.bincount(self.lid, weights=c, minlength=len(sizes))
        self.optima = np.asarray(optima, dtype=float)

    def values(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``v_k(x)`` of each cut level and the rows ``x`` violates (below ``l̂``, above ``û``)."""
        ax = self.A @ x
        low = self.lb - ax
        high = ax - self.ub
        below, above = low > 0.0, high > 0.0
        d = np.where(below, low, 0.0) + np.where(above, high, 0.0)
        return np.bincount(self.lid, weights=self.c * d, minlength=len(self.sl)), below, above

    def cut(self, i: int, below: np.ndarray, above: np.ndarray) -> tuple[np.ndarray, float]:
        """``(g, h)`` with ``L_σ(x) = g·x + h`` on level ``i``'s piece (its rows' masks)."""
        sl = self.sl[i]
        w = self.c[sl] * (above.astype(float) - below)  # +‖a‖ above, −‖a‖ below, 0 met
        g = w @ self.A[sl]
        c, lb, ub = self.c[sl], self.lb[sl], self.ub[sl]
        h = c[below] @ lb[below] - c[above] @ ub[above]
        return g, float(h)


_DAQP = DaqpQP()  # the fallback of a ProxSuite ℓ2 step that did not answer (settings only)


def _unit_rows(
    el: ElasticLP, levels: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """The given levels' non-zero rows, unit-normalised, their norms, and each level's count."""
    blocks = [el.problem.levels[k].rows for k in levels]
    A = np.concatenate([b.A for b in blocks]).reshape(-1, el.n)
    lb = np.concatenate([b.lb for b in blocks])
    ub = np.concatenate([b.ub for b in blocks])
    norms = row_norms(A)
    sizes = [b.A.shape[0] for b in blocks]
    if norms.min(initial=1.0) <= 0.0:  # all-zero rows: constant violation, not a constraint
        keep = norms > 0.0
        ends = np.cumsum(sizes)
        sizes = [int(keep[e - m : e].sum()) for m, e in zip(sizes, ends, strict=True)]
        A, lb, ub, norms = A[keep], lb[keep], ub[keep], norms[keep]
    inv = 1.0 / norms
    return A * inv[:, None], lb * inv, ub * inv, norms, sizes


def _deadline(tally: Tally, time_limit_s: float | None) -> float:
    """The perf_counter instant this step must end by (the call's budget, or one QP's)."""
    mine = time.perf_counter() + (QP_TIME_LIMIT if time_limit_s is None else time_limit_s)
    return mine if tally.deadline is None else min(mine, tally.deadline)


def l2_step(
    el: ElasticLP,
    optima: np.ndarray,
    qp: QPSolver,
    tally: Tally,
    *,
    time_limit_s: float | None = None,
    x0: np.ndarray | None = None,
) -> Outcome:
    """``min ½ xᵀQx`` over the lexicographic optimal set ``S`` (the module docstring defines it).

    **Why not the sum-row QP.** ``S`` is the x-projection of the elastic LP's face
    ``{(x, s) : sum rows ≤ u}``, but that QP has a zero Hessian on the slacks and a feasible set
    that is thin by construction: every bounded sum row is an implicit equality. Measured on 24
    box-bounded hierarchies and 200 of ``tests/hlp/strategies.py``: DAQP (proximal iterations for
    the zero block, or a small slack Hessian) declared between 1 and 16 of the 24 infeasible
    depending on its settings; ProxSuite at 1e-9 answered all, but 1 was 2.7e-6 off in x, and
    with the keep widened ×10 it ended at its iteration cap on 9 and called 2 infeasible.

    **Why not the weighted QP first** (the former fast path). ``Σ ε_k v_k + ½ xᵀQx`` scaled by
    ``1/max ε`` (ε up to ~1e11) leaves the ℓ2 term and its gradient at ~1e-11, below ProxSuite's
    1e-9 residual tolerance: the solver stops anywhere on the optimal face with every level at its
    optimum, which is exactly what "accepted when it attains every optimum" tested. Measured
    against the reference of ``tests/hlp/test_l2.py``: 6 of 24 box-bounded hierarchies off by more
    than 1e-6 (up to 0.91 in x, ½‖x‖² up to 3.0× the minimum), 3 of 80 strategies problems (up to
    1.6, 4.1×), and 195 of 200 steps of the dual-arm sequence (median 1.6e-2).

    **Cuts in x (what this module does).** ``v_k(x) = max_σ L_σ(x)`` over the linear forms ``L_σ(x)
    = Σ_j ‖a_j‖ σ_j(x)``, ``σ_j ∈ {0, l̂_j − â_j·x, â_j·x − û_j}``, so ``S`` is the intersection of
    the half-spaces ``L_σ(x) ≤ u_k``. The step solves the strictly convex QP in x alone (Hessian
    ``Q/max_i Q_ii``, unit-normalised rows) over an *outer* approximation: the hard rows, the rows
    of every level whose optimum is zero (``≤ L2_SATISFIED·N_k``, ``N_k = Σ_j ‖a_kj‖``; then ``v_k ≤
    0`` *is* "every row met"), and a growing set of cuts ``L_σ(x) ≤ u_k``. After each solve, a level
    with ``v_k(x) > u_k + L2_CUT·N_k`` gets the cut of the piece ``x`` lies on (``σ_j`` the violated
    side of each row, unit-normalised), which ``x`` violates by exactly that excess; a piece's cut
    is never added twice, so the rounds end (typically 1–8).

    **Acceptance (honest).** ``x`` is returned only when (a) the QP backend reports its QP solved,
    (b) no level exceeds ``u_k + L2_CUT·N_k`` at ``x`` (evaluated here with the problem's rows),
    and (c) ``x`` meets the hard level to ``L2_HARD``. Then ``x`` minimises ½ xᵀQx over a set
    that contains ``S`` and ``x ∈ S`` up to those tolerances: ``x`` is the minimiser over ``S``,
    to the backend's optimality tolerance (DAQP: exact on its final active set). Anything else is
    a failure status, never an ``x``. Against that reference the error was ≤ 8.4e-10 in x on the
    24 box-bounded hierarchies and ≤ 1.4e-12 on the 80 strategies problems (both backends;
    ProxSuite called one feasible cut QP infeasible, a reported failure), and ≤ 2.6e-13 (DAQP) /
    2.7e-8 (ProxSuite) on 200 dual-arm steps, where the backends agree to 2.7e-8 over 999 steps.

    **ProxSuite** answers are not exact on their active set (they sat up to ~1e-6 off it): each
    one is *polished* (:func:`_polish`) — the exact minimiser on its apparent active set, kept
    only when its KKT conditions certify it; an uncertified or failed ProxSuite solve is
    solved again by DAQP. DAQP's answers need none (``exact_active_set = True``).

    Args:
        el: the elastic LP (``el.Q`` set: ℓ2 regularisation).
        optima: ``v_k*`` per LP level (``el.level_values`` units); NaN or ±inf for a level
            that is not constrained.
        qp: the QP backend (``taskstack.hlp.backends.qp.make_qp``).
        tally: the call's tally; each QP solve is added, its deadline is respected.
        time_limit_s: budget of this step [s] (``QP_TIME_LIMIT`` if None; the tally's
            deadline, when earlier, wins).
        x0: a point of the optimal set (the LP's x), used only to seed the first cuts.

    Returns:
        ``OPTIMAL`` with x, or the failure (``TIME_LIMIT`` when the budget ran out,
        ``ITERATION_LIMIT`` after ``L2_MAX_ROUNDS`` rounds, the backend's status, or
        ``ERROR`` when an answer fails the acceptance test).
    """
    if el.Q is None:
        raise ValueError("l2_step needs the ℓ2 matrix Q (regularization='l2')")
    n = el.n
    deadline = _deadline(tally, time_limit_s)
    Q = np.asarray(el.Q, dtype=float)
    # Any norm within a constant of ‖Q‖₂ scales the objective to O(1); for Q ⪰ 0 the largest
    # diagonal entry is one (max Q_ii ≤ ‖Q‖₂ ≤ n·max Q_ii) and costs nothing.
    q_scale = float(Q.diagonal().max(initial=0.0))
    if not np.isfinite(q_scale) or q_scale <= 0.0:
        return Outcome(BackendStatus.ERROR, None, "ℓ2 step: Q has no positive diagonal")
    H = Q / q_scale
    optima = np.asarray(optima, dtype=float)
    n_levels = min(el.p, len(el.problem.levels))
    constrained = [k for k in range(n_levels) if np.isfinite(optima[k])]

    hard_A, hard_lb, hard_ub = el.hard_rows()
    n_hard = hard_A.shape[0]
    base_A, base_lb, base_ub = hard_A, hard_lb, hard_ub
    pieces: _Pieces | None = None
    if constrained:
        A, lb, ub, c, sizes = _unit_rows(el, constrained)
        ends = np.cumsum(sizes)
        met_rows, cut_rows, cut_sizes, cut_opt = [], [], [], []
        for k, m, e in zip(constrained, sizes, ends, strict=True):
            rows = range(int(e) - m, int(e))
            if m == 0:
                continue
            if optima[k] <= L2_SATISFIED * float(c[e - m : e].sum()):
                met_rows.extend(rows)  # v_k ≤ 0 ⇔ every row met: the rows themselves
            else:
                cut_rows.extend(rows)
                cut_sizes.append(m)
                cut_opt.append(float(optima[k]))
        if met_rows:
            base_A = np.concatenate([hard_A, A[met_rows]])
            base_lb = np.concatenate([hard_lb, lb[met_rows]])
            base_ub = np.concatenate([hard_ub, ub[met_rows]])
        if cut_rows:
            pieces = _Pieces(A[cut_rows], lb[cut_rows], ub[cut_rows], c[cut_rows], cut_sizes,
                             cut_opt)  # fmt: skip
    met = slice(n_hard, base_A.shape[0])  # rows of zero-optimum levels (widened with the keeps)

    cut_level: list[int] = []  # cut level of each cut
    cut_g: list[np.ndarray] = []  # unit-normalised gradient
    cut_h: list[float] = []  # offset, same scale
    cut_scale: list[float] = []  # ‖g‖ of the cut
    seen: set[tuple[int, bytes, bytes]] = set()

    def add_cuts(x: np.ndarray, bounds: np.ndarray | None) -> bool:
        """Cut every level above its bound (+ tolerance) at ``x`` (every level when ``bounds``
        is None: a seed point of the set, whose pieces' cuts are tight there); True when a
        cut was new."""
        assert pieces is not None
        v, below, above = pieces.values(x)
        over = np.ones(v.size, bool) if bounds is None else v > bounds + L2_CUT * pieces.norm_sum
        new = False
        for i in np.flatnonzero(over).tolist():
            sl = pieces.sl[i]
            key = (i, below[sl].tobytes(), above[sl].tobytes())
            if key in seen:
                continue
            seen.add(key)
            g, h = pieces.cut(i, below[sl], above[sl])
            s = float(np.sqrt(g @ g))
            if s == 0.0:  # every row met on this piece: L_σ ≡ 0 ≤ u_k, nothing to cut
                continue
            cut_level.append(i)
            cut_g.append(g / s)
            cut_h.append(h / s)
            cut_scale.append(s)
            new = True
        return new

    if x0 is not None and pieces is not None:
        add_cuts(np.asarray(x0, dtype=float), None)

    col_lb, col_ub = el.x_lb.copy(), el.x_ub.copy()
    widen = 0.0
    for _ in range(L2_MAX_ROUNDS):
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return Outcome(BackendStatus.TIME_LIMIT, None, "ℓ2 step: time budget used up")
        bounds = None
        row_lb, row_ub = base_lb, base_ub
        if widen > 0.0:
            row_lb, row_ub = base_lb.copy(), base_ub.copy()
            row_lb[met] -= widen * SLP_KEEP_ABS
            row_ub[met] += widen * SLP_KEEP_ABS
        if pieces is not None:
            bounds = np.array([kept_bound(v, widen) for v in pieces.optima.tolist()])
        if cut_g:
            idx = np.array(cut_level)
            assert bounds is not None
            A = np.concatenate([base_A, np.array(cut_g)])
            row_lb = np.concatenate([row_lb, np.full(idx.size, -np.inf)])
            row_ub = np.concatenate([row_ub, bounds[idx] / np.array(cut_scale) - cut_h])
        else:
            A = base_A
        model = LinearModel(np.zeros(n), A, row_lb, row_ub, col_lb, col_ub, H)
        sol = tally.add(qp.solve(model, time_limit_s=left))
        exact = getattr(qp, "exact_active_set", False)
        if not exact and sol.status in (BackendStatus.INFEASIBLE, BackendStatus.ERROR):
            # ProxSuite can call these thin feasible sets infeasible, or fail its own
            # confirmation of that: DAQP's active set (H is positive definite here) decides;
            # its x passes the same acceptance test.
            alt = tally.add(_DAQP.solve(model, time_limit_s=max(left, 1e-3)))
            if alt.status in (BackendStatus.OPTIMAL, BackendStatus.INFEASIBLE):
                sol, exact = alt, True
        if sol.status == BackendStatus.INFEASIBLE and widen < SLP_MAX_WIDEN:
            # Optima kept exactly can leave S empty by rounding: widen as SLP does.
            widen = 1.0 if widen == 0.0 else 10.0 * widen
            continue
        if sol.status != BackendStatus.OPTIMAL:
            return failed(sol, "ℓ2 step")
        x = np.asarray(sol.z, dtype=float)[:n]
        if not exact:
            polished = _polish(model, x)
            if polished is None:  # not certified on its active set (it may sit well above
                # the QP's minimum though reported solved): DAQP's exact answer when it has one
                alt = tally.add(_DAQP.solve(model, time_limit_s=max(left, 1e-3)))
                if alt.status == BackendStatus.OPTIMAL:
                    polished = np.asarray(alt.z, dtype=float)[:n]
            x = x if polished is None else polished
        if pieces is not None and add_cuts(x, bounds):
            continue
        return _accept(el, pieces, bounds, x)
    msg = f"ℓ2 step: {L2_MAX_ROUNDS} rounds of cuts without convergence"
    return Outcome(BackendStatus.ITERATION_LIMIT, None, msg)


def _polish(model: LinearModel, z: np.ndarray) -> np.ndarray | None:
    """The exact minimiser on the active set of an approximate answer, when it certifies.

    For a backend that is not exact on its active set (ProxSuite), take the constraints within
    ``L2_POLISH_ACTIVE`` of a bound at ``z`` as equalities ``G z = h``, solve
    ``min ½ zᵀHz + cᵀz s.t. G z = h`` by the nullspace method, and keep that point only if it
    is feasible (to ``L2_POLISH_FEASIBLE``) and the KKT multipliers exist with the right signs:
    ``Hz + c + Gᵀμ = 0``, ``μ ≥ 0`` on inequalities (an NNLS fit, residual ≤
    ``L2_POLISH_FEASIBLE·max(1, ‖Hz + c‖)``). Then it *is* the QP's minimiser. Else None.
    """
    H = model.H
    assert H is not None
    ncol = z.size
    G = np.concatenate([np.eye(ncol), model.A])
    lb = np.concatenate([model.col_lb, model.row_lb])
    ub = np.concatenate([model.col_ub, model.row_ub])
    gz = G @ z
    tol = L2_POLISH_ACTIVE * np.maximum(1.0, np.abs(gz))
    at_lb = np.abs(gz - lb) <= tol
    at_ub = (np.abs(gz - ub) <= tol) & ~at_lb
    eq = lb == ub
    act = at_lb | at_ub | eq
    if not act.any():
        return None if np.abs(z).max(initial=0.0) > L2_POLISH_FEASIBLE else np.zeros(ncol)
    Ga = G[act]
    ha = np.where(at_ub[act], ub[act], lb[act])
    zp, N = _face(Ga, ha)
    c = model.c
    if N.size:
        try:
            y = np.linalg.solve(N.T @ H @ N, -(N.T @ (H @ zp + c)))
        except np.linalg.LinAlgError:  # not strictly convex on the active face
            return None
        zs = zp + N @ y
    else:
        zs = zp
    g = G @ zs
    slack = L2_POLISH_FEASIBLE * np.maximum(1.0, np.abs(g))
    bad = np.any(g < lb - slack) or np.any(g > ub + slack)
    if bad or np.any(np.abs(Ga @ zs - ha) > slack[act]):
        return None
    # Multipliers: Hz + Σ μ_i s_i g_i = 0, s = +1 at an upper bound, −1 at a lower bound;
    # μ ≥ 0 except on equalities (free: split into two non-negative columns).
    side = np.where(at_ub[act], 1.0, -1.0)
    cols = (Ga * side[:, None]).T
    free = eq[act]
    M = np.concatenate([cols, -cols[:, free]], axis=1)
    from scipy.optimize import nnls  # on first use: a slow import the CLI skips

    grad = H @ zs + c
    _, res = nnls(M, -grad)
    if res > L2_POLISH_FEASIBLE * max(1.0, float(np.linalg.norm(grad))):
        return None
    return zs


def _face(Ga: np.ndarray, ha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The least-squares point of ``Ga z = ha`` of least norm and an orthonormal basis of the
    null space of ``Ga``, from one SVD (rank as ``scipy.linalg.null_space`` takes it:
    ``σ_i > max(shape)·eps·σ_0``) — lstsq and null_space took one each."""
    U, sv, Vt = np.linalg.svd(Ga, full_matrices=True)
    cutoff = max(Ga.shape) * np.finfo(float).eps * (sv[0] if sv.size else 0.0)
    r = int((sv > cutoff).sum())
    zp = Vt[:r].T @ ((U[:, :r].T @ ha) / sv[:r])
    return zp, Vt[r:].T


def _accept(el: ElasticLP, pieces: _Pieces | None, bounds: np.ndarray | None,
            x: np.ndarray) -> Outcome:  # fmt: skip
    """The acceptance test (module docstring) of an answer that needs no new cut."""
    if pieces is not None:
        assert bounds is not None
        v, _, _ = pieces.values(x)
        worst = float(((v - bounds) / (L2_CUT * pieces.norm_sum)).max())
        if worst > 10.0:  # a level over its bound on a piece already cut: the QP let it go
            msg = f"ℓ2 step: a level exceeds its optimum by {worst:.1f}× the cut tolerance"
            return Outcome(BackendStatus.ERROR, None, msg)
    hard = el.hard_violation_at(x)
    if hard > L2_HARD:
        msg = f"ℓ2 step: the QP answer violates the hard level by {hard:.1e}"
        return Outcome(BackendStatus.ERROR, None, msg)
    return Outcome(BackendStatus.OPTIMAL, x.copy(), hard_violation=hard)


def weighted_qp(el: ElasticLP, eps: np.ndarray) -> LinearModel:
    """The weighted QP ``Σ_k ε_k v_k + ½ xᵀQx`` (fixed-γ WLP with ℓ2, letter eq. 7 + ℓ2).

    Scaled by ``s = max(1/max ε, L2_WQP_GRADIENT / (max_i Q_ii · R))`` (``R`` the radius of the
    x box): the ℓ2 gradient ``s·Qx`` is then ≥ ``L2_WQP_GRADIENT`` (1e-6, 1000× the QP
    tolerances) wherever ``x`` reaches the box, where ``1/max ε`` (the former scale) made it
    ~1e-11, below ProxSuite's 1e-9 — the solver then stopped anywhere on the optimal face.
    The objective value is ``s`` times the weighted objective.

    This QP stays hard for both backends, whatever the scale: its weights span ~1e11 and its
    slack columns have no curvature. Measured on 50 dual-arm steps: DAQP never failed but
    differed from :func:`weighted_l2_step` by up to 1e-3 in x (median 5e-5); ProxSuite ran to
    its cap on 16–33 of 50 depending on the scale and was off by 2.6e-2 where it answered.
    Prefer :func:`weighted_l2_step`.
    """
    eps = np.asarray(eps, dtype=float)
    q_scale = float(np.asarray(el.Q).diagonal().max(initial=0.0)) if el.Q is not None else 1.0
    grad = max(q_scale, 1e-300) * el.x_box_radius()
    scale = max(1.0 / max(float(eps.max(initial=1.0)), 1.0), L2_WQP_GRADIENT / grad)
    return el.qp_model(el.weighted_costs(eps) * scale, scale)


def weighted_l2_step(
    el: ElasticLP,
    z: np.ndarray,
    qp: QPSolver,
    tally: Tally,
    *,
    time_limit_s: float | None = None,
) -> Outcome:
    """Fixed-γ WLP with ℓ2, exactly: ``min ½ xᵀQx`` over ``{x : v_k(x) ≤ v_k(z) for all k}``.

    ``z`` is the weighted LP's optimal point (HiGHS). This is :func:`l2_step` with the
    weighted LP's level values as the optima and its x as the seed: the minimum-norm point
    among those at least as good as the WLP answer on every level — the limit of
    :func:`weighted_qp` when its weights are exact penalties (ℓ2 strictly below the last
    level), without its conditioning (measured: never failed on the dual-arm steps, one QP
    solve on most).
    """
    # The optima are the levels' violations at the LP's x put in the box: the LP's own slack
    # sums sit up to its feasibility tolerance below them, which left the set empty by
    # rounding (a widened second QP) on most dual-arm steps.
    x = np.clip(np.asarray(z, dtype=float)[: el.n], el.x_lb, el.x_ub)
    return l2_step(el, el.level_values_at(x), qp, tally, time_limit_s=time_limit_s, x0=x)
