"""The hierarchy as a certificate sees it: hard rows, the merged box, the levels, Q.

Shared by the verifier and the certifier, so both read a problem the same way.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from taskstack.hlp.certificate._schema import (
    HIERARCHIES,
    L2_STEP,
    LEAST_SQUARES,
    LP_LEVEL,
    LS_LEVEL,
    REGULARIZATION_LEVEL,
)
from taskstack.hlp.problem import HierarchicalProblem, Rows, row_norms
from taskstack.hlp.settings import RateBounds, Regularization
from taskstack.tolerances import HQP_DAMPING


class StackForm(NamedTuple):
    """The hierarchy in certificate form: hard rows, merged box, levels, optional Q."""

    n: int
    hard: Rows
    lo: np.ndarray  # box ∩ rate box
    hi: np.ndarray
    names: tuple[str, ...]  # the certified levels (LP: the x = 0 level of l1 included)
    levels: tuple[Rows, ...]
    Q: np.ndarray | None  # ℓ2 step, or least squares' damping
    soft: Rows  # every level's rows, stacked in level order
    start: np.ndarray  # level i's rows are soft[start[i]:start[i + 1]]
    hard_norms: np.ndarray  # ‖a_r‖ of each hard row
    norm_sums: np.ndarray  # N_i = Σ_j ‖a_ij‖ per LP level
    # Over [hard rows | box | soft rows]: which sides exist, and the bounds (0 where missing).
    has_lb: np.ndarray
    has_ub: np.ndarray
    lb0: np.ndarray
    ub0: np.ndarray
    hierarchy: str  # "l1" or "least_squares"
    damping: float  # δ of least squares' damped level (0: none)
    damped: int  # that level's index (the last with a non-zero row), −1 if none


def stack_form(
    problem: HierarchicalProblem,
    rate_bounds: RateBounds | None,
    regularization: Regularization | str,
    l2_Q: np.ndarray | None,
    hierarchy: str = "l1",
) -> StackForm:
    if hierarchy not in HIERARCHIES:
        raise ValueError(f"hierarchy: expected one of {HIERARCHIES}, got {hierarchy!r}")
    reg = Regularization(regularization)
    ls = hierarchy == LEAST_SQUARES
    n = problem.n
    lo, hi = np.asarray(problem.x_lb, float), np.asarray(problem.x_ub, float)
    if rate_bounds is not None:
        rlo, rhi = rate_bounds.box()
        lo, hi = np.maximum(lo, rlo), np.minimum(hi, rhi)
    names = [lv.name for lv in problem.levels]
    levels = [lv.rows for lv in problem.levels]
    if reg == Regularization.L1 and not ls:
        names.append(REGULARIZATION_LEVEL)
        levels.append(Rows(np.eye(n), np.zeros(n), np.zeros(n)))
    Q = None
    if reg == Regularization.L2 or (ls and reg == Regularization.L1):  # hqp's l1 damps by ½‖x‖²
        Q = np.eye(n) if l2_Q is None or reg == Regularization.L1 else (
            np.asarray(l2_Q, dtype=float).reshape(n, n))  # fmt: skip
    damping = damping_of(hierarchy, reg)
    damped = -1
    if damping > 0.0:
        nonzero = [k for k, r in enumerate(levels) if r.m and np.any(r.A)]
        damped = nonzero[-1] if nonzero else -1
    soft = Rows.stack(levels, n)
    m = np.array([r.m for r in levels], dtype=int)
    start = np.concatenate([[0], np.cumsum(m)]).astype(int)
    norms = row_norms(soft.A)
    norm_sums = np.add.reduceat(norms, start[:-1]) if soft.m else np.zeros(len(levels))
    norm_sums = np.where(m > 0, norm_sums, 0.0)  # reduceat repeats an entry for empty levels
    lb = np.concatenate([problem.hard.lb, lo, soft.lb])
    ub = np.concatenate([problem.hard.ub, hi, soft.ub])
    has_lb, has_ub = np.isfinite(lb), np.isfinite(ub)
    return StackForm(n, problem.hard, lo, hi, tuple(names), tuple(levels), Q, soft, start,
                  row_norms(problem.hard.A), norm_sums, has_lb, has_ub,
                  np.where(has_lb, lb, 0.0), np.where(has_ub, ub, 0.0), hierarchy, damping,
                  damped)  # fmt: skip


def damping_of(hierarchy: str, regularization: Regularization | str) -> float:
    """δ of the damped level: hqp's Tikhonov term (least squares with l1 or l2), else 0."""
    damped = hierarchy == LEAST_SQUARES and Regularization(regularization) != Regularization.NONE
    return HQP_DAMPING if damped else 0.0


def certified_steps(st: StackForm) -> list[tuple[str, str, int, int]]:
    """(name, objective, row blocks, keeps) of each certified step, in order."""
    p = len(st.levels)
    if st.hierarchy == LEAST_SQUARES:  # the kept levels are rows: no keeps
        out = [(st.names[k], LS_LEVEL, k + 1, 0) for k in range(p)]
        if st.Q is not None and st.damped < 0:  # no level to damp: ½xᵀQx over the last set
            out.append((REGULARIZATION_LEVEL, L2_STEP, p, 0))
        return out
    out = [(st.names[k], LP_LEVEL, k + 1, k) for k in range(p)]
    if st.Q is not None:
        out.append((REGULARIZATION_LEVEL, L2_STEP, p, p))
    return out
