"""HiGHS's optimal basis refactored as a kept one, for adaptive WLP's level proofs.

After the kept basis answered a call, adaptive WLP proves its level checks on that check's LU,
duals and signs in one compiled call (``basis_proof.kept_basis_proves_levels``). After HiGHS
answered, the proofs had HiGHS's factor behind one BTRAN per objective and numpy around it,
several times the cost. :class:`HighsBasisFactor` gives
HiGHS's basis the kept basis' form instead (kernel: :mod:`taskstack.hlp.kernels._proofs`), so
the same compiled proofs run after either; a basis it refuses leaves them on HiGHS's factor.
"""

from __future__ import annotations

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends.kept_basis import (
    BASIC,
    LOWER,
    UPPER,
    ZERO,
    CheckedBasis,
    KeptBasis,
    KeptDuals,
)
from taskstack.hlp.elastic import ElasticLP
from taskstack.tolerances import (
    ADAPT_BASIS_DUAL_TOL,
    ADAPT_IMPROVEMENT,
    ADAPT_IMPROVEMENT_REL,
    KEPT_BASIS_MAX_ENTRIES,
    LP_PRIMAL_FEASIBILITY,
)

HIGHS_INFINITE = 1e20  # HiGHS reads costs and bounds this large as infinite (never checked)
_ZERO = np.zeros(1)


class HighsBasisFactor:
    """HiGHS's optimal basis in the kept-basis check's form (:meth:`proofs`): the proofs after a
    HiGHS run read the same compiled LU, duals and signs as after a kept basis, instead of
    HiGHS's factor one BTRAN at a time and numpy around it. Buffers are kept per LP shape."""

    def __init__(self) -> None:
        self._bounds = np.zeros(0)  # [lb | ub | 0] of the LP's variables
        self._c = np.zeros(0)

    def proofs(
        self,
        el: ElasticLP,
        basic: np.ndarray,
        z: np.ndarray,
        v: np.ndarray,
        weights: np.ndarray,
        *,
        batched: bool = True,
    ) -> tuple[KeptDuals | None, tuple[int, int] | None] | None:
        """HiGHS's basis ``basic`` at its optimum ``z`` refactored as a kept basis of ``el``
        (the weighted costs of ``weights``, no sum row bounded), then the batched proofs of
        ``kept_basis_proves_levels`` on it.

        The statuses come from ``z`` (a nonbasic variable on the nearer finite bound of its
        value: :func:`highs_basis_statuses`); the factor is the kept-basis check's, its point
        held to the LP's bounds and to ``z`` within ``LP_PRIMAL_FEASIBILITY``: a proof from it
        is a proof at ``z``. The compiled check skips the weighted cost's dual signs: each proof
        solves and tests its own objective's duals, and an absolute ``LP_DUAL_FEASIBILITY`` on
        ``Σ ε_k c_k`` refused most bases of weights ≥ 1e5 (its residual, not its signs). The
        numpy path (``TASKSTACK_KERNELS=numpy``) keeps the whole check.

        Args:
            el: the elastic LP HiGHS solved.
            basic: HiGHS's basic variables (column ``j`` as ``j``, row ``r`` as ``−1 − r``).
            z: HiGHS's optimal point.
            v: each level's slack objective at ``z``.
            weights: the level weights ε of the solved cost ``Σ ε_k c_k``.
            batched: False: no batched proofs (each level goes to ``basis_proves_level``).

        Returns:
            None when the basis is refused (the proofs then read HiGHS's own factor); else
            ``(kept, fast)``: ``fast`` as ``kept_basis_proves_levels`` returns it (None without
            the kernels or ``batched``), ``kept`` the basis for the levels left to
            ``basis_proves_level`` (None when ``fast`` proved them all).
        """
        nrow, ncol = el.shape
        nvar = nrow + ncol
        if nrow * ncol > KEPT_BASIS_MAX_ENTRIES:
            return None
        if self._c.size != ncol or self._bounds.size != 2 * nvar + 1:
            self._c, self._bounds = np.zeros(ncol), np.zeros(2 * nvar + 1)
        c = el.weighted_costs(weights, out=self._c)
        bounds = self._bounds
        lb, ub = el.bounds()
        np.concatenate([lb, ub, _ZERO], out=bounds)
        rw = el.rowwise(c)
        csr = (rw.starts, rw.index, rw.values)
        kern = kernels.compiled()
        if kern is None:
            status = highs_basis_statuses(el, basic, z)
            if status is None:
                return None
            kept = KeptBasis(status[:ncol], status[ncol:])
            checked = kept.check(None, c, bounds[:nvar], bounds[nvar : 2 * nvar],
                                 bounds=bounds, csr=csr)  # fmt: skip
            if checked is None or not _same_vertex(checked.z, z):
                return None
            return KeptDuals(kept, None, checked, csr), None
        # (basic as HiGHS gives it, int32: the signature the warm-up compiled)
        ok, first, proved, status, u, y, lu, piv, open_sign, obj = kern.highs_basis_proofs(
            *csr, c, bounds, basic.astype(np.int32, copy=False), z, el.n, el.slack_level,
            el.slack_cost, v, np.asarray(el.stats.norm_sum, dtype=float), weights,
            LP_PRIMAL_FEASIBILITY, HIGHS_INFINITE, ADAPT_IMPROVEMENT, ADAPT_IMPROVEMENT_REL,
            ADAPT_BASIS_DUAL_TOL, batched,
        )  # fmt: skip
        if not ok:
            return None
        fast = (int(first), int(proved)) if batched else None
        if fast is not None and fast[0] < 0:
            return None, fast
        kept = KeptBasis(status[:ncol], status[ncol:])  # the levels left: numpy's form of it
        factor = CheckedBasis(u[:ncol], y, obj, lu, piv, open_sign)
        return KeptDuals(kept, None, factor, csr), fast


def highs_basis_proves_levels(
    factor: HighsBasisFactor,
    el: ElasticLP,
    basic: np.ndarray,
    z: np.ndarray,
    v: np.ndarray,
    weights: np.ndarray,
    *,
    batched: bool = True,
) -> tuple[KeptDuals | None, tuple[int, int] | None] | None:
    """:meth:`HighsBasisFactor.proofs` (adaptive WLP's call after a HiGHS run)."""
    return factor.proofs(el, basic, z, v, weights, batched=batched)


def highs_basis_statuses(el: ElasticLP, basic: np.ndarray, z: np.ndarray) -> np.ndarray | None:
    """HiGHS's statuses (``kept_basis.LOWER`` …) of the variables ``[columns | rows]`` for the
    basis ``basic`` at the point ``z`` of ``el``: a nonbasic variable on the nearer finite bound
    of its value (a row's: its activity), free with neither; None for an index out of range."""
    nrow, ncol = el.shape
    nvar = nrow + ncol
    var = np.where(basic >= 0, basic, ncol - 1 - basic)
    if var.size and (var.min() < 0 or var.max() >= nvar):
        return None
    values, row, col = el.entries()
    act = np.bincount(row, weights=values * z.take(col), minlength=nrow)
    value = np.concatenate([z, act])
    lb, ub = el.bounds()
    at_lo = (np.abs(value - lb) <= np.abs(value - ub)) & (lb > -np.inf)
    at_hi = ~at_lo & (ub < np.inf)
    status = np.where(at_lo, LOWER, np.where(at_hi, UPPER, ZERO)).astype(np.int8)
    status[var] = BASIC
    return status


def _same_vertex(u: np.ndarray, z: np.ndarray) -> bool:
    """The refactored basis' point is HiGHS's ``z`` (to the LP's feasibility tolerance)."""
    return u.size == z.size and bool(np.abs(u - z).max(initial=0.0) <= LP_PRIMAL_FEASIBILITY)
