"""The weighted LP's kept-basis step in one compiled call: refresh, weights, check, report.

A wlp control step that the kept basis answers ran three kernels and ~30 numpy calls between
them (the soft rows' refresh, eq. 8's weights, the cost vector, the bounds HiGHS would get, the
check, the report). :func:`wlp_kept_step` does that chain in one call, calling the same kernels
(:func:`refresh_soft`, :func:`check_basis`, :func:`report_values`) and doing the same products
in the same order as the numpy code around them, so its numbers are the unfused path's bit for
bit (``tests/hlp/test_wlp_fused.py``). The kernels it calls live in :mod:`._lp` and
:mod:`._rows`; numba's disk cache tracks only this file, so in a working tree a change to
those needs this module's ``*.nbi``/``*.nbc`` in ``__pycache__`` removed (an installed
package's files all change together).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from taskstack.hlp.kernels._lp import adaptive_proofs, check_basis
from taskstack.hlp.kernels._rows import refresh_soft, report_values

# What wlp_kept_step's first return value says.
MISFIT = 0  # the unfused path must refresh (the pattern, a vanished row, a conflict)
HEAVY = 1  # the LP written, the weights over the limit: the unfused path reports it
REJECTED = 2  # the LP written, the kept basis not optimal for it
ANSWERED = 3  # the kept basis is optimal: its point is the answer
UNCHECKED = 4  # the LP written, not checked (a coefficient HiGHS rejects) or a proof failed


@njit(cache=True, nogil=True)
def _nan_max(a: float, b: float) -> float:  # pragma: no cover - compiled
    """``np.maximum`` of two floats (a NaN wins)."""
    if a != a or b != b:
        return a + b
    return a if a >= b else b


@njit(cache=True, nogil=True)
def _nan_min(a: float, b: float) -> float:  # pragma: no cover - compiled
    """``np.minimum`` of two floats (a NaN wins)."""
    if a != a or b != b:
        return a + b
    return a if a <= b else b


@njit(cache=True, nogil=True)
def fold_box(
    A_h: np.ndarray,
    lb_h: np.ndarray,
    ub_h: np.ndarray,
    off_h: np.ndarray,
    p_lb: np.ndarray,
    p_ub: np.ndarray,
    rate: bool,
    r_lb: np.ndarray,
    r_ub: np.ndarray,
    h_zero: np.ndarray,
    h_single: np.ndarray,
    h_col: np.ndarray,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """``ElasticLP.refresh``'s hard pattern check and ``_fold`` (box ∩ rate box ∩ singleton
    hard rows) when nothing unusual happens; False otherwise (an entry off the pattern, a
    zero or vanished hard row, crossing bounds): the unfused path then says what."""
    n = x_lb.size
    flat = A_h.reshape(-1)
    for f in off_h:
        if flat[f] != 0.0:
            return False
    for j in range(n):
        x_lb[j], x_ub[j] = p_lb[j], p_ub[j]
        if rate:
            x_lb[j] = _nan_max(x_lb[j], r_lb[j])
            x_ub[j] = _nan_min(x_ub[j], r_ub[j])
    for r in h_zero:
        if lb_h[r] > 0.0 or ub_h[r] < 0.0:
            return False
    for e in range(h_single.size):
        r, j = h_single[e], h_col[e]
        a = A_h[r, j]
        if a == 0.0:
            return False
        lo, hi = (lb_h[r], ub_h[r]) if a > 0 else (ub_h[r], lb_h[r])
        x_lb[j] = _nan_max(x_lb[j], lo / a)
        x_ub[j] = _nan_min(x_ub[j], hi / a)
    for j in range(n):  # noqa: SIM110 - (a loop numba compiles)
        if x_lb[j] > x_ub[j]:
            return False
    return True


@njit(cache=True, nogil=True)
def wlp_kept_step(
    As: np.ndarray,
    lbs: np.ndarray,
    ubs: np.ndarray,
    A_h: np.ndarray,
    lb_h: np.ndarray,
    ub_h: np.ndarray,
    p_lb: np.ndarray,
    p_ub: np.ndarray,
    rate: bool,
    r_lb: np.ndarray,
    r_ub: np.ndarray,
    gammas: np.ndarray,
    c: np.ndarray,
    lbub: np.ndarray,
    src: np.ndarray,
    rows: np.ndarray,
    bc: np.ndarray,
    col_pos: np.ndarray,
    sign: np.ndarray,
    free: np.ndarray,
    off_h: np.ndarray,
    h_zero: np.ndarray,
    h_single: np.ndarray,
    h_col: np.ndarray,
    off_s: np.ndarray,
    has_p: np.ndarray,
    has_q: np.ndarray,
    row_lb_s: np.ndarray,
    row_ub_s: np.ndarray,
    values: np.ndarray,
    pos_s: np.ndarray,
    s_flat: np.ndarray,
    s_row: np.ndarray,
    slack_cost_p: np.ndarray,
    slack_row: np.ndarray,
    pos_sum: np.ndarray,
    seg_start: np.ndarray,
    norm_sum: np.ndarray,
    norm_min: np.ndarray,
    slack_level: np.ndarray,
    slack_cost: np.ndarray,
    lb_all: np.ndarray,
    ub_all: np.ndarray,
    starts: np.ndarray,
    index: np.ndarray,
    lid: np.ndarray,
    keep: np.ndarray,
    l1: bool,
    zero_rows: np.ndarray,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    hard_A: np.ndarray,
    hard_lb: np.ndarray,
    hard_ub: np.ndarray,
    u_out: np.ndarray,
    y_out: np.ndarray,
    lu_out: np.ndarray,
    piv_out: np.ndarray,
    open_out: np.ndarray,
    eps: np.ndarray,
    viol_out: np.ndarray,
    mins_out: np.ndarray,
    nrm: np.ndarray,
    seg_sum: np.ndarray,
    zero_norm: float,
    max_weight: float,
    ptol: float,
    dtol: float,
    huge: float,
    large_matrix: float,
    rtol: float,
    proofs: bool,
    imp_abs: float,
    imp_rel: float,
    proof_tol: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """One kept-basis wlp step: ``(code, basic columns, objective, hard violation, x, level
    checks proved)``; the
    factor, the duals, the weights and the violations go into the ``*_out`` buffers and
    ``eps``, the soft rows' norms and their per-level sums into ``nrm``, ``seg_sum``. The
    arguments: the step's (its rows, box, rate box, γ), the LP's cost and
    bound buffers, the kept basis' (``KeptBasis.check_arrays``), then the compiled LP's
    (``FusedRefresh.fused_static``), the buffers and the tolerances.

    1. ``fold_box`` (the column bounds); the soft rows' norms, summed in a loop (not as numpy's
       ``vecdot`` and ``add.reduceat`` sum: ``KERNEL_MATCH_RELATIVE``), then ``refresh_soft``;
       the levels' ``norm_sum``/``norm_min`` (every level of the problem has rows: segment
       ``j`` is level ``j``; the ℓ1 level's stay as they are).
    2. ``heuristic_weights`` (no ℓ2 term below), ``ElasticLP.weighted_costs`` into ``c``.
    3. ``HighsLP.load``'s copies: ``[lb | ub]`` of ``[columns | rows]`` into ``lbub``.
    4. ``check_basis`` on the loaded numbers (none if a coefficient is ≥ ``large_matrix``).
    5. ``report_values`` at ``x = u[:n]``, the hard level's violation included.
    6. With ``proofs`` (adaptive WLP): ``adaptive_proofs`` from the accepted basis with these
       weights, every violated level's check (``UNCHECKED`` if one is not proved).
    """
    p = gammas.size
    n = x_lb.size
    ncol = c.size
    nvar = lb_all.size
    none = np.empty(0)
    if not fold_box(A_h, lb_h, ub_h, off_h, p_lb, p_ub, rate, r_lb, r_ub, h_zero, h_single,
                    h_col, x_lb, x_ub):  # fmt: skip
        return MISFIT, 0, 0.0, np.nan, none, 0
    m, nx = As.shape
    nseg = seg_start.size
    for i in range(m):
        t = 0.0
        for j in range(nx):
            t += As[i, j] * As[i, j]
        nrm[i] = np.sqrt(t)
    for g in range(nseg):
        end = seg_start[g + 1] if g + 1 < nseg else m
        t = 0.0
        for i in range(seg_start[g], end):
            t += nrm[i]
        seg_sum[g] = t
    fit, mins = refresh_soft(As, lbs, ubs, nrm, off_s, has_p, has_q, row_lb_s, row_ub_s, values,
                             pos_s, s_flat, s_row, slack_cost_p, slack_row, pos_sum, seg_start,
                             zero_norm)  # fmt: skip
    if fit != 1:
        return MISFIT, 0, 0.0, np.nan, none, 0
    for j in range(seg_sum.size):
        norm_sum[j] = seg_sum[j]
        norm_min[j] = mins_out[j] = mins[j]
    below = 0.0  # heuristic_weights, as its loop of Python floats has it
    top = 1.0
    for i in range(p - 1, -1, -1):
        nm = norm_min[i]
        e = (gammas[i] * below / nm if nm > 0.0 else np.inf) if below > 0.0 else 1.0
        eps[i] = e
        top = max(top, e)
        below += e * norm_sum[i]
    if top > max_weight:
        return HEAVY, 0, 0.0, np.nan, none, 0
    for j in range(n):
        c[j] = 0.0
    for j in range(ncol - n):
        c[n + j] = eps[slack_level[j]] * slack_cost[j]
    for i in range(nvar):
        lbub[i] = lb_all[i]
        lbub[nvar + i] = ub_all[i]
    big = 0.0
    for e in range(values.size):
        big += values[e] * values[e]
    if not big < large_matrix * large_matrix:
        return UNCHECKED, 0, 0.0, np.nan, none, 0
    ok, u, y, lu, piv, open_sign, obj = check_basis(
        starts, index, values, c, lbub, src, rows, bc, col_pos, sign, free, ptol, dtol, huge, rtol
    )
    if not ok:
        return REJECTED, 0, 0.0, np.nan, none, 0
    x = u[:n].copy()
    fin, viol, worst = report_values(x, As, lbs, ubs, lid, keep, False, p, l1, zero_rows, True,
                                     x_lb, x_ub, hard_A, hard_lb, hard_ub)  # fmt: skip
    if not fin:  # pragma: no cover - the check accepts finite points only
        return REJECTED, 0, 0.0, np.nan, none, 0
    k = bc.size
    proved = 0
    if proofs:
        v = np.zeros(p)  # each level's slack objective at the point (ElasticLP.level_values)
        for j in range(ncol - n):
            v[slack_level[j]] += slack_cost[j] * u[n + j]
        first, proved = adaptive_proofs(starts, index, values, lu, piv, rows, bc, open_sign,
                                        free, n, slack_level, slack_cost, v, norm_sum, eps,
                                        imp_abs, imp_rel, proof_tol)  # fmt: skip
        if first >= 0:
            return UNCHECKED, 0, 0.0, np.nan, none, 0
    u_out[:] = u
    y_out[:] = y
    open_out[:] = open_sign
    viol_out[:] = viol
    lu_out[: k * k] = lu.reshape(-1)
    piv_out[:k] = piv
    return ANSWERED, k, obj, worst, x, proved


def warm_up() -> None:
    """Compile (or load) the kernels with the layouts the solver passes; the call stops at its
    first test (a hard coefficient off the pattern)."""
    f, i, b = np.ones(1), np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.bool_)
    i32 = np.zeros(1, dtype=np.int32)
    A = np.ones((1, 1))
    g = np.ones(1)
    g.setflags(write=False)  # γ is read-only (kept by WeightedLP): another layout
    step = (A, f, f, A, f, f, f, f, False, f, f, g, f, f, i, i, i, i, f, i)
    plan = (i, i, i, i, i, b, b, f, f, f, i, i, i, f, i, i, i, f, f, i, f, f, f, i32, i32, i, b,
            True, f, f, f, A, f, f)  # fmt: skip
    out = (f, f, f, i32, f, f, f, f, f, f)
    tols = (1e-12, 1e9, 1e-7, 1e-7, 1e20, 1e15, 1e-14, True, 1e-9, 1e-9, 1e-10)
    wlp_kept_step(*step, *plan, *out, *tols)


KERNELS = (wlp_kept_step,)  # (:func:`taskstack.hlp.kernels.cached` reads their cache index)
