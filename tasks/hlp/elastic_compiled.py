"""``ElasticLP.refresh`` without the LP's numbers (hqp's plans) in one compiled call.

hqp reads only the folded box, the unit hard rows and the soft rows' norms of its plan
(``ElasticLP(lp_values=False)``). :func:`refresh_compiled` writes them with one kernel
(:mod:`taskstack.hlp.kernels._hqp_refresh`) on the norms numpy's ``vecdot`` gives, so the plan
holds the numpy refresh's numbers bit for bit (``tests/hlp/test_hqp_report.py``); a step the
kernel finds unusual (an entry off the pattern, a zero or vanished hard row, crossing bounds)
is refreshed again by the numpy code, which says what went wrong.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.elastic_fused import kernel_layout
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.settings import RateBounds
from taskstack.tolerances import ZERO_ROW_NORM

_DONE, _UNUSUAL = 0, 2  # (hqp_refresh's REFRESHED and UNUSUAL)
_module: list[ModuleType] = []


def refresh_compiled(
    el: Any, problem: HierarchicalProblem, soft: Rows, rate_bounds: RateBounds | None
) -> bool:
    """``el.refresh(problem, rate_bounds)`` of a plan without LP numbers, ``soft`` its stacked
    soft rows; False where the kernels are off, an array is not in their layout or the step
    is unusual (the caller's numpy code then refreshes it from the start). The call's arrays
    are the problem's and the plan's: gathered once per problem object (a control loop
    refills one), the rate box's each step.

    Args:
        el: the :class:`~taskstack.hlp.elastic.ElasticLP` (``lp_values=False``).
        problem: the step (sizes already checked against the structure).
        soft: its soft rows stacked (the problem's buffer or the plan's).
        rate_bounds: the step's rate box, if any.
    """
    if kernels.compiled() is None:
        return False
    kept = el.__dict__.get("_compiled_refresh")
    if kept is not None and kept[0] is problem and kept[1] is soft and rate_bounds is None:
        args = kept[2]
    else:
        args = _arguments(el, problem, soft, rate_bounds)
        if args is None:
            return False
        if rate_bounds is None:
            el._compiled_refresh = (problem, soft, args)
    if el.n_hard_rows:
        Am = problem.hard.A[el._h_multi_rows]  # (numpy's norms: the rows _refresh_hard takes)
        sq_h = np.vecdot(Am, Am)
    else:
        Am, sq_h = el._hard_A, el._no_zero_rows[:0]
    nrm = np.vecdot(soft.A, soft.A)  # made the norms in place
    code = _kernel().hqp_refresh(nrm, Am, sq_h, *args)
    if code == _UNUSUAL:
        return False
    el.soft_norms = nrm  # ‖a‖ of each of the problem's soft rows (shared: do not write)
    if code == _DONE:
        el._keep, el._any_zero_row = None, False
        el.zero_row_violation = el._no_zero_rows
    else:
        el._refresh_zero_rows(soft, nrm)
    return True


def _arguments(
    el: Any, problem: HierarchicalProblem, soft: Rows, rate_bounds: RateBounds | None
) -> tuple[object, ...] | None:
    """``hqp_refresh``'s arguments after the norms (None: an array not in the kernels'
    layout, which would compile anew)."""
    hard = problem.hard
    x_lb, x_ub = problem.x_lb, problem.x_ub
    if not (kernel_layout(soft) and kernel_layout(hard) and _vectors(x_lb, x_ub)):
        return None
    rate, r_lb, r_ub = False, x_lb, x_ub
    if rate_bounds is not None:
        rate = True
        r_lb, r_ub = rate_bounds.box()
        if not _vectors(r_lb, r_ub):
            return None
    off_h, h_zero, h_single, h_col = (np.asarray(a, dtype=np.int64) for a in (
        el._off_h, el._h_zero, el._h_single, el._h_single_col))  # fmt: skip
    nh = el.n_hard_rows
    return (hard.A, hard.lb, hard.ub, off_h, x_lb, x_ub, rate, r_lb, r_ub, h_zero, h_single,
            h_col, el.x_lb, el.x_ub, np.asarray(el.hard_row_index, dtype=np.int64), el._hard_A,
            el._row_lb[:nh], el._row_ub[:nh], ZERO_ROW_NORM)  # fmt: skip


def _vectors(*vs: np.ndarray) -> bool:
    """Every ``v`` a C-contiguous float64 vector (the kernels' layout)."""
    return all(v.flags.c_contiguous and v.dtype == np.float64 and v.ndim == 1 for v in vs)


def _kernel() -> ModuleType:
    """:mod:`taskstack.hlp.kernels._hqp_refresh`, imported once the kernels are loaded (the
    import statement itself costs about what the refresh's arithmetic does)."""
    if not _module:
        from taskstack.hlp.kernels import _hqp_refresh

        assert (_hqp_refresh.REFRESHED, _hqp_refresh.UNUSUAL) == (_DONE, _UNUSUAL)
        _module.append(_hqp_refresh)
    return _module[0]
