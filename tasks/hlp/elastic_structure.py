"""The structure of the elastic LP: columns, rows and the CSR pattern, fixed when compiled.

For a hierarchy with hard rows, box bounds and relaxable levels ``k = 1..p`` (ℓ1
regularisation appended as a last level ``x = 0``), one LP carries all of it:

* columns ``z = [x | slacks of level 1 | … | slacks of level p]``;
* every soft row ``lb ≤ a·x ≤ ub`` is scaled to unit norm (``â = a/‖a‖``) and relaxed by
  ``p, q ≥ 0``: ``lb/‖a‖ ≤ â·x + p − q ≤ ub/‖a‖``; ``p`` exists only when ``lb`` is finite, ``q``
  only when ``ub`` is. The row's violation in the problem's units is ``‖a‖·(p + q)``, so a
  slack's cost in level ``k`` is ``‖a‖``: the level objective is the document's ℓ1 violation;
* hard rows with one non-zero (joint limits, rate bounds) are folded into the column bounds
  of ``x``; the others stay rows;
* one *sum row* per level, ``Σ_j ‖a_j‖ (p_j + q_j) ≤ u_k``, ``u_k = +∞`` until a method bounds
  it (SLP keeps earlier optima this way; adaptive WLP verifies).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.settings import Regularization

REGULARIZATION_LEVEL = "regularization"

__all__ = ["REGULARIZATION_LEVEL", "ElasticStructure", "LevelBlock", "LevelStats"]


class LevelStats:
    """Per-level figures of the step an LP was last refreshed for, one list entry per level
    (plain lists: the weights read them every step as floats)."""

    def __init__(self, m: list[int], norm_sum: list[float], norm_min: list[float]) -> None:
        self.m = m  # non-zero rows per level
        self.norm_sum = norm_sum  # Σ_j ‖a_j‖ over a level's non-zero rows (letter eq. 8)
        self.norm_min = norm_min  # min_j ‖a_j‖ over them (1 for a level without rows)


@dataclass
class LevelBlock:
    """Where one relaxable level sits in the elastic LP.

    The structural fields are fixed when the LP is compiled; ``m``, ``norm_sum``,
    ``norm_min`` (read from the LP's :class:`LevelStats`), ``name`` and ``gamma`` are those of
    the step the LP was last refreshed for.
    """

    name: str
    slack_cols: np.ndarray  # column indices of its slacks
    slack_cost: np.ndarray  # ‖a‖ of the row each slack belongs to (a view, refreshed in place)
    rows: slice  # its rows among the LP's rows
    sum_row: int  # index of its sum row
    gamma: float | None  # γ from the document, if any
    stats: LevelStats
    index: int  # its place in ``stats``

    @property
    def m(self) -> int:
        """Number of non-zero rows (this step)."""
        return self.stats.m[self.index]

    @property
    def norm_sum(self) -> float:
        """Σ_j ‖a_j‖ over its non-zero rows (letter eq. 8)."""
        return self.stats.norm_sum[self.index]

    @property
    def norm_min(self) -> float:
        """min_j ‖a_j‖ over its non-zero rows."""
        return self.stats.norm_min[self.index]


class ElasticStructure:
    """What :class:`taskstack.hlp.elastic.ElasticLP` fixes when it is compiled (module docstring).

    Which hard rows fold into bounds, each row's non-zero pattern, which sides are finite, the
    slack columns, the row-wise CSR pattern HiGHS takes and the sum rows; also the arrays the
    refresh writes each step's numbers into (preallocated here, filled by the refresh).
    """

    n: int
    regularization: Regularization

    def _compile(self, problem: HierarchicalProblem, prev: ElasticStructure | None) -> None:
        """Lay out the LP of ``problem``, including ``prev``'s non-zero patterns if given."""
        n = self.n
        A_h = problem.hard.A
        soft = problem.stacked or Rows.stack([lv.rows for lv in problem.levels], n)
        mp = soft.m  # the problem's soft rows; the ℓ1 rows (constant) follow them
        m_levels = [lv.rows.m for lv in problem.levels]
        reg_l1 = self.regularization == Regularization.L1
        mask_s = soft.A != 0.0
        has_p, has_q = np.isfinite(soft.lb), np.isfinite(soft.ub)
        if reg_l1:
            m_levels.append(n)
            mask_s = np.vstack([mask_s, np.eye(n, dtype=bool)])
            has_p = np.append(has_p, np.ones(n, bool))
            has_q = np.append(has_q, np.ones(n, bool))
        mask_h = A_h != 0.0
        if prev is not None and prev._mask_h.shape == mask_h.shape:
            mask_h |= prev._mask_h
        if prev is not None and prev._mask_s.shape == mask_s.shape:
            mask_s |= prev._mask_s
        nnz_h = mask_h.sum(axis=1)
        self._mask_h, self._mask_s = mask_h, mask_s
        # Pattern checks of refresh: entries that must stay zero, finite sides.
        self._off_h = np.flatnonzero(~mask_h.ravel())
        self._off_s = np.flatnonzero(~mask_s[:mp].ravel())
        self._h_single = np.flatnonzero(nnz_h == 1)
        self._h_single_col = np.argmax(mask_h[self._h_single], axis=1)
        self._h_single_flat = self._h_single * n + self._h_single_col  # into A_h, raveled
        self._h_single_rows = run_or_index(self._h_single)
        self._h_zero = np.flatnonzero(nnz_h == 0)
        multi = np.flatnonzero(nnz_h > 1)
        self.hard_row_index = multi  # problem.hard rows that stay rows, in LP row order
        nh, ns, p = multi.size, mask_s.shape[0], len(m_levels)
        self._m_hard_total = A_h.shape[0]
        self.level_sizes = tuple(m_levels[: len(problem.levels)])  # rows of each level (fixed)
        self._mp = mp
        lid = np.repeat(np.arange(p), m_levels)
        self._lid = lid[:mp]
        self._has_p, self._has_q = has_p[:mp].tobytes(), has_q[:mp].tobytes()
        self._has_p_rows, self._has_q_rows = has_p[:mp].copy(), has_q[:mp].copy()  # (kernels)
        cnt = has_p.astype(int) + has_q
        nslack = int(cnt.sum())
        self._nslack_p = int(cnt[:mp].sum())  # slacks of the problem's rows (first)
        ncol = n + nslack
        nrow = nh + ns + p
        first = n + np.cumsum(cnt) - cnt
        slack_row = np.repeat(np.arange(ns), cnt)  # the soft row of each slack
        self._slack_row = slack_row[: self._nslack_p]
        self.slack_level = lid[slack_row]
        self.slack_cost = np.ones(nslack)  # refreshed in place (the ℓ1 rows' stay 1)
        # Row-wise CSR: hard rows | soft rows (x entries, then p (+1), q (−1)) | sum rows.
        hr, hc = np.nonzero(mask_h[multi])
        sr, sc = np.nonzero(mask_s)
        p_rows, q_rows = np.flatnonzero(has_p), np.flatnonzero(has_q)
        rows = np.concatenate([hr, nh + sr, nh + p_rows, nh + q_rows, nh + ns + self.slack_level])
        cols = np.concatenate([hc, sc, first[has_p], (first + has_p)[has_q],
                               n + np.arange(nslack)])  # fmt: skip
        order = np.lexsort((cols, rows))
        pos = np.empty(order.size, dtype=np.int64)
        pos[order] = np.arange(order.size)
        e = np.cumsum([0, hr.size, sr.size, p_rows.size, q_rows.size, nslack])
        self._values = np.ones(order.size)  # the ℓ1 rows' entries and sums are constant 1
        self._hard_A = np.zeros((nh, n))  # the kept hard rows, dense (refreshed in place)
        self._values[pos[e[3] : e[4]]] = -1.0  # q pulls a·x down to ub (p lifts it: +1)
        prob = sr < mp
        self._pos_h = pos[e[0] : e[1]]
        self._pos_s = pos[e[1] : e[2]][prob]
        self._pos_sum = pos[e[4] :][: self._nslack_p]
        self._h_multi_rows = run_or_index(multi)
        self._h_entry_flat = hr * n + hc  # each hard entry in the raveled _hard_A
        self._s_row = sr[prob]  # soft row of each entry, and its place in the raveled rows
        self._s_flat = sr[prob] * n + sc[prob]
        self._index = cols[order].astype(np.int32)
        self._entry_row = rows[order]
        self._starts = np.searchsorted(self._entry_row, np.arange(nrow)).astype(np.int32)
        # Bounds of [columns | rows] in one buffer each (views below): the basis proof
        # (tasks/hlp/methods/basis_proof.py) reads both at once.
        self._shape = (int(nrow), int(ncol))
        self.lp_size = (int(nrow), int(ncol), int(self._values.size))  # rows, columns, entries
        self._lb_all = np.concatenate([np.zeros(ncol), np.full(nrow, -np.inf)])
        self._ub_all = np.full(ncol + nrow, np.inf)
        self._row_lb = self._lb_all[ncol:]
        self._row_ub = self._ub_all[ncol:]
        self._row_lb[nh + mp : nh + ns] = 0.0  # ℓ1 rows x = 0
        self._row_ub[nh + mp : nh + ns] = 0.0
        self._col_lb = self._lb_all[:ncol]
        self._col_ub = self._ub_all[:ncol]
        self.x_lb, self.x_ub = self._col_lb[:n], self._col_ub[:n]  # views, folded per step
        self._hard_shared = Rows(self._hard_A, self._row_lb[:nh], self._row_ub[:nh])  # views
        self._no_zero_rows = np.zeros(p)
        self._keep: np.ndarray | None = None  # None: every soft row has a direction
        self.soft_norms = np.zeros(mp)  # refreshed with the soft rows
        self.zero_row_violation = self._no_zero_rows
        self.problem: HierarchicalProblem | None = None
        # Buffer for problems that do not bring their rows stacked.
        self._buf = Rows(np.zeros((mp, n)), np.zeros(mp), np.zeros(mp))
        self._any_zero_row = False
        self.n_hard_rows = nh
        self.sum_rows = np.arange(nh + ns, nrow, dtype=np.int32)
        bounds = n + np.searchsorted(self.slack_level, np.arange(p + 1))
        row_start = nh + np.cumsum([0, *m_levels])
        nlev = len(problem.levels)
        # The ℓ1 level's figures are constant (n unit rows); the problem's are refreshed.
        nreg = p - nlev
        self.stats = LevelStats([0] * nlev + [n] * nreg, [0.0] * nlev + [float(n)] * nreg,
                                [1.0] * p)  # fmt: skip
        self.blocks: list[LevelBlock] = [
            LevelBlock(
                name=REGULARIZATION_LEVEL,
                slack_cols=np.arange(bounds[k], bounds[k + 1]),
                slack_cost=self.slack_cost[bounds[k] - n : bounds[k + 1] - n],
                rows=slice(int(row_start[k]), int(row_start[k + 1])),
                sum_row=nh + ns + k,
                gamma=None,
                stats=self.stats,
                index=k,
            )
            for k in range(p)
        ]
        m_prob = np.asarray(m_levels[: len(problem.levels)], dtype=int)
        self._seg = np.flatnonzero(m_prob > 0)  # the problem's levels with rows
        self._seg_start = (row_start[:-1] - nh)[self._seg]
        self._seg_all = self._seg.size == nlev  # every level of the problem has rows
        self._seg_list = self._seg.tolist()


def run_or_index(rows: np.ndarray) -> slice | np.ndarray:
    """``rows`` (increasing) as a slice when they are one run (a view instead of a gather)."""
    if rows.size and int(rows[-1]) - int(rows[0]) + 1 == rows.size:
        return slice(int(rows[0]), int(rows[-1]) + 1)
    return rows
