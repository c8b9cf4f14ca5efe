"""The elastic LP shared by SLP, WLP and adaptive WLP.

For a hierarchy with hard rows, box bounds and relaxable levels ``k = 1..p``
(ℓ1 regularisation appended as a last level ``x = 0``), one LP carries all of it:

* columns ``z = [x | slacks of level 1 | … | slacks of level p]``;
* every soft row ``lb ≤ a·x ≤ ub`` is scaled to unit norm (``â = a/‖a‖``) and
  relaxed by ``p, q ≥ 0``:  ``lb/‖a‖ ≤ â·x + p − q ≤ ub/‖a‖``; ``p`` exists only
  when ``lb`` is finite, ``q`` only when ``ub`` is. At the optimum the row's
  violation in the problem's own units is ``‖a‖·(p + q)``, so a slack's cost in
  level ``k`` is ``‖a‖``: the level objective is exactly the document's ℓ1 violation;
* hard rows with one non-zero (joint limits, rate bounds) are folded into the
  column bounds of ``x``; the others stay rows;
* one *sum row* per level, ``Σ_j ‖a_j‖ (p_j + q_j) ≤ u_k`` with ``u_k = +∞`` until
  a method bounds it (SLP keeps earlier optima this way; adaptive WLP verifies).

All methods only change costs and sum-row bounds of this model, so HiGHS keeps
its basis between the solves of one call and across calls.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from tasks.hlp.model import LinearModel
from tasks.hlp.problem import HierarchicalProblem, Rows, row_norms
from tasks.hlp.settings import RateBounds, Regularization

REGULARIZATION_LEVEL = "regularization"


class HardInfeasible(Exception):
    """The hard level is contradictory before any LP is solved."""

    def __init__(self, rows: list[str], message: str) -> None:
        super().__init__(message)
        self.rows = rows


@dataclass
class LevelBlock:
    """Where one relaxable level sits in the elastic LP."""

    name: str
    slack_cols: np.ndarray  # column indices of its slacks
    slack_cost: np.ndarray  # ‖a‖ of the row each slack belongs to
    norm_sum: float  # Σ_j ‖a_j‖ over its non-zero rows (letter eq. 8)
    norm_min: float  # min_j ‖a_j‖ over its non-zero rows
    m: int  # number of non-zero rows
    sum_row: int  # index of its sum row
    gamma: float | None  # γ from the document, if any


class ElasticLP:
    """Build the elastic LP of a hierarchical problem (see module docstring)."""

    def __init__(
        self,
        problem: HierarchicalProblem,
        *,
        regularization: Regularization = Regularization.NONE,
        rate_bounds: RateBounds | None = None,
        l2_Q: np.ndarray | None = None,
    ) -> None:
        n = problem.n
        self.problem = problem
        self.n = n
        self.regularization = regularization
        self.x_lb, self.x_ub, hard, self.hard_row_index = _fold_hard(problem, rate_bounds)

        levels: list[tuple[str, Rows, float | None]] = [
            (lv.name, lv.rows, lv.gamma) for lv in problem.levels
        ]
        if regularization == Regularization.L1:
            levels.append((REGULARIZATION_LEVEL, _l1_rows(n), None))
        self.Q = None
        if regularization == Regularization.L2:
            self.Q = np.eye(n) if l2_Q is None else np.asarray(l2_Q, dtype=float)

        # One vectorised pass over all soft rows (this runs every control step).
        p = len(levels)
        m_all = np.array([rows.m for _, rows, _ in levels], dtype=int)
        soft = Rows.stack([rows for _, rows, _ in levels], n)
        norms = row_norms(soft.A)
        keep = norms > 0.0  # all-zero rows: constant violation, no slack
        zl = ~keep
        self.zero_row_violation = np.bincount(
            np.repeat(np.arange(p), m_all)[zl],
            weights=np.maximum(0.0, soft.lb[zl]) + np.maximum(0.0, -soft.ub[zl]),
            minlength=p,
        )  # constant part of each level's violation, from its all-zero rows
        lid = np.repeat(np.arange(p), m_all)[keep]
        nrm = norms[keep]
        A = soft.A[keep] / nrm[:, None]
        lb, ub = soft.lb[keep] / nrm, soft.ub[keep] / nrm
        has_p, has_q = np.isfinite(lb), np.isfinite(ub)
        cnt = has_p.astype(int) + has_q
        nslack = int(cnt.sum())
        nhard, nsoft = hard.m, A.shape[0]
        ncol = n + nslack
        nrow = nhard + nsoft + p
        M = np.zeros((nrow, ncol))
        hnorm = row_norms(hard.A)  # > 0: zero rows were removed by _fold_hard
        M[:nhard, :n] = hard.A / hnorm[:, None]
        M[nhard : nhard + nsoft, :n] = A
        rlb = np.full(nrow, -np.inf)
        rub = np.full(nrow, np.inf)
        rlb[:nhard], rub[:nhard] = hard.lb / hnorm, hard.ub / hnorm
        rlb[nhard : nhard + nsoft], rub[nhard : nhard + nsoft] = lb, ub
        # Slack columns, consecutive and grouped by level: per row p (finite lb) then q.
        first = n + np.cumsum(cnt) - cnt
        rows_idx = nhard + np.arange(nsoft)
        M[rows_idx[has_p], first[has_p]] = 1.0  # p lifts a·x up to lb
        M[rows_idx[has_q], (first + has_p)[has_q]] = -1.0  # q pulls a·x down to ub
        self.slack_level = np.repeat(lid, cnt)
        self.slack_cost = np.repeat(nrm, cnt)  # [document units per normalised unit]
        M[nhard + nsoft + self.slack_level, np.arange(n, ncol)] = self.slack_cost

        m_kept = np.bincount(lid, minlength=p)
        norm_sum = np.bincount(lid, weights=nrm, minlength=p)
        norm_min = np.full(p, np.inf)
        np.minimum.at(norm_min, lid, nrm)
        bounds = n + np.searchsorted(self.slack_level, np.arange(p + 1))
        self.blocks: list[LevelBlock] = [
            LevelBlock(
                name=name,
                slack_cols=np.arange(bounds[k], bounds[k + 1]),
                slack_cost=self.slack_cost[bounds[k] - n : bounds[k + 1] - n],
                norm_sum=float(norm_sum[k]),
                norm_min=float(norm_min[k]) if m_kept[k] else 1.0,
                m=int(m_kept[k]),
                sum_row=nhard + nsoft + k,
                gamma=gamma,
            )
            for k, (name, _, gamma) in enumerate(levels)
        ]
        col_lb = np.concatenate([self.x_lb, np.zeros(nslack)])
        col_ub = np.concatenate([self.x_ub, np.full(nslack, np.inf)])
        self.model = LinearModel(np.zeros(ncol), M, rlb, rub, col_lb, col_ub)
        self._soft = (A, lb, ub, nrm, lid)
        self.n_hard_rows = nhard
        self.sum_rows = np.arange(nhard + nsoft, nrow, dtype=np.int32)

    @property
    def p(self) -> int:
        """Number of LP levels (relaxable levels, plus ℓ1 regularisation)."""
        return len(self.blocks)

    @property
    def level_names(self) -> list[str]:
        return [b.name for b in self.blocks]

    def level_costs(self, k: int) -> np.ndarray:
        """Cost vector whose objective is level ``k``'s ℓ1 violation."""
        c = np.zeros(self.model.A.shape[1])
        c[self.n :] = np.where(self.slack_level == k, self.slack_cost, 0.0)
        return c

    def weighted_costs(self, weights: np.ndarray) -> np.ndarray:
        """Cost vector ``Σ_k ε_k · level_costs(k)``."""
        c = np.zeros(self.model.A.shape[1])
        c[self.n :] = np.asarray(weights)[self.slack_level] * self.slack_cost
        return c

    def level_values(self, z: np.ndarray) -> np.ndarray:
        """Each level's slack objective at LP point ``z``."""
        w = self.slack_cost * z[self.n :]
        return np.bincount(self.slack_level, weights=w, minlength=self.p)

    def violations_at(self, x: np.ndarray) -> np.ndarray:
        """Each LP level's ℓ1 violation at ``x`` in the problem's units (all-zero rows included)."""
        return self.level_values_at(x) + self.zero_row_violation

    def level_values_at(self, x: np.ndarray) -> np.ndarray:
        """Each level's slack objective at the best slacks for ``x`` (all-zero rows excluded)."""
        A, lb, ub, nrm, lid = self._soft
        ax = A @ x
        v = nrm * (np.maximum(0.0, lb - ax) + np.maximum(0.0, ax - ub))
        return np.bincount(lid, weights=v, minlength=self.p)

    def hard_violation_at(self, x: np.ndarray) -> float:
        """Largest violation of the hard level at ``x``: folded box (bounds, singleton rows,
        rate bounds; in units of x) and the other hard rows (unit-normalised)."""
        h = self.n_hard_rows
        m = self.model
        ax = m.A[:h, : self.n] @ x
        worst = np.concatenate([self.x_lb - x, x - self.x_ub, m.row_lb[:h] - ax, ax - m.row_ub[:h]])
        return float(max(worst.max(initial=0.0), 0.0))

    def active_set(self, z: np.ndarray) -> bytes:
        """Fingerprint of the active set at ``z``: violated slacks and x at a bound."""
        tol = 1e-9
        x = z[: self.n]
        at_lo = x <= self.x_lb + tol
        at_hi = x >= self.x_ub - tol
        h = self.n_hard_rows
        ax = self.model.A[:h, : self.n] @ x
        rows_lo = ax <= self.model.row_lb[:h] + tol
        rows_hi = ax >= self.model.row_ub[:h] - tol
        slack = z[self.n :] > tol
        return np.packbits(np.concatenate([at_lo, at_hi, rows_lo, rows_hi, slack])).tobytes()

    def x_box_radius(self) -> float:
        """‖x‖₂ bound implied by finite column bounds (1 where unbounded)."""
        r = np.maximum(np.abs(self.x_lb), np.abs(self.x_ub))
        return float(np.linalg.norm(r)) if np.all(np.isfinite(r)) else 1.0

    def qp_model(self, c: np.ndarray, l2_scale: float) -> LinearModel:
        """The model with cost ``c`` and ``½·l2_scale·xᵀQx`` on the x block."""
        ncol = self.model.A.shape[1]
        H = np.zeros((ncol, ncol))
        H[: self.n, : self.n] = l2_scale * self.Q
        m = self.model
        return LinearModel(c, m.A, m.row_lb.copy(), m.row_ub.copy(), m.col_lb, m.col_ub, H)


@functools.cache
def _l1_rows(n: int) -> Rows:
    """The ℓ1 regularisation rows ``x = 0`` (cached: read-only, built once per n)."""
    rows = Rows(np.eye(n), np.zeros(n), np.zeros(n))
    for a in rows:
        a.setflags(write=False)
    return rows


def _fold_hard(
    problem: HierarchicalProblem, rate_bounds: RateBounds | None
) -> tuple[np.ndarray, np.ndarray, Rows, np.ndarray]:
    """Intersect box, singleton hard rows and rate bounds; keep the other hard rows.

    Returns:
        Column bounds of x, the hard rows that stay rows, and their indices.

    Raises:
        HardInfeasible: an all-zero hard row excludes 0, or a variable's folded
            bounds cross (the message names the rows and bounds involved).
    """
    n = problem.n
    A, lb, ub = problem.hard
    lo, hi = problem.x_lb.astype(float).copy(), problem.x_ub.astype(float).copy()
    if rate_bounds is not None:
        rlo, rhi = rate_bounds.box()
        np.maximum(lo, rlo, out=lo)
        np.minimum(hi, rhi, out=hi)
    norms = row_norms(A)
    zero = norms == 0.0
    bad_zero = np.flatnonzero(zero & ((lb > 0.0) | (ub < 0.0)))
    if bad_zero.size:
        r = int(bad_zero[0])
        raise HardInfeasible([f"hard[{r}]"], f"hard row {r} is all zero and excludes 0")
    nonzero = A != 0.0
    nnz = nonzero.sum(axis=1)
    single = np.flatnonzero(nnz == 1)
    if single.size:
        idx = np.argmax(nonzero[single], axis=1)
        a = A[single, idx]
        with np.errstate(invalid="ignore"):
            blo = np.where(a > 0, lb[single] / a, ub[single] / a)
            bhi = np.where(a > 0, ub[single] / a, lb[single] / a)
        # Several rows may bound one variable: scatter into (rows × n), reduce.
        L = np.full((single.size, n), -np.inf)
        U = np.full((single.size, n), np.inf)
        L[np.arange(single.size), idx] = blo
        U[np.arange(single.size), idx] = bhi
        np.maximum(lo, L.max(axis=0), out=lo)
        np.minimum(hi, U.min(axis=0), out=hi)
    if np.any(lo > hi):
        _raise_crossing(problem, rate_bounds, lo, hi)
    keep = np.flatnonzero((nnz > 1) & ~zero)
    return lo, hi, Rows(A[keep].reshape(-1, n), lb[keep], ub[keep]), keep


def _raise_crossing(
    problem: HierarchicalProblem, rate_bounds: RateBounds | None, lo: np.ndarray, hi: np.ndarray
) -> None:
    """Name the bounds and singleton rows that cross for the first such variable."""
    i = int(np.flatnonzero(lo > hi)[0])
    names: list[str] = []
    if np.isfinite(problem.x_lb[i]) or np.isfinite(problem.x_ub[i]):
        names.append(f"bounds[{i}]")
    if rate_bounds is not None:
        names.append(f"rate_bounds[{i}]")
    A = problem.hard.A
    for r in np.flatnonzero((np.count_nonzero(A, axis=1) == 1) & (A[:, i] != 0.0)):
        names.append(f"hard[{int(r)}]")
    # Keep only the sources whose own bound takes part in the crossing.
    tight = [s for s in names if _bound_of(problem, rate_bounds, s, i, lo[i], hi[i])]
    rows = tight or names
    raise HardInfeasible(
        rows, f"x[{i}] must lie in [{lo[i]:.6g}, {hi[i]:.6g}]: {' and '.join(rows)} conflict"
    )


def _bound_of(
    problem: HierarchicalProblem,
    rate_bounds: RateBounds | None,
    name: str,
    i: int,
    lo: float,
    hi: float,
) -> bool:
    """Does source ``name`` supply the (crossed) lower or upper bound of x[i]?"""
    if name.startswith("bounds"):
        cands = (problem.x_lb[i], problem.x_ub[i])
    elif name.startswith("rate_bounds"):
        assert rate_bounds is not None
        rlo, rhi = rate_bounds.box()
        cands = (rlo[i], rhi[i])
    else:
        r = int(name[5:-1])
        a = problem.hard.A[r, i]
        b = (problem.hard.lb[r] / a, problem.hard.ub[r] / a)
        cands = (min(b), max(b))
    return bool(np.isclose(cands[0], lo) or np.isclose(cands[1], hi))
