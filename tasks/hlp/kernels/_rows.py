"""The kernels (numba) over rows: the elastic LP's soft rows refreshed, and what a result
reports at x (hqp's DAQP hierarchy: :mod:`._hqp`).

:func:`refresh_soft` does numpy's element-wise products in numpy's order, so its numbers are
the numpy path's bit for bit; :func:`report_values` sums its dot products in a loop, not as
BLAS does (``KERNEL_MATCH_RELATIVE``): reports only, never a method's input.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def report_values(
    x: np.ndarray,
    A: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    lid: np.ndarray,
    keep: np.ndarray,
    use_keep: bool,
    p: int,
    l1: bool,
    zero_rows: np.ndarray,
    hard: bool,
    x_lb: np.ndarray,
    x_ub: np.ndarray,
    Ah: np.ndarray,
    row_lb: np.ndarray,
    row_ub: np.ndarray,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """``(x finite, violations, hard violation)``: :meth:`ElasticLP.violations_at` (the
    all-zero rows' constant ``zero_rows`` added) and :meth:`ElasticLP.hard_violation_at`
    (NaN unless ``hard``) in one call; violations and NaN when ``x`` is not finite."""
    out = np.zeros(p)
    for j in range(x.size):
        if not np.isfinite(x[j]):
            return False, out, np.nan
    m, n = A.shape
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        v = max(lb[i] - s, 0.0) + max(s - ub[i], 0.0)
        if use_keep and not keep[i]:
            v = 0.0
        out[lid[i]] += v
    if l1:
        s = 0.0
        for j in range(x.size):
            s += abs(x[j])
        out[p - 1] = s
    if use_keep:
        for k in range(p):
            out[k] += zero_rows[k]
    if not hard:
        return True, out, np.nan
    worst = 0.0
    for j in range(x.size):
        worst = max(worst, x_lb[j] - x[j], x[j] - x_ub[j])
    m, n = Ah.shape
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += Ah[i, j] * x[j]
        worst = max(worst, row_lb[i] - s, s - row_ub[i])
    return True, out, worst


@njit(cache=True, nogil=True)
def refresh_soft(
    As: np.ndarray,
    lbs: np.ndarray,
    ubs: np.ndarray,
    nrm: np.ndarray,
    off_s: np.ndarray,
    has_p: np.ndarray,
    has_q: np.ndarray,
    row_lb: np.ndarray,
    row_ub: np.ndarray,
    values: np.ndarray,
    pos_s: np.ndarray,
    s_flat: np.ndarray,
    s_row: np.ndarray,
    slack_cost: np.ndarray,
    slack_row: np.ndarray,
    pos_sum: np.ndarray,
    seg_start: np.ndarray,
    zero_norm: float,
):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
    """:meth:`ElasticLP.refresh`'s pattern check and :meth:`ElasticLP._refresh_soft` when
    every row has a direction, given the rows' norms ``nrm`` (numpy's, so that the LP's
    numbers are the reference's bit for bit): ``(fit, the smallest norm per level
    segment)``, ``fit`` 0 (the step does not fit the pattern), 1 (written) or 2 (a row under
    ``zero_norm``: nothing written, the numpy path's case)."""
    m, n = As.shape
    nseg = seg_start.size
    mins = np.full(nseg, np.inf)
    for f in off_s:
        r = f // n
        if As[r, f - r * n] != 0.0:
            return 0, mins
    for i in range(m):
        if np.isfinite(lbs[i]) != has_p[i] or np.isfinite(ubs[i]) != has_q[i]:
            return 0, mins
    for i in range(m):
        if not nrm[i] >= zero_norm:
            return 2, mins
    seg = -1
    inv = np.empty(m)
    for i in range(m):
        while seg + 1 < nseg and seg_start[seg + 1] <= i:
            seg += 1
        mins[seg] = min(mins[seg], nrm[i])
        inv[i] = 1.0 / nrm[i]
        row_lb[i] = lbs[i] * inv[i]
        row_ub[i] = ubs[i] * inv[i]
    for e in range(pos_s.size):
        f = s_flat[e]
        r = f // n
        values[pos_s[e]] = As[r, f - r * n] * inv[s_row[e]]
    for e in range(slack_row.size):
        cost = nrm[slack_row[e]]
        slack_cost[e] = cost
        values[pos_sum[e]] = cost
    return 1, mins
