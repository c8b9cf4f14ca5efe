"""Dual simplex pivots from a kept basis the check refused, before HiGHS is run.

When a control step's row bounds move, the last optimal basis usually stays dual feasible and
turns primal infeasible by a little: 1–5 dual simplex pivots reach the new optimum. HiGHS does
them as well, but after its fixed cost per ``run`` (model pass, scaling, factor, its checks:
~90 µs inside a control step on the dual arm's 35 × 76 LP), several times the pivots' own.
:func:`pivot_kept` runs them in one compiled call (:mod:`taskstack.hlp.kernels._pivots`) and
accepts the result only by the kept-basis check itself (HiGHS's optimality conditions and
tolerances), so a pivoted basis is an optimal basis of the LP by the same criterion as a kept
one; anything else is None and HiGHS runs from the original basis, as without the pivots.
"""

from __future__ import annotations

from types import ModuleType
from typing import NamedTuple

import highspy
import numpy as np
from taskstack.hlp.backends.kept_basis import _HUGE, CheckedBasis, KeptBasis
from taskstack.hlp.model import RowwiseLP
from taskstack.tolerances import (
    KEPT_PIVOT_HARRIS,
    KEPT_PIVOT_MIN,
    KEPT_PIVOTS_PER_ROW,
    LP_DUAL_FEASIBILITY,
    LP_PRIMAL_FEASIBILITY,
)

# The kernel's outcome codes (kernels._pivots, not imported here: it imports numba).
PIVOTS_ACCEPTED, PIVOTS_REFUSED, PIVOT_OUTCOMES = 0, 5, 6
PIVOT_OUTCOME_NAMES = ("accepted", "dual infeasible start", "cap", "singular or not finite",
                       "no entering variable", "check refused")  # fmt: skip

# [s] one pivot's factor and solves per rows³ of the LP, with margin: a pivot inside a dual-arm
# control step (35 rows, a basis block of ~29) took ~8 µs, 0.19 ns per row³.
PIVOT_SECONDS_PER_ROW3 = 1e-9
_STATUSES = tuple(highspy.HighsBasisStatus(i) for i in range(5))  # by HiGHS's code
_enabled = True


def enabled() -> bool:
    """True when a refused kept basis is pivoted from (with the kernels on) before HiGHS runs."""
    return _enabled


def set_enabled(flag: bool) -> None:
    """Pivot from refused kept bases (True) or hand them to HiGHS at once (False: what
    ``taskstack bench pivots`` compares)."""
    global _enabled
    _enabled = bool(flag)


class Pivoted(NamedTuple):
    """The optimal basis the pivots reached, in each form :class:`HighsLP` keeps."""

    kept: KeptBasis  # its statuses (``kept.status``) make the HighsBasis when one is needed
    factor: CheckedBasis
    pivots: int


def pivot_cap(nrow: int, budget_s: float = float("inf")) -> int:
    """The most pivots on an LP of ``nrow`` rows before HiGHS takes over: ``KEPT_PIVOTS_PER_ROW``
    per row, and no more than ``budget_s`` pays for at ``PIVOT_SECONDS_PER_ROW3`` each (the
    kernel does not read a clock; 0: no pivots, HiGHS gets the budget)."""
    affordable = budget_s / (PIVOT_SECONDS_PER_ROW3 * max(nrow, 1) ** 3)
    return int(max(0.0, min(KEPT_PIVOTS_PER_ROW * nrow, affordable)))


def pivot_kept(
    kern: ModuleType, lp: RowwiseLP, kept: KeptBasis, bounds: np.ndarray, cap: int
) -> tuple[int, int, Pivoted | None]:
    """At most ``cap`` pivots from ``kept`` on ``lp`` (``bounds`` its ``[lb | ub | 0]``): the
    kernel's outcome code, the pivots taken and, when the check accepted the final basis, that
    basis."""
    ncol = lp.shape[1]
    code, status, pivots, u, y, lu, piv, open_sign, obj, sets = kern.dual_pivots(
        lp.starts, lp.index, lp.values, lp.c, bounds, kept.status, LP_PRIMAL_FEASIBILITY,
        LP_DUAL_FEASIBILITY, _HUGE, cap, KEPT_PIVOT_HARRIS, KEPT_PIVOT_MIN,
    )  # fmt: skip
    if code != PIVOTS_ACCEPTED:
        return code, int(pivots), None
    factor = CheckedBasis(u[:ncol], y, obj, lu, piv, open_sign)
    done = Pivoted(KeptBasis.of_sets(status, ncol, sets), factor, int(pivots))
    return code, done.pivots, done


def highs_basis(status: np.ndarray, ncol: int) -> highspy.HighsBasis:
    """The statuses ``status`` over ``[columns | rows]`` as a basis HiGHS takes (``setBasis``;
    as many basic variables as rows, so not alien)."""
    basis = highspy.HighsBasis()
    codes = status.tolist()
    basis.col_status = [_STATUSES[i] for i in codes[:ncol]]
    basis.row_status = [_STATUSES[i] for i in codes[ncol:]]
    basis.alien = False
    basis.valid = True
    return basis
