"""What the fused wlp step reads and writes of an elastic LP (:class:`FusedRefresh`).

The fused step (:mod:`taskstack.hlp.methods.wlp_fused`) refreshes the LP inside its kernel;
these methods hand it the LP's arrays and, once it wrote the soft rows, keep what
:meth:`ElasticLP.refresh` keeps besides the LP's numbers.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.settings import Regularization

_F64 = np.dtype(np.float64)
_ALL = np.ones(0, dtype=np.bool_)  # the report's ``keep`` when every row is kept (unread)


def _vector(v: np.ndarray) -> bool:
    return v.flags.c_contiguous and v.dtype == _F64


def kernel_layout(rows: Rows) -> bool:
    """``rows`` in the layout the kernels were compiled for (C-contiguous float64): another
    one would compile anew, seconds in the middle of a loop, so it takes the numpy path."""
    A, lb, ub = rows
    return (A.flags.c_contiguous and lb.flags.c_contiguous and ub.flags.c_contiguous
            and A.dtype == _F64 and lb.dtype == _F64 and ub.dtype == _F64)  # fmt: skip


class FusedRefresh:
    """:class:`taskstack.hlp.elastic.ElasticLP`'s side of the fused wlp step."""

    _fused: tuple[Any, ...] | None
    problem: HierarchicalProblem | None

    def fused_ready(self, problem: HierarchicalProblem) -> bool:
        """``problem`` can be refreshed by the kernel: it is the object this LP was last
        refreshed for, every level has rows, the layouts are the kernels'; its kept hard rows
        are then refreshed (False: :meth:`refresh`). The kernel's other arguments:
        :meth:`fused_static`."""
        lp: Any = self
        soft = problem.stacked
        if (problem is not self.problem or not lp._seg_all or not lp.lp_values
                or soft is None or soft.m != lp._mp or not lp._mp
                or not kernel_layout(soft) or not kernel_layout(problem.hard)
                or not _vector(problem.x_lb) or not _vector(problem.x_ub)):  # fmt: skip
            return False
        if lp.n_hard_rows:
            lp._refresh_hard(*problem.hard)
        return True

    def fused_static(self) -> tuple[Any, ...]:
        """The kernel's arguments fixed with the compiled structure, in its order
        (:func:`taskstack.hlp.kernels._wlp.wlp_kept_step`, from ``off_h`` to ``hard_ub``)."""
        kept = self._fused
        if kept is not None:
            return kept
        lp: Any = self
        nh, mp, nsp = lp.n_hard_rows, lp._mp, lp._nslack_p
        st = lp.stats
        i64 = [np.asarray(a, dtype=np.int64) for a in (lp._off_h, lp._h_zero, lp._h_single,
                                                       lp._h_single_col)]  # fmt: skip
        kept = self._fused = (
            *i64, lp._off_s, lp._has_p_rows, lp._has_q_rows, lp._row_lb[nh : nh + mp],
            lp._row_ub[nh : nh + mp], lp._values, lp._pos_s, lp._s_flat, lp._s_row,
            lp.slack_cost[:nsp], lp._slack_row, lp._pos_sum, lp._seg_start,
            np.array(st.norm_sum, dtype=float), np.array(st.norm_min, dtype=float),
            lp.slack_level, lp.slack_cost, lp._lb_all, lp._ub_all, lp._starts, lp._index,
            lp._lid, _ALL, lp.regularization == Regularization.L1, lp._no_zero_rows, lp.x_lb,
            lp.x_ub, lp._hard_A, lp._row_lb[:nh], lp._row_ub[:nh],
        )  # fmt: skip
        return kept

    @property
    def fused_segments(self) -> int:
        """How many levels of the problem have soft rows (the kernel's per-level sums)."""
        lp: Any = self
        return int(lp._seg_start.size)

    def fused_done(
        self, soft: Rows, nrm: np.ndarray, seg_sum: np.ndarray, mins: np.ndarray
    ) -> None:
        """After the kernel wrote the soft rows of :meth:`fused_ready`'s problem: what
        :meth:`refresh` keeps besides the LP's numbers (the level figures, the shared rows;
        ``nrm``, the soft rows' norms, is kept as ``soft_norms``)."""
        lp: Any = self
        lp._soft = soft
        lp._soft_stats(nrm, seg_sum.tolist(), mins.tolist())
        lp._dense = None
        lp._hard_dense = None
