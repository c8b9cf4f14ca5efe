"""The kernel (numba) of hqp's plan refresh: ``ElasticLP.refresh`` without the LP's numbers.

hqp reads only the folded box, the unit hard rows and the soft rows' norms of its plan
(``ElasticLP(lp_values=False)``); :func:`hqp_refresh` writes them in one call — ``fold_box`` of
the fused wlp step, the hard rows' products, the soft norms' zero test — on the norms numpy's
``vecdot`` gives, so its numbers are the numpy path's bit for bit
(``tests/hlp/test_hqp_report.py``). numba's disk cache tracks only this file: in a working tree
a change to ``_wlp.fold_box`` needs this module's ``*.nbi``/``*.nbc`` in ``__pycache__``
removed. Apart from :mod:`._hqp` because ``_wlp`` imports ``_lp``, which imports ``_hqp``.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from taskstack.hlp.kernels._wlp import fold_box

# What hqp_refresh returns.
REFRESHED = 0  # box, hard rows and soft norms written; every soft row has a direction
ZERO_ROWS = 1  # the same, but a soft row has no direction: numpy's zero-row bookkeeping
UNUSUAL = 2  # off the pattern, a zero or vanished hard row, crossing bounds: numpy's refresh


@njit(cache=True, nogil=True)
def hqp_refresh(
    sq: np.ndarray,
    Am: np.ndarray,
    sq_h: np.ndarray,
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
    h_rows: np.ndarray,
    hard_A: np.ndarray,
    row_lb: np.ndarray,
    row_ub: np.ndarray,
    zero_norm: float,
) -> int:  # pragma: no cover - compiled
    """``ElasticLP.refresh`` with ``lp_values=False`` on the step's squared row norms (numpy's
    ``vecdot``: ``sq`` of the soft rows, made their norms in place; ``sq_h`` of the kept hard
    rows ``Am``, problem rows ``h_rows``): ``fold_box``, the hard rows divided by their norms
    (numpy's products), the soft norms' zero test. Returns :data:`REFRESHED`,
    :data:`ZERO_ROWS` or :data:`UNUSUAL` (numpy's code then refreshes from the start)."""
    if not fold_box(A_h, lb_h, ub_h, off_h, p_lb, p_ub, rate, r_lb, r_ub, h_zero, h_single,
                    h_col, x_lb, x_ub):  # fmt: skip
        return UNUSUAL
    nh, n = Am.shape
    for i in range(nh):  # (np.sqrt and a compiled sqrt both round correctly: the same norms)
        if not np.sqrt(sq_h[i]) >= zero_norm:
            return UNUSUAL
    for i in range(nh):
        inv = 1.0 / np.sqrt(sq_h[i])
        for j in range(n):
            hard_A[i, j] = Am[i, j] * inv
        r = h_rows[i]
        row_lb[i] = lb_h[r] * inv
        row_ub[i] = ub_h[r] * inv
    code = REFRESHED
    for i in range(sq.size):
        sq[i] = np.sqrt(sq[i])
        if not sq[i] >= zero_norm:
            code = ZERO_ROWS
    return code


def warm_up() -> None:
    """Call the kernel once with the layouts ``ElasticLP`` passes (loads it, or compiles it)."""
    A, x = np.ones((1, 2)), np.zeros(2)
    f0, i0 = np.zeros(0), np.zeros(0, dtype=np.int64)
    hqp_refresh(np.ones(1), A[:0], f0, A[:0], f0, f0, i0, x, x, False, x, x, i0, i0, i0, x.copy(),
                x.copy(), i0, A[:0].copy(), f0.copy(), f0.copy(), 1e-12)  # fmt: skip


KERNELS = (hqp_refresh,)  # (:func:`taskstack.hlp.kernels.cached` reads their cache index)
