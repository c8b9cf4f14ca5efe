r"""A level's check proved from the weighted LP's optimal basis, without a solve.

Adaptive WLP checks a violated level ``i`` of the WLP optimum ``z*`` with the LP

.. math::  \min c_i^\top z \quad \text{s.t.}\quad z \in P,\;\; c_k^\top z \le v_k \;(k < i)

(``P`` the elastic LP's rows and bounds, ``c_k`` level ``k``'s slack costs, ``v_k = c_k^\top z*``).
The WLP's optimal basis ``B`` often proves that LP already. If some ``λ ≥ 0`` make the reduced
costs of ``g = c_i + Σ_{k<i} λ_k c_k`` with respect to ``B`` dual feasible, ``z*`` minimises
``g`` over ``P``, and every point of the check LP has

.. math::  c_i^\top z \ge c_i^\top z^* + \sum_k λ_k (v_k - c_k^\top z) \ge c_i^\top z^*.

Quiet levels, the λ of one violated level above, the reduced costs: :func:`basis_proves_level`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends.kept_basis import KeptDuals
from taskstack.hlp.elastic import ElasticLP
from taskstack.tolerances import ADAPT_BASIS_DUAL_TOL, ADAPT_IMPROVEMENT, ADAPT_IMPROVEMENT_REL

Btran = Callable[[np.ndarray], "np.ndarray | None"]


def basis_proves_level(
    el: ElasticLP,
    basic: np.ndarray | None,
    btran: Btran,
    z: np.ndarray,
    i: int,
    v: np.ndarray | list[float],
    margins: np.ndarray | list[float],
    kept: KeptDuals | None = None,
    weights: np.ndarray | None = None,
) -> bool:
    r"""True when the basis proves that no point of level ``i``'s check LP has a violation
    below ``v[i] − margins[i]`` (see the module docstring).

    Levels above ``i`` that are *quiet* (``v_k`` within the check's own margin) hold their slacks at
    ~0 in the check LP: their slack columns need no sign. The check LP lets those slacks reach
    ``v_k`` in total; with a multiplier ``μ_k = max_j(−d_j / c_kj)⁺`` on that sum the same duals
    stay feasible, so by weak duality ``c_i^\top z`` can fall by at most ``Σ_k μ_k v_k``; the proof
    counts only when that is within the margin too. Violated levels above ``i`` get multipliers:
    first the WLP's own weights, ``λ_k = ε_k / ε_i`` (the letter's check: the weighted objective
    with the levels below ``i`` dropped; one solve); if that fails and one level is violated, one
    ``λ`` from the interval the two levels' reduced costs allow, the sample with the most room.
    Either way the duals of ``c_i + Σ λ_k c_k`` are solved afresh and held to level ``i``'s
    tolerance, since a large ``λ`` magnifies rounding. When the duals fail, or when the basis proves
    nothing, :func:`basis_proves_level` returns False and the caller solves the check LP. It never
    reports a failure: only a check LP can find a better point.

    The reduced costs, in the LP ``min gᵀz, A z = s, l ≤ z ≤ u, L ≤ s ≤ U``: the row duals
    ``y = B⁻ᵀ g_B`` come from HiGHS's own factor of the basis (one BTRAN, ``g_B`` the basic
    variables' costs, 0 for a basic row), ``d = g − Aᵀy``. A basic column needs ``d = 0`` and a
    basic row ``y = 0`` (checked: a badly conditioned basis proves nothing); a nonbasic column at
    its lower bound ``d ≥ 0``, at its upper ``d ≤ 0``, free ``d = 0``, fixed any; a nonbasic row at
    its lower bound ``y ≥ 0``, at its upper ``y ≤ 0``, an equality any. Measured: on the dual-arm
    sequence the basis proves all but 8 of ~10 000 checks, on the mink stacks all but 16 of ~1700
    (with the clearance limit), on the letter's random family 76 % (564 of 747, 2–10 levels; 43 %
    with λ at the interval's end and no proof past one violated level above).

    Args:
        el: the elastic LP, with its own bounds (no sum row bounded).
        basic: the basic variables (column ``j`` as ``j``, row ``r`` as ``−1 − r``); only
            read without ``kept``.
        btran: ``rhs ↦ B⁻ᵀ rhs`` with that basis factored.
        z: the optimal point of that basis.
        i: the level to prove.
        v: each LP level's slack objective at ``z``.
        margins: each level's check margin (a level within it is quiet).
        kept: the same basis as the kept-basis check holds it (its statuses and LU): then
            the signs come from the statuses and the duals from that LU (fewer operations,
            the same conditions).
        weights: the weights ε the basis is optimal for; with violated levels above ``i``
            they give the multipliers tried first, ``λ_k = ε_k / ε_i`` (without them only
            one violated level above can be proved, by the interval's ``λ``).
    """
    vs = v.tolist() if isinstance(v, np.ndarray) else v
    ms = margins.tolist() if isinstance(margins, np.ndarray) else margins
    loud = [k for k in range(i) if not vs[k] <= ms[k]]  # (a NaN is loud)
    if kept is not None and (not loud or weights is not None):
        # The common case: the kept basis, the WLP's weights for violated levels above.
        if _kept_basis_proof(el, kept, i, loud, vs, ms, weights):
            return True
        if len(loud) != 1:
            return False
        weights = None  # tried: one violated level above is left to the interval's λ
    if len(loud) > 1 and weights is None:
        return False
    quiet = [a <= b for a, b in zip(vs, ms, strict=True)]
    ncol = el.shape[1]
    duals_of: Callable[[np.ndarray, float], np.ndarray | None]
    var = None
    if kept is None:
        assert basic is not None
        # Variables as [columns | rows]: a row's variable is its activity, its dual y_r.
        var = np.where(basic >= 0, basic, ncol - 1 - basic)

        def duals_of(g: np.ndarray, tol: float) -> np.ndarray | None:
            return _duals(el, g, tol, var, btran)

    else:
        duals_of = kept.duals
    if loud and weights is not None:
        # The letter's check first: the WLP objective down to level i, over ε_i (one solve;
        # it proved every such check on the dual-arm sequence).
        eps = np.asarray(weights).tolist()
        g = _level_objective(el, i)
        for k in loud:
            g += (eps[k] / eps[i]) * _level_objective(el, k)
        if _signs_hold(el, kept, var, z, i, quiet, vs, ms, [g], [_tol(el, i)], duals_of):
            return True
        if len(loud) > 1:
            return False
    objectives = [_level_objective(el, k) for k in [i, *loud]]
    tols = [_tol(el, k) for k in [i, *loud]]
    return _signs_hold(el, kept, var, z, i, quiet, vs, ms, objectives, tols, duals_of)


def _signs_hold(
    el: ElasticLP,
    kept: KeptDuals | None,
    var: np.ndarray | None,
    z: np.ndarray,
    i: int,
    quiet: list[bool],
    vs: list[float],
    ms: list[float],
    objectives: list[np.ndarray],
    tols: list[float],
    duals_of: Callable[[np.ndarray, float], np.ndarray | None],
) -> bool:
    """The sign test of :func:`basis_proves_level` for ``objectives[0]`` (one objective), or
    for ``objectives[0] + λ·objectives[1]`` with ``λ`` from the interval (two: level ``i``
    and its one violated level above)."""
    nrow = el.shape[0]
    duals = [duals_of(g, tol) for g, tol in zip(objectives, tols, strict=True)]
    if any(d is None for d in duals):
        return False  # the factor does not reproduce the basis: no proof from it
    tol0 = tols[0]
    lb, ub = el.bounds()
    open_ = lb != ub  # nonbasic and not fixed: carries a sign condition
    if var is not None:
        open_[var] = False  # (the kept statuses below name nonbasic variables only)
    quiet_above = [k for k in range(i) if quiet[k]]
    own = el.blocks[i].slack_cols
    if len(quiet_above) == i and own.size:  # every level above: slack columns n .. own[0]
        open_[el.n : int(own[0])] = False
    else:
        for k in quiet_above:  # held at ~0 by the check LP: no sign (the allowance is below)
            open_[el.blocks[k].slack_cols] = False
    d0: np.ndarray | None = duals[0]
    assert d0 is not None
    if kept is None:
        # Columns sit on their bound; a row's activity is recomputed: the nearer finite bound.
        values, row, col = el.entries()
        act = np.bincount(row, weights=values * z.take(col), minlength=nrow)
        value = np.concatenate([z, act])
        at_lo = np.abs(value - lb) <= np.abs(value - ub)
        at_lo &= lb > -np.inf
        at_hi = ~at_lo & (ub < np.inf)
        off = ~(at_lo | at_hi)  # a free nonbasic: its dual must vanish
        ge, le = (at_lo | off) & open_, (at_hi | off) & open_
    else:  # the statuses say where each nonbasic sits (a free one in both)
        ge, le = kept.at_lower & open_, kept.at_upper & open_
    a = np.concatenate([d0[ge], -d0[le]]) + tol0
    if len(objectives) == 2:
        d1 = duals[1]
        assert d1 is not None
        lam = _roomiest_lambda(a, np.concatenate([d1[ge], -d1[le]]))
        if lam is None:
            return False
        # The proof is for c_i + λ c_k itself: its duals solved afresh and held to level i's
        # tolerance. Combining the two dual vectors instead let a large λ magnify their
        # rounding into a false proof (random mink stacks: λ ≈ 2e14, level i left 1.6e-4 high;
        # a tolerance scaled by λ excused 8e-7 the same way).
        d0 = duals_of(objectives[0] + lam * objectives[1], tol0)
        if d0 is None:
            return False
        a = np.concatenate([d0[ge], -d0[le]]) + tol0
    if a.size and a.min() < 0.0:
        return False
    return _allowance(el, d0, quiet_above, vs) <= ms[i]


def kept_basis_proves_levels(
    el: ElasticLP, kept: KeptDuals, v: np.ndarray, weights: np.ndarray
) -> tuple[int, int] | None:
    """Adaptive WLP's checks of every violated level (but the last), top down, proved from
    the kept basis with the WLP's weights in one compiled call: ``(the first level not
    proved (−1: all were), how many were)``, or None without the kernels. Proofs as
    :func:`basis_proves_level`'s first attempt, with ``AdaptiveWLP._check``'s margins; a
    level not proved here goes to :func:`basis_proves_level` (its other multipliers) and
    then to its check LP."""
    kern = kernels.compiled()
    if kern is None or kept.csr is None:
        return None
    basis, factor = kept.basis, kept.factor
    first, proved = kern.adaptive_proofs(
        *kept.csr, factor.lu, factor.piv, basis.rows, basis.basic_cols, factor.open_sign,
        basis.free, el.n, el.slack_level, el.slack_cost, v,
        np.asarray(el.stats.norm_sum, dtype=float), weights, ADAPT_IMPROVEMENT,
        ADAPT_IMPROVEMENT_REL, ADAPT_BASIS_DUAL_TOL,
    )  # fmt: skip
    return int(first), int(proved)


def _kept_basis_proof(
    el: ElasticLP,
    kept: KeptDuals,
    i: int,
    loud: list[int],
    vs: Sequence[float],
    ms: Sequence[float],
    weights: np.ndarray | None,
) -> bool:
    """:func:`basis_proves_level` from the kept basis for ``g = c_i + Σ_loud (ε_k/ε_i) c_k``
    (just ``c_i`` when every level above is quiet): one solve for its duals, then the signs
    the kept statuses and this step's bounds ask for (``open_sign``; a free nonbasic ``d = 0``),
    the quiet levels' slack columns excepted, and their allowance."""
    blocks = el.blocks
    blk = blocks[i]
    cost, own = blk.slack_cost, blk.slack_cols
    tol = _tol(el, i)
    kern = kernels.compiled()
    if kern is not None and kept.csr is not None:  # the same proof in one compiled call
        p = len(vs)
        loud_mask = np.zeros(p, dtype=np.bool_)
        lam = np.zeros(p)
        if loud:
            assert weights is not None
            eps = weights.tolist()
            for k in loud:
                loud_mask[k] = True
                lam[k] = eps[k] / eps[i]
        basis, factor = kept.basis, kept.factor
        return bool(kern.kept_level_proof(
            *kept.csr, factor.lu, factor.piv, basis.rows, basis.basic_cols, factor.open_sign,
            basis.free, el.n, el.slack_level, el.slack_cost, i, loud_mask, lam,
            np.array(vs, dtype=float), tol, float(ms[i]),
        ))  # fmt: skip
    g = np.zeros(el.shape[1])
    g[own] = cost
    if loud:
        assert weights is not None
        eps = weights.tolist()
        for k in loud:
            g[blocks[k].slack_cols] = (eps[k] / eps[i]) * blocks[k].slack_cost
    d = kept.column_duals(g, tol)
    if d is None:
        return False  # the factor does not reproduce the basis: no proof from it
    w = d * kept.open_sign
    quiet_above = [k for k in range(i) if k not in loud]
    if not loud and own.size:  # the levels above own the slack columns n .. own[0]
        w[el.n : int(own[0])] = 0.0
    else:
        for k in quiet_above:
            w[blocks[k].slack_cols] = 0.0
    if w.size and w[w.argmin()] < -tol:
        return False
    free = kept.free  # free nonbasic variables: never fixed, never a slack
    if free.size and np.abs(d.take(free)).max() > tol:
        return False
    return _allowance(el, d, quiet_above, vs) <= ms[i]


def _allowance(
    el: ElasticLP, d: np.ndarray, quiet_above: Sequence[int], v: Sequence[float]
) -> float:
    """What the check LP's allowance ``v_k`` on the quiet levels above can buy at the duals
    ``d`` (module docstring)."""
    buy = 0.0
    for k in quiet_above:
        if v[k] > 0.0:
            blk = el.blocks[k]
            cost = blk.slack_cost
            rate = np.divide(-d[blk.slack_cols], cost, out=np.zeros(cost.size), where=cost > 0.0)
            buy += v[k] * max(float(rate.max(initial=0.0)), 0.0)
    return buy


def _level_objective(el: ElasticLP, k: int) -> np.ndarray:
    """Level ``k``'s slack costs over the variables ``[columns | rows]``."""
    nrow, ncol = el.shape
    blk = el.blocks[k]
    g = np.zeros(ncol + nrow)
    g[blk.slack_cols] = blk.slack_cost
    return g


def _tol(el: ElasticLP, k: int) -> float:
    """The dual tolerance of level ``k``'s objective: ``ADAPT_BASIS_DUAL_TOL`` of its largest
    cost."""
    cost = el.blocks[k].slack_cost
    top = float(cost[cost.argmax()]) if cost.size else 0.0
    return ADAPT_BASIS_DUAL_TOL * max(top, 1e-300)


def _duals(
    el: ElasticLP, g: np.ndarray, tol: float, var: np.ndarray, btran: Btran
) -> np.ndarray | None:
    """The duals of objective ``g`` over ``[columns | rows]`` (reduced costs, row duals) at
    the basis ``var``; None when the factor does not reproduce ``Bᵀy = g_B`` to ``tol`` after
    one refinement step."""
    nrow, ncol = el.shape
    values, row, col = el.entries()
    rhs = g.take(var)
    y = btran(rhs)
    by = np.empty(ncol + nrow)
    for _ in range(2):  # the solve, then one step of refinement if it is needed
        if y is None:
            return None
        by[:ncol] = np.bincount(col, weights=values * y.take(row), minlength=ncol)
        by[ncol:] = y
        res = rhs - by.take(var)  # Bᵀy − rhs: basic reduced costs and basic row duals
        if np.abs(res).max(initial=0.0) <= tol:
            by[:ncol] = g[:ncol] - by[:ncol]  # d = g − Aᵀy on columns; y on rows
            return by
        corr = btran(res)
        y = None if corr is None else y + corr
    return None


def _roomiest_lambda(a: np.ndarray, b: np.ndarray) -> float | None:
    """A ``λ ≥ 0`` with ``a + λ·b ≥ 0`` everywhere and the most room, or None if there is none.

    The feasible ``λ`` form an interval ``[lo, hi]``; at its ends some ``a_j + λ b_j`` is 0, so
    the duals solved afresh for ``c_i + λ c_k`` miss their sign there by rounding (measured: 396
    of 682 proofs with a violated level above failed at ``λ = lo``). ``min_j (a_j + λ b_j)`` is
    concave in ``λ``: it is sampled on a grid from ``lo`` towards ``hi`` (``1e3·max(lo, 1)`` when
    unbounded, since a larger ``λ`` only magnifies rounding) and the best sample is taken.
    """
    pos, neg, zero = b > 0.0, b < 0.0, b == 0.0
    if np.any(a[zero] < 0.0):
        return None
    lo = max(0.0, float(np.max(-a[pos] / b[pos], initial=0.0)))
    hi = float(np.min(a[neg] / -b[neg], initial=np.inf))
    if lo > hi:
        return None
    top = hi if hi < np.inf else 1e3 * max(lo, 1.0)
    grid = lo + (top - lo) * _LAMBDA_STEPS
    room = (a[:, None] + b[:, None] * grid).min(axis=0, initial=np.inf)
    best = int(room.argmax())
    return float(grid[best]) if room[best] >= 0.0 else None


# Where between lo and hi λ is sampled (fractions of the interval).
_LAMBDA_STEPS = np.array([0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0])
