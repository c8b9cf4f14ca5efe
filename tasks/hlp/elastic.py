"""The elastic LP shared by SLP, WLP, adaptive WLP and DT: compiled once, refreshed per call.

The structure (:mod:`taskstack.hlp.elastic_structure`: columns, slacks, the CSR pattern) is
fixed when an ``ElasticLP`` is built. Each control step :meth:`ElasticLP.refresh` writes the
step's numbers into the preallocated arrays (row norms, normalised coefficients, bounds, slack
costs) and returns ``False`` when the step does not fit the structure; the caller then compiles
a new one (:class:`taskstack.hlp.solver.Solver` counts these events). So a refreshed LP is
always the LP of the step, never an approximation of it. All methods only change costs and
sum-row bounds of this model, so HiGHS keeps its basis between the solves of one call and
across calls.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.elastic_compiled import refresh_compiled
from taskstack.hlp.elastic_fused import FusedRefresh, kernel_layout
from taskstack.hlp.elastic_structure import REGULARIZATION_LEVEL, ElasticStructure, LevelBlock
from taskstack.hlp.hard import HardInfeasible, crossing, zero_row_conflict
from taskstack.hlp.model import LinearModel, RowwiseLP
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.settings import RateBounds, Regularization
from taskstack.tolerances import ZERO_ROW_NORM

__all__ = ["REGULARIZATION_LEVEL", "ElasticLP", "HardInfeasible", "LevelBlock", "kernel_layout"]


class ElasticLP(FusedRefresh, ElasticStructure):
    """The compiled elastic LP of a hierarchical problem, refreshed in place per step.

    The LP's layout is :mod:`taskstack.hlp.elastic_structure`'s. :meth:`refresh` returns
    ``False`` when a step does not fit it: a coefficient outside the pattern, a bound switching
    between finite and infinite, other sizes. A zero entry inside the pattern is an explicit
    zero, which HiGHS accepts; a row whose norm falls under ``ZERO_ROW_NORM`` stays in the
    structure as a free row without slack cost (its violation is a constant).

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
        # ‖Q‖₂: the ℓ2 term's gradient bound per unit of x, fixed with the plan.
        self.Q_norm = 0.0 if self.Q is None else _spectral_norm(self.Q, self._Q_identity)
        self._fused = None  # FusedRefresh's arrays, made on first use
        self._compile(problem, grow_from)
        if not self.refresh(problem, rate_bounds):  # pragma: no cover - compiled from it
            raise AssertionError("a problem does not fit the structure compiled from it")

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
        mp = self._mp
        soft = problem.stacked
        if soft is None or soft.m != mp:
            soft = self._buf
            if mp:
                np.concatenate([lv.rows.A for lv in levels], axis=0, out=soft.A)
                np.concatenate([lv.rows.lb for lv in levels], out=soft.lb)
                np.concatenate([lv.rows.ub for lv in levels], out=soft.ub)
        # Without the LP's numbers (hqp): one compiled call where nothing unusual happens.
        if not self.lp_values and mp and refresh_compiled(self, problem, soft, rate_bounds):
            self._soft = soft
            self._refreshed(problem)
            return True
        if self._off_h.size and np.count_nonzero(A_h.reshape(-1).take(self._off_h)):
            return False
        # Without the LP's numbers (hqp) the soft rows' pattern is never read: not checked.
        kern = kernels.compiled() if mp and self.lp_values and kernel_layout(soft) else None
        fit = 0
        if kern is not None:  # the check and, when every row has a direction, the refresh
            nrm = np.sqrt(np.vecdot(soft.A, soft.A))
            fit, mins = kern.refresh_soft(
                soft.A, soft.lb, soft.ub, nrm, self._off_s, self._has_p_rows, self._has_q_rows,
                self._row_lb[self.n_hard_rows : self.n_hard_rows + mp],
                self._row_ub[self.n_hard_rows : self.n_hard_rows + mp], self._values,
                self._pos_s, self._s_flat, self._s_row, self.slack_cost[: self._nslack_p],
                self._slack_row, self._pos_sum, self._seg_start, ZERO_ROW_NORM,
            )  # fmt: skip
            if not fit:
                return False
        elif mp and self.lp_values and (
            (self._off_s.size and np.count_nonzero(soft.A.reshape(-1).take(self._off_s)))
            or np.isfinite(soft.lb).tobytes() != self._has_p
            or np.isfinite(soft.ub).tobytes() != self._has_q
        ):  # fmt: skip
            return False
        self._soft = soft
        self._fold(problem, rate_bounds)
        self._refresh_hard(A_h, lb_h, ub_h)
        if fit == 1:
            self._soft_stats(nrm, np.add.reduceat(nrm, self._seg_start).tolist(), mins.tolist())
        elif mp:
            self._refresh_soft(soft)
        self._refreshed(problem)
        return True

    def _refreshed(self, problem: HierarchicalProblem) -> None:
        """What a refresh keeps besides the numbers: the problem, its level names and γ."""
        if problem is not self.problem:
            for b, lv in zip(self.blocks, problem.levels, strict=False):
                b.name, b.gamma = lv.name, lv.gamma
            self.problem = problem
        self._dense: LinearModel | None = None
        self._hard_dense: Rows | None = None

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

    def _soft_stats(self, nrm: np.ndarray, norm_sum: list[float], mins: list[float]) -> None:
        """After the kernel wrote the soft rows (every row with a direction): the level
        statistics, as :meth:`_refresh_soft` keeps them."""
        self.soft_norms = nrm
        self.zero_row_violation = self._no_zero_rows
        if self._any_zero_row:
            self._col_ub[self.n : self.n + self._nslack_p] = np.inf
            self._any_zero_row = False
        self._keep = None
        st = self.stats
        if self._seg_all:
            j = len(norm_sum)
            st.m[:j], st.norm_sum[:j], st.norm_min[:j] = self.level_sizes, norm_sum, mins
            return
        for j, k in enumerate(self._seg_list):
            st.m[k] = self.level_sizes[k]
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

    def csr(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(starts, index, values)`` of the row-wise matrix (shared arrays: do not write)."""
        return self._starts, self._index, self._values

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

    def report_values(self, x: np.ndarray, hard: bool) -> tuple[bool, np.ndarray, float] | None:
        """What a result reports at ``x`` in one compiled call: ``x`` finite, each level's
        violation (:meth:`violations_at`) and, if ``hard``, :meth:`hard_violation_at`
        (else NaN); None with the numpy path chosen. Its sums round as a loop does, not as
        numpy's products (``KERNEL_MATCH_RELATIVE``): for reports, never for a method."""
        kern = kernels.compiled()
        if kern is None or not kernel_layout(self._soft):
            return None
        A, lb, ub = self._soft
        keep = self._keep
        nh = self.n_hard_rows
        return kern.report_values(
            x, A, lb, ub, self._lid, _ALL if keep is None else keep, keep is not None, self.p,
            self.regularization == Regularization.L1, self.zero_row_violation, hard,
            self.x_lb, self.x_ub, self._hard_A, self._row_lb[:nh], self._row_ub[:nh],
        )  # fmt: skip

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


_ALL = np.ones(0, dtype=np.bool_)  # the kernel's ``keep`` when every row is kept (unread)


def _spectral_norm(Q: np.ndarray, identity: bool) -> float:
    """``‖Q‖₂`` of a symmetric ``Q``: 1 for the identity, the largest ``|Q_ii|`` for a diagonal
    one, else the largest ``|λ|`` (``eigvalsh``, far cheaper than ``norm(Q, 2)``'s SVD at
    large n)."""
    if identity:
        return 1.0
    d = np.abs(np.diagonal(Q))
    if np.count_nonzero(Q) == np.count_nonzero(d):
        return float(d.max(initial=0.0))
    return float(np.abs(np.linalg.eigvalsh(Q)).max(initial=0.0))
