"""The elastic LP shared by SLP, WLP, adaptive WLP and DT: compiled once, refreshed per call.

For a hierarchy with hard rows, box bounds and relaxable levels ``k = 1..p`` (ℓ1
regularisation appended as a last level ``x = 0``), one LP carries all of it:

* columns ``z = [x | slacks of level 1 | … | slacks of level p]``;
* every soft row ``lb ≤ a·x ≤ ub`` is scaled to unit norm (``â = a/‖a‖``) and relaxed by
  ``p, q ≥ 0``:  ``lb/‖a‖ ≤ â·x + p − q ≤ ub/‖a‖``; ``p`` exists only when ``lb`` is finite,
  ``q`` only when ``ub`` is. At the optimum the row's violation in the problem's own units is
  ``‖a‖·(p + q)``, so a slack's cost in level ``k`` is ``‖a‖``: the level objective is exactly
  the document's ℓ1 violation;
* hard rows with one non-zero (joint limits, rate bounds) are folded into the column bounds
  of ``x``; the others stay rows;
* one *sum row* per level, ``Σ_j ‖a_j‖ (p_j + q_j) ≤ u_k`` with ``u_k = +∞`` until a method
  bounds it (SLP keeps earlier optima this way; adaptive WLP verifies).

**Compiled once, refreshed in place.** The *structure* — which hard rows fold into bounds,
each row's non-zero pattern, which sides are finite, the slack columns, the row-wise CSR
pattern HiGHS takes, the sum rows — is fixed when an ``ElasticLP`` is built. Each control step
:meth:`ElasticLP.refresh` writes the step's numbers into the preallocated arrays (row norms,
normalised coefficients, bounds, slack costs) and returns ``False`` when the step does not fit
the structure (a coefficient outside the pattern, a bound switching between finite and
infinite, other sizes); the caller then compiles a new one (:class:`taskstack.hlp.solver.Solver`
counts these events). A zero entry inside the pattern is an explicit zero, which HiGHS
accepts; a row whose norm falls under ``ZERO_ROW_NORM`` stays in the structure as a free row
without slack cost (its violation is a constant). So a refreshed LP is always the LP of the
step, never an approximation of it.

All methods only change costs and sum-row bounds of this model, so HiGHS keeps its basis
between the solves of one call and across calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from taskstack.hlp.hard import HardInfeasible, crossing, zero_row_conflict
from taskstack.hlp.model import LinearModel, RowwiseLP
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.settings import RateBounds, Regularization
from taskstack.tolerances import ZERO_ROW_NORM

REGULARIZATION_LEVEL = "regularization"

__all__ = ["REGULARIZATION_LEVEL", "ElasticLP", "HardInfeasible", "LevelBlock"]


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


class ElasticLP:
    """The compiled elastic LP of a hierarchical problem (see the module docstring).

    Args:
        problem: the step to compile the structure from (and to refresh for).
        regularization: ``l1`` appends the rows ``x = 0`` as a last level; ``l2`` keeps ``Q``.
        rate_bounds: rate box on x for this step (a bound, not structure).
        l2_Q: ``Q`` of the ℓ2 term (identity when None).
        grow_from: a previous compilation whose non-zero patterns to include, so that a
            pattern that grew once is not rebuilt again on the next step.
        lp_values: refresh the LP's own numbers (soft rows' coefficients, slack costs, level
            statistics) each step. False for a method that reads only the folded bounds, the
            hard rows and the problem's rows (``hqp``): the LP arrays then stay as compiled
            and must not be solved.

    Raises:
        HardInfeasible: the hard level is contradictory from its bounds alone.
    """

    def __init__(
        self,
        problem: HierarchicalProblem,
        *,
        regularization: Regularization | str = Regularization.NONE,
        rate_bounds: RateBounds | None = None,
        l2_Q: np.ndarray | None = None,
        grow_from: ElasticLP | None = None,
        lp_values: bool = True,
    ) -> None:
        self.n = problem.n
        self.lp_values = lp_values
        self.regularization = Regularization(regularization)
        self.Q: np.ndarray | None = None
        if self.regularization == Regularization.L2:
            # A copy (never written: QP backends take it as is): the plan's Q, and what is
            # derived from it, is fixed with the plan.
            self.Q = np.eye(self.n) if l2_Q is None else np.array(l2_Q, dtype=float)
        self._Q_identity = self.Q is not None and l2_Q is None  # ½xᵀQx is ½‖x‖²: one dot
        # ‖Q‖₂ (an SVD): the ℓ2 term's gradient bound per unit of x, fixed with the plan.
        self.Q_norm = 0.0 if self.Q is None else float(np.linalg.norm(self.Q, 2))
        self._compile(problem, grow_from)
        if not self.refresh(problem, rate_bounds):  # pragma: no cover - compiled from it
            raise AssertionError("a problem does not fit the structure compiled from it")

    # ----------------------------------------------------------------- structure
    def _compile(self, problem: HierarchicalProblem, prev: ElasticLP | None) -> None:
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
        self._h_single_rows = _run_or_index(self._h_single)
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
        self._h_multi_rows = _run_or_index(multi)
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

    # ----------------------------------------------------------------- per step
    def refresh(self, problem: HierarchicalProblem, rate_bounds: RateBounds | None = None) -> bool:
        """Write ``problem``'s numbers into the compiled LP.

        Returns:
            False when ``problem`` does not fit the compiled structure; the LP must then not
            be used (compile a new one, e.g. with ``grow_from=self``).

        Raises:
            HardInfeasible: the hard level is contradictory from its bounds alone.
        """
        A_h, lb_h, ub_h = problem.hard
        levels = problem.levels
        # A problem object is frozen: its sizes were checked when it was first seen.
        if problem is not self.problem and (
            problem.n != self.n or A_h.shape[0] != self._m_hard_total
            or tuple(lv.rows.A.shape[0] for lv in levels) != self.level_sizes
        ):  # fmt: skip
            return False
        if self._off_h.size and np.count_nonzero(A_h.reshape(-1).take(self._off_h)):
            return False
        mp = self._mp
        soft = problem.stacked
        if soft is None or soft.m != mp:
            soft = self._buf
            if mp:
                np.concatenate([lv.rows.A for lv in levels], axis=0, out=soft.A)
                np.concatenate([lv.rows.lb for lv in levels], out=soft.lb)
                np.concatenate([lv.rows.ub for lv in levels], out=soft.ub)
        # Without the LP's numbers (hqp) the soft rows' pattern is never read: not checked.
        if mp and self.lp_values and (
            (self._off_s.size and np.count_nonzero(soft.A.reshape(-1).take(self._off_s)))
            or np.isfinite(soft.lb).tobytes() != self._has_p
            or np.isfinite(soft.ub).tobytes() != self._has_q
        ):  # fmt: skip
            return False
        self._soft = soft
        self._fold(problem, rate_bounds)
        self._refresh_hard(A_h, lb_h, ub_h)
        if mp:
            self._refresh_soft(soft)
        if problem is not self.problem:
            for b, lv in zip(self.blocks, levels, strict=False):
                b.name, b.gamma = lv.name, lv.gamma
            self.problem = problem
        self._dense: LinearModel | None = None
        self._hard_dense: Rows | None = None
        return True

    def _fold(self, problem: HierarchicalProblem, rate_bounds: RateBounds | None) -> None:
        """Box ∩ rate box ∩ singleton hard rows: the column bounds of x."""
        A_h, lb_h, ub_h = problem.hard
        lo, hi = self.x_lb, self.x_ub
        np.copyto(lo, problem.x_lb)
        np.copyto(hi, problem.x_ub)
        if rate_bounds is not None:
            rlo, rhi = rate_bounds.box()
            np.maximum(lo, rlo, out=lo)
            np.minimum(hi, rhi, out=hi)
        zero = self._h_zero
        if zero.size and ((lb_h[zero] > 0.0) | (ub_h[zero] < 0.0)).any():
            raise zero_row_conflict(int(zero[(lb_h[zero] > 0.0) | (ub_h[zero] < 0.0)][0]))
        single, col = self._h_single, self._h_single_col
        if single.size:
            rows = self._h_single_rows
            a = A_h.reshape(-1).take(self._h_single_flat)
            lbs, ubs = lb_h[rows], ub_h[rows]
            if np.count_nonzero(a) < a.size:  # a row vanished at this step: a zero row
                gone = a == 0.0
                bad = gone & ((lbs > 0.0) | (ubs < 0.0))
                if bad.any():
                    raise zero_row_conflict(int(single[bad][0]))
                a, lbs, ubs = np.where(gone, 1.0, a), np.where(gone, -np.inf, lbs), \
                    np.where(gone, np.inf, ubs)  # fmt: skip
            pos = a > 0
            np.maximum.at(lo, col, np.where(pos, lbs, ubs) / a)
            np.minimum.at(hi, col, np.where(pos, ubs, lbs) / a)
        if np.count_nonzero(lo > hi):
            raise crossing(problem, rate_bounds, lo.copy(), hi.copy())

    def _refresh_hard(self, A_h: np.ndarray, lb_h: np.ndarray, ub_h: np.ndarray) -> None:
        nh = self.n_hard_rows
        if not nh:
            return
        rows = self._h_multi_rows
        Am, lb, ub = A_h[rows], lb_h[rows], ub_h[rows]
        nrm = np.sqrt(np.vecdot(Am, Am))
        if np.minimum.reduce(nrm) >= ZERO_ROW_NORM:  # (the pattern check keeps the zeros)
            inv = 1.0 / nrm
            np.multiply(Am, inv[:, None], out=self._hard_A)
            np.multiply(lb, inv, out=self._row_lb[:nh])
            np.multiply(ub, inv, out=self._row_ub[:nh])
            if self.lp_values:
                self._values[self._pos_h] = self._hard_A.reshape(-1).take(self._h_entry_flat)
            return
        zero = nrm < ZERO_ROW_NORM
        bad = zero & ((lb > 0.0) | (ub < 0.0))
        if bad.any():
            raise zero_row_conflict(int(self.hard_row_index[bad][0]))
        inv = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, nrm))
        np.multiply(Am, inv[:, None], out=self._hard_A)
        self._values[self._pos_h] = self._hard_A.reshape(-1).take(self._h_entry_flat)
        with np.errstate(invalid="ignore"):
            self._row_lb[:nh] = np.where(zero, -np.inf, lb * inv)
            self._row_ub[:nh] = np.where(zero, np.inf, ub * inv)

    def _refresh_soft(self, soft: Rows) -> None:
        """The problem's soft rows (the ℓ1 rows, constant, were written when compiled)."""
        nh, n, mp = self.n_hard_rows, self.n, self._mp
        As, lbs, ubs = soft
        nrm = np.sqrt(np.vecdot(As, As))
        self.soft_norms = nrm  # ‖a‖ of each of the problem's soft rows (shared: do not write)
        if not self.lp_values:
            self._refresh_zero_rows(soft, nrm)
            return
        start = self._seg_start
        mins = np.minimum.reduceat(nrm, start).tolist()
        keep_all = min(mins) >= ZERO_ROW_NORM
        sl = slice(nh, nh + mp)
        nsp = self._nslack_p
        if keep_all:
            inv = 1.0 / nrm
            eff = nrm
            np.multiply(lbs, inv, out=self._row_lb[sl])
            np.multiply(ubs, inv, out=self._row_ub[sl])
            self.zero_row_violation = self._no_zero_rows
            if self._any_zero_row:
                self._col_ub[n : n + nsp] = np.inf
                self._any_zero_row = False
            self._keep = None
        else:  # rows without a direction this step: free rows, constant violation
            keep = nrm >= ZERO_ROW_NORM
            inv = np.where(keep, 1.0 / np.where(keep, nrm, 1.0), 0.0)
            eff = np.where(keep, nrm, 0.0)
            with np.errstate(invalid="ignore"):
                self._row_lb[sl] = np.where(keep, lbs * inv, -np.inf)
                self._row_ub[sl] = np.where(keep, ubs * inv, np.inf)
            self._col_ub[n : n + nsp] = np.where(keep[self._slack_row], np.inf, 0.0)
            self._any_zero_row = True
            zl = ~keep
            self.zero_row_violation = np.bincount(
                self._lid[zl], weights=np.maximum(0.0, lbs[zl]) + np.maximum(0.0, -ubs[zl]),
                minlength=self.p,
            )  # fmt: skip
            self._keep = keep
            mins_k = np.minimum.reduceat(np.where(keep, nrm, np.inf), start)
            mins = np.where(np.isfinite(mins_k), mins_k, 1.0).tolist()
        values = self._values
        values[self._pos_s] = As.reshape(-1).take(self._s_flat) * inv.take(self._s_row)
        cost = eff.take(self._slack_row)
        self.slack_cost[:nsp] = cost
        values[self._pos_sum] = cost
        norm_sum = np.add.reduceat(eff, start).tolist()
        st = self.stats
        if keep_all and self._seg_all:  # the control loop's case: whole lists at once
            j = len(norm_sum)
            st.m[:j], st.norm_sum[:j], st.norm_min[:j] = self.level_sizes, norm_sum, mins
            return
        m_kept = self.level_sizes if keep_all else np.add.reduceat(keep.astype(int), start)
        for j, k in enumerate(self._seg_list):
            st.m[k] = int(m_kept[k] if keep_all else m_kept[j])
            st.norm_sum[k], st.norm_min[k] = norm_sum[j], mins[j]

    def _refresh_zero_rows(self, soft: Rows, nrm: np.ndarray) -> None:
        """Without the LP's numbers: only which soft rows have no direction this step (their
        violation is a constant; :meth:`violations_at` adds it)."""
        if nrm.min(initial=np.inf) >= ZERO_ROW_NORM:
            self._keep, self._any_zero_row = None, False
            self.zero_row_violation = self._no_zero_rows
            return
        _, lbs, ubs = soft
        keep = nrm >= ZERO_ROW_NORM
        zl = ~keep
        self._keep, self._any_zero_row = keep, True
        self.zero_row_violation = np.bincount(
            self._lid[zl], weights=np.maximum(0.0, lbs[zl]) + np.maximum(0.0, -ubs[zl]),
            minlength=self.p,
        )  # fmt: skip

    # ----------------------------------------------------------------- views
    @property
    def p(self) -> int:
        """Number of LP levels (relaxable levels, plus ℓ1 regularisation)."""
        return len(self.blocks)

    @property
    def level_names(self) -> list[str]:
        return [b.name for b in self.blocks]

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, columns)`` of the LP."""
        return self._shape

    @property
    def nnz(self) -> int:
        """Entries of the CSR pattern (explicit zeros included)."""
        return int(self._values.size)

    def rowwise(self, c: np.ndarray) -> RowwiseLP:
        """The LP with cost ``c`` in HiGHS's row-wise form (arrays shared: pass them at once)."""
        return RowwiseLP(c, self._col_lb, self._col_ub, self._row_lb, self._row_ub,
                         self._starts, self._index, self._values)  # fmt: skip

    def entries(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(values, row, column)`` of every stored entry (shared arrays: do not write)."""
        return self._values, self._entry_row, self._index

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lb, ub)`` of the variables ``[columns | rows]`` of this step (a row's variable is
        its activity; shared arrays: do not write)."""
        return self._lb_all, self._ub_all

    @property
    def model(self) -> LinearModel:
        """The LP as a dense :class:`LinearModel` (zero costs; built on demand, a copy)."""
        if self._dense is None:
            M = np.zeros(self.shape)
            M[self._entry_row, self._index] = self._values
            self._dense = LinearModel(np.zeros(self.shape[1]), M, self._row_lb.copy(),
                                      self._row_ub.copy(), self._col_lb.copy(),
                                      self._col_ub.copy())  # fmt: skip
        m = self._dense
        return LinearModel(m.c.copy(), m.A.copy(), m.row_lb.copy(), m.row_ub.copy(),
                           m.col_lb.copy(), m.col_ub.copy())  # fmt: skip

    def soft_rows_shared(self) -> Rows:
        """The problem's relaxable rows of this step, stacked level after level in the
        problem's units (the problem's own buffer, or the LP's: shared, do not write)."""
        return self._soft

    def hard_rows_shared(self) -> Rows:
        """:meth:`hard_rows` without the copies (shared arrays, refreshed in place: do not
        write, do not keep past the next refresh)."""
        return self._hard_shared

    def hard_rows(self) -> Rows:
        """The hard rows that stay rows, unit-normalised (x columns only)."""
        if self._hard_dense is None:
            self._hard_dense = Rows(*(a.copy() for a in self._hard_shared))
        return Rows(*self._hard_dense)

    def level_costs(self, k: int) -> np.ndarray:
        """Cost vector whose objective is level ``k``'s ℓ1 violation."""
        c = np.zeros(self.shape[1])
        c[self.n :] = np.where(self.slack_level == k, self.slack_cost, 0.0)
        return c

    def weighted_costs(self, weights: np.ndarray, *, out: np.ndarray | None = None) -> np.ndarray:
        """Cost vector ``Σ_k ε_k · level_costs(k)`` (written into ``out`` when given)."""
        c = np.zeros(self.shape[1]) if out is None else out
        c[: self.n] = 0.0
        np.multiply(np.asarray(weights).take(self.slack_level), self.slack_cost, out=c[self.n :])
        return c

    def level_values(self, z: np.ndarray) -> np.ndarray:
        """Each level's slack objective at LP point ``z``."""
        w = self.slack_cost * z[self.n :]
        return np.bincount(self.slack_level, weights=w, minlength=self.p)

    def violations_at(self, x: np.ndarray) -> np.ndarray:
        """Each LP level's ℓ1 violation at ``x`` in the problem's units (all-zero rows included)."""
        v = self.level_values_at(x)
        return v + self.zero_row_violation if self._any_zero_row else v

    def level_values_at(self, x: np.ndarray) -> np.ndarray:
        """Each level's slack objective at the best slacks for ``x`` (all-zero rows excluded)."""
        if self._mp:
            A, lb, ub = self._soft
            ax = A @ x
            if lb is ub:  # equality rows (the mink/pink adapters' levels): |a·x − b|
                ax -= lb
                v = np.abs(ax, out=ax)
            else:
                v = np.maximum(lb - ax, 0.0)
                v += np.maximum(ax - ub, 0.0)
            if self._keep is not None:
                v[~self._keep] = 0.0
            out = np.bincount(self._lid, weights=v, minlength=self.p)
        else:
            out = np.zeros(self.p)
        if self.regularization == Regularization.L1:
            out[-1] = np.abs(x).sum()
        return out

    def hard_violation_at(self, x: np.ndarray) -> float:
        """Largest violation of the hard level at ``x``: folded box (bounds, singleton rows,
        rate bounds; in units of x) and the other hard rows (unit-normalised)."""
        # (a[a.argmax()]: a third of ndarray.max's cost on these short vectors)
        w = np.maximum(self.x_lb - x, x - self.x_ub)
        worst = float(w[w.argmax()]) if w.size else 0.0
        nh = self.n_hard_rows
        if nh:
            ax = self._hard_A @ x
            w = np.maximum(self._row_lb[:nh] - ax, ax - self._row_ub[:nh])
            worst = max(worst, float(w[w.argmax()]))
        return max(worst, 0.0)

    def l2_value(self, x: np.ndarray) -> float:
        """The ℓ2 term ``½ xᵀQx`` at ``x`` (0 without ℓ2)."""
        if self.Q is None:
            return 0.0
        return 0.5 * float(x @ x if self._Q_identity else x @ self.Q @ x)

    def x_box_radius(self) -> float:
        """‖x‖₂ bound implied by finite column bounds (1 where unbounded)."""
        r = np.maximum(np.abs(self.x_lb), np.abs(self.x_ub))
        return float(np.linalg.norm(r)) if np.all(np.isfinite(r)) else 1.0

    def qp_model(self, c: np.ndarray, l2_scale: float) -> LinearModel:
        """The model with cost ``c`` and ``½·l2_scale·xᵀQx`` on the x block."""
        assert self.Q is not None
        ncol = self.shape[1]
        H = np.zeros((ncol, ncol))
        H[: self.n, : self.n] = l2_scale * self.Q
        m = self.model
        return LinearModel(c, m.A, m.row_lb, m.row_ub, m.col_lb, m.col_ub, H)


def _run_or_index(rows: np.ndarray) -> slice | np.ndarray:
    """``rows`` (increasing) as a slice when they are one run (a view instead of a gather)."""
    if rows.size and int(rows[-1]) - int(rows[0]) + 1 == rows.size:
        return slice(int(rows[0]), int(rows[-1]) + 1)
    return rows
