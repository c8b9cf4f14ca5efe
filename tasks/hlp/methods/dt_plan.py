"""The duality-trick fold (letter §II-C) compiled once: the folded LP, its size, its refusal.

Every LP is kept in the general form ``min cᵀz s.t. E z = e, G z ≥ h, z_j ≥ 0 (j ∈ P)``. The
fold only stacks, transposes and negates, so every number of the folded LP is ``±`` one number
of the elastic LP (a coefficient, a row or column bound, a slack cost) or a constant.
:class:`DTPlan` runs the fold once on *tags*: integers ``±i`` that stand for ``±source[i]``,
the source vector being the elastic LP's arrays laid end to end after the constants 0 and 1.
It keeps the row-wise pattern; each call gathers the elastic LP's numbers into preallocated
arrays. What the fold depends on beyond the compiled elastic structure (which rows are
equalities or have finite sides this step, which x bounds are fixed, kept or left out, which
levels have rows) is the plan's *key* (:func:`row_classes`, :func:`box_classes`). The folded
LP doubles per level: :func:`folded_size` gives its exact size from the level sizes alone, and
one past ``DT_MAX_ROWS`` rows or ``DT_MAX_NNZ`` entries is refused before it is built.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from taskstack.hlp.elastic import ElasticLP, HardInfeasible
from taskstack.hlp.model import RowwiseLP
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.settings import RateBounds, Regularization
from taskstack.tolerances import DT_BOX_RELAX, DT_MAX_NNZ, DT_MAX_ROWS

__all__ = [
    "REFUSED",
    "DTPlan",
    "FoldedSize",
    "box_classes",
    "dt_refusal",
    "fold",
    "folded_size",
    "problem_folded_size",
    "refusal",
    "row_classes",
]

# Row and bound classes (bit sets): an equality / fixed x, a finite (kept) lower, upper side.
_EQ, _LO, _HI = 1, 2, 4
_ZERO, _ONE = 0, 1  # tags of the constants 0 and 1
_NO_COST = np.zeros(0)  # ElasticLP.rowwise is read here for its shared arrays only


class FoldedSize(NamedTuple):
    """Size of a folded LP: rows, columns and entries of its matrix."""

    rows: int
    cols: int
    nnz: int

    @property
    def over_limit(self) -> bool:
        """Over ``DT_MAX_ROWS`` rows or ``DT_MAX_NNZ`` entries: DT refuses it."""
        return self.rows > DT_MAX_ROWS or self.nnz > DT_MAX_NNZ


REFUSED = "DT refused"  # how a refusal's message starts


def refusal(size: FoldedSize, levels: int) -> str:
    """The message of a refused call (names the size and the limits)."""
    return (
        f"{REFUSED}: the folded LP of {levels} LP levels would have {size.rows} rows, "
        f"{size.cols} columns and {size.nnz} non-zeros, over the limit of {DT_MAX_ROWS} rows "
        f"and {DT_MAX_NNZ} non-zeros (it doubles per level)"
    )


@dataclass
class _Coo:
    """Tagged entries of a block of rows: row, column, tag."""

    row: np.ndarray
    col: np.ndarray
    tag: np.ndarray

    def take(self, mask: np.ndarray) -> _Coo:
        return _Coo(self.row[mask], self.col[mask], self.tag[mask])

    @staticmethod
    def cat(parts: list[tuple[_Coo, int, int]]) -> _Coo:
        """Stack blocks given as ``(block, row offset, sign)``."""
        return _Coo(
            np.concatenate([p.row + off for p, off, _ in parts]),
            np.concatenate([p.col for p, _, _ in parts]),
            np.concatenate([p.tag * s for p, _, s in parts]),
        )


@dataclass
class _Tagged:
    """A general-form LP (module docstring) whose numbers are tags."""

    c: np.ndarray  # (ncol,)
    E: _Coo
    e: np.ndarray  # (ne,)
    G: _Coo
    h: np.ndarray  # (ng,)
    nonneg: np.ndarray  # (ncol,) bool: z_j ≥ 0

    @property
    def ncol(self) -> int:
        return self.c.size


class _Source:
    """The source vector of the tags: ``[0, 1, values, row_lb, row_ub, x_lb, x_ub, costs]``.

    With ``scale_costs`` each level's slack costs are divided by their largest; otherwise they
    are the elastic LP's. A level's costs are its rows' norms; as the folded LP's objective,
    dual-row bounds and weak-duality coefficients they would span what the document's scales
    span. A positive factor leaves a level's optimal set, and so every answer, as it is, and
    scales only its multipliers.
    """

    def __init__(self, el: ElasticLP, scale_costs: bool = True) -> None:
        self.scale_costs = scale_costs
        lp = el.rowwise(_NO_COST)
        nnz, nrow = lp.values.size, lp.row_lb.size
        self.val = 2  # entry i of the elastic CSR
        self.rlb = self.val + nnz  # row bounds
        self.rub = self.rlb + nrow
        self.xlb = self.rub + nrow  # folded x bounds
        self.xub = self.xlb + el.n
        self.cost = self.xub + el.n  # slack costs (column n + i of the elastic LP)
        self.size = self.cost + el.slack_cost.size

    def fill(self, el: ElasticLP, out: np.ndarray) -> None:
        lp, n = el.rowwise(_NO_COST), el.n
        out[_ZERO], out[_ONE] = 0.0, 1.0
        np.concatenate(
            [lp.values, lp.row_lb, lp.row_ub, lp.col_lb[:n], lp.col_ub[:n], el.slack_cost],
            out=out[2:],
        )
        if self.scale_costs:
            top = np.array([b.slack_cost.max(initial=0.0) or 1.0 for b in el.blocks])
            out[self.cost :] /= top[el.slack_level]


def row_classes(el: ElasticLP) -> np.ndarray:
    """Class of each hard and soft row of ``el`` this step (0: free, e.g. an all-zero row)."""
    lp = el.rowwise(_NO_COST)
    m = int(el.sum_rows[0]) if el.sum_rows.size else lp.row_lb.size
    lb, ub = lp.row_lb[:m], lp.row_ub[:m]
    eq = lb == ub
    cls = np.where(eq, _EQ, 0) | np.where(~eq & (lb > -np.inf), _LO, 0)
    return (cls | np.where(~eq & (ub < np.inf), _HI, 0)).astype(np.uint8)


def box_classes(el: ElasticLP, relax: bool) -> np.ndarray:
    """Class of each x bound pair: fixed, or which finite sides are kept as rows.

    With ``relax``, sides with ``|bound| ≥ DT_BOX_RELAX`` are left out: as rows, a ±1e6 box
    enters every weak-duality row as coefficients beside O(1) entries. The answer is then the
    lexicographic optimum without them, which is the optimum with them when it meets them (a
    smaller feasible set that still holds it); :meth:`DTPlan.misses_left_out` checks it.
    """
    lo, hi = el.x_lb, el.x_ub
    fixed = lo == hi
    keep_lo, keep_hi = ~fixed & (lo > -np.inf), ~fixed & (hi < np.inf)
    if relax:
        keep_lo &= np.abs(lo) < DT_BOX_RELAX
        keep_hi &= np.abs(hi) < DT_BOX_RELAX
    cls = np.where(fixed, _EQ, 0) | np.where(keep_lo, _LO, 0) | np.where(keep_hi, _HI, 0)
    return cls.astype(np.uint8)


class _Rows:
    """The elastic LP's hard and soft rows as tagged entries, split by :func:`row_classes`."""

    def __init__(self, el: ElasticLP, src: _Source, cls: np.ndarray) -> None:
        lp = el.rowwise(_NO_COST)
        self.starts = np.append(lp.starts, lp.values.size).astype(np.int64)
        self.index = lp.index.astype(np.int64)
        self.n, self.src, self.cls = el.n, src, cls

    def _entries(self, sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(local row, position in the elastic CSR) of every entry of the rows ``sel``."""
        cnt = self.starts[sel + 1] - self.starts[sel]
        pos = np.repeat(self.starts[sel] - np.cumsum(cnt) + cnt, cnt) + np.arange(cnt.sum())
        return np.repeat(np.arange(sel.size), cnt), pos

    def split(
        self, rows: np.ndarray, colmap: np.ndarray
    ) -> tuple[_Coo, np.ndarray, _Coo, np.ndarray]:
        """Rows ``rows`` (columns renumbered by ``colmap``) in general form: the equalities
        (``E``, ``e``), then the lower sides and the negated upper sides (``G``, ``h``)."""
        cls, s = self.cls[rows], self.src
        blocks = []
        for kind, sign in ((_EQ, 1), (_LO, 1), (_HI, -1)):
            sel = rows[(cls & kind) != 0]
            r, pos = self._entries(sel)
            coo = _Coo(r, colmap[self.index[pos]], sign * (s.val + pos))
            bound = -(s.rub + sel) if kind == _HI else s.rlb + sel
            blocks.append((coo, bound.astype(np.int64)))
        (E, e), (G_lo, h_lo), (G_hi, h_hi) = blocks
        return E, e, _Coo.cat([(G_lo, 0, 1), (G_hi, h_lo.size, 1)]), np.concatenate([h_lo, h_hi])

    def counts(self, rows: np.ndarray) -> tuple[int, int, int, int, int, int]:
        """What :meth:`split` makes of ``rows``, counted: equality rows, ``≥`` rows, then the
        entries on x and on slacks of the equalities and of the ``≥`` rows."""
        cls = self.cls[rows]
        eq, lo, hi = ((cls & kind) != 0 for kind in (_EQ, _LO, _HI))

        def per_row(mask: np.ndarray) -> np.ndarray:
            cs = np.concatenate([[0], np.cumsum(mask)])
            return cs[self.starts[rows + 1]] - cs[self.starts[rows]]

        nx = per_row(self.index < self.n)
        nsl = self.starts[rows + 1] - self.starts[rows] - nx
        sides = lo.astype(int) + hi
        return (
            int(eq.sum()), int(sides.sum()), int((nx * eq).sum()), int((nsl * eq).sum()),
            int((nx * sides).sum()), int((nsl * sides).sum()),
        )  # fmt: skip


def _colmap(el: ElasticLP, k: int, first: int) -> np.ndarray:
    """Elastic column → folded column: x kept, level ``k``'s slacks to ``first, …``."""
    colmap = np.full(el.shape[1], -1, dtype=np.int64)
    colmap[: el.n] = np.arange(el.n)
    cols = el.blocks[k].slack_cols
    colmap[cols] = first + np.arange(cols.size)
    return colmap


def _level_rows(el: ElasticLP, k: int) -> np.ndarray:
    r = el.blocks[k].rows
    return np.arange(r.start, r.stop)


def first_level(el: ElasticLP, k: int, rows: _Rows, box: np.ndarray) -> _Tagged:
    """SLP's LP for LP level ``k`` alone: x, the hard rows, the kept x bounds (fixed ones as
    equalities), level ``k``'s rows and slacks."""
    n, src = el.n, rows.src
    slack_cols = el.blocks[k].slack_cols
    R = np.concatenate([np.arange(el.n_hard_rows), _level_rows(el, k)])
    E, e, G, h = rows.split(R, _colmap(el, k, n))
    fixed, lo, hi = (np.flatnonzero(box & kind) for kind in (_EQ, _LO, _HI))

    def unit(cols: np.ndarray) -> _Coo:
        return _Coo(np.arange(cols.size), cols, np.full(cols.size, _ONE, dtype=np.int64))

    E = _Coo.cat([(E, 0, 1), (unit(fixed), e.size, 1)])
    G = _Coo.cat([(G, 0, 1), (unit(lo), h.size, 1), (unit(hi), h.size + lo.size, -1)])
    return _Tagged(
        c=np.concatenate([np.zeros(n, np.int64), src.cost + slack_cols - n]),
        E=E,
        e=np.concatenate([e, src.xlb + fixed]),
        G=G,
        h=np.concatenate([h, src.xlb + lo, -(src.xub + hi)]),
        nonneg=np.concatenate([np.zeros(n, bool), np.ones(slack_cols.size, bool)]),
    )


def fold(lp: _Tagged, el: ElasticLP, k: int, rows: _Rows) -> _Tagged:
    """Next LP: ``lp``'s constraints, its dual with a zero gap, level ``k``'s rows."""
    nz, ne, ng = lp.ncol, lp.e.size, lp.h.size
    slack_cols = el.blocks[k].slack_cols
    ns = slack_cols.size
    mu0, la0 = nz + ns, nz + ns + ne  # columns: [z (nz) | new slacks (ns) | μ (ne) | λ (ng)]
    Ek, ek, Gk, hk = rows.split(_level_rows(el, k), _colmap(el, k, nz))
    # Dual feasibility: column j of [E; G] becomes row j over (μ, λ); free j → equality.
    free = ~lp.nonneg
    drow = np.empty(nz, dtype=np.int64)  # place of column j's row in its block
    drow[free] = np.arange(np.count_nonzero(free))
    drow[lp.nonneg] = np.arange(nz - np.count_nonzero(free))
    D = _Coo(
        drow[np.concatenate([lp.E.col, lp.G.col])],
        np.concatenate([mu0 + lp.E.row, la0 + lp.G.row]),
        np.concatenate([lp.E.tag, lp.G.tag]),
    )
    on_free = free[np.concatenate([lp.E.col, lp.G.col])]
    # Reversed weak duality eᵀμ + hᵀλ − cᵀz ≥ 0 (a zero tag is no entry).
    cz, ce, ch = np.flatnonzero(lp.c), np.flatnonzero(lp.e), np.flatnonzero(lp.h)
    gap = _Coo(
        np.zeros(cz.size + ce.size + ch.size, dtype=np.int64),
        np.concatenate([cz, mu0 + ce, la0 + ch]),
        np.concatenate([-lp.c[cz], lp.e[ce], lp.h[ch]]),
    )
    n_free = int(np.count_nonzero(free))
    g_dual = ng + hk.size  # first dual row of a sign-constrained column
    G = [(lp.G, 0, 1), (Gk, ng, 1), (D.take(~on_free), g_dual, -1), (gap, g_dual + nz - n_free, 1)]
    sign = [lp.nonneg, np.ones(ns, bool), np.zeros(ne, bool), np.ones(ng, bool)]
    cost = [np.zeros(nz, np.int64), rows.src.cost + slack_cols - el.n, np.zeros(ne + ng, np.int64)]
    return _Tagged(
        c=np.concatenate(cost),
        E=_Coo.cat([(lp.E, 0, 1), (Ek, ne, 1), (D.take(on_free), ne + ek.size, 1)]),
        e=np.concatenate([lp.e, ek, lp.c[free]]),
        G=_Coo.cat(G),
        h=np.concatenate([lp.h, hk, -lp.c[lp.nonneg], [_ZERO]]),
        nonneg=np.concatenate(sign),
    )


def folded_size(el: ElasticLP, active: list[int], cls: np.ndarray, box: np.ndarray) -> FoldedSize:
    """Exact size of :class:`DTPlan`'s LP from the level sizes alone (nothing big is built).

    If level ``k``'s LP has ``n_z`` columns, ``n_e + n_g`` rows and ``N`` entries, level
    ``k+1``'s has ``n_z + s + n_e + n_g`` columns, ``n_e + n_g + m + n_z + 1`` rows and
    ``2N + …`` entries (``s`` slacks and ``m`` rows of the new level): it doubles per level.

    Tracked per LP: columns (free, sign-constrained), equality and ``≥`` rows, their entries
    by row kind and by column kind, and the non-zero tags of ``e``, ``h``, ``c``. The fold maps
    them as :func:`fold` builds: the dual rows of the free columns are equalities holding those
    columns' entries, the others ``≥`` rows; μ's columns hold E's entries, λ's G's; the gap row
    holds one entry per non-zero tag of ``c``, ``e``, ``h``; only the newest level's slacks
    have costs (all sign-constrained), so ``e`` gains no non-zero tag from the dual rows.
    """
    rows = _Rows(el, _Source(el), cls)
    R = np.concatenate([np.arange(el.n_hard_rows), _level_rows(el, active[0])])
    ne, ng, ex, es, gx, gs = rows.counts(R)
    fixed = int(np.count_nonzero(box & _EQ))
    nbox = int(np.count_nonzero(box & _LO) + np.count_nonzero(box & _HI))
    ns = el.blocks[active[0]].slack_cols.size
    nz, nfree, nnn = el.n + ns, el.n, ns
    ne, ng = ne + fixed, ng + nbox
    nnz_e, nnz_g = ex + es + fixed, gx + gs + nbox  # entries by row kind
    nnz_free, nnz_nn = ex + gx + fixed + nbox, es + gs  # … by column kind
    e_nz, h_nz, c_nz = ne, ng, ns
    for k in active[1:]:
        ns = el.blocks[k].slack_cols.size
        nek, ngk, ex, es, gx, gs = rows.counts(_level_rows(el, k))
        gap = c_nz + e_nz + h_nz
        nnz_e, nnz_g, nnz_free, nnz_nn = (
            nnz_e + ex + es + nnz_free,
            nnz_g + gx + gs + nnz_nn + gap,
            nnz_free + ex + gx + nnz_e + e_nz,
            nnz_nn + es + gs + c_nz + nnz_g + h_nz,
        )
        e_nz, h_nz, c_nz = e_nz + nek, h_nz + ngk + c_nz, ns
        nz, nfree, nnn, ne, ng = (
            nz + ns + ne + ng, nfree + ne, nnn + ns + ng, ne + nek + nfree, ng + ngk + nnn + 1
        )  # fmt: skip
    return FoldedSize(ne + ng, nz, nnz_e + nnz_g)


def problem_folded_size(
    problem: HierarchicalProblem,
    *,
    regularization: Regularization | str = Regularization.NONE,
    rate_bounds: RateBounds | None = None,
) -> FoldedSize | None:
    """Size of the folded LP DT would solve for ``problem`` (None: no level has rows), e.g. to
    refuse a request before solving (``.over_limit``). Compiles the elastic LP only.

    Raises:
        HardInfeasible: the hard level is contradictory from its bounds alone.
    """
    el = ElasticLP(problem, regularization=regularization, rate_bounds=rate_bounds)
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    if not active:
        return None
    return folded_size(el, active, row_classes(el), box_classes(el, True))


def dt_refusal(
    problem: HierarchicalProblem,
    *,
    regularization: Regularization | str = Regularization.NONE,
    rate_bounds: RateBounds | None = None,
) -> str | None:
    """Why DT would refuse ``problem`` (its folded LP is past ``DT_MAX_ROWS``/``DT_MAX_NNZ``),
    or None when it would solve it. A hard level infeasible from its bounds alone is not a
    refusal: the solve reports it."""
    try:
        el = ElasticLP(problem, regularization=regularization, rate_bounds=rate_bounds)
    except HardInfeasible:
        return None
    active = [k for k, b in enumerate(el.blocks) if b.m > 0]
    if not active:
        return None
    size = folded_size(el, active, row_classes(el), box_classes(el, True))
    return refusal(size, len(active)) if size.over_limit else None


def first_dt_refusal(
    documents: Sequence[Any], regularization: Regularization | str
) -> tuple[int, str] | None:
    """The index of the first problem document (``to_problem``, ``to_rate_bounds``) DT would
    refuse, and why (:func:`dt_refusal`); None when it would solve them all."""
    for i, d in enumerate(documents):
        why = dt_refusal(d.to_problem(), regularization=regularization,
                         rate_bounds=d.to_rate_bounds())  # fmt: skip
        if why is not None:
            return i, why
    return None


class DTPlan:
    """The folded LP of one elastic structure and key, compiled; :meth:`gather` fills it.

    Level 1's LP is that of SLP (x, the hard rows, the x bounds as rows, level 1's rows and
    slacks). Its dual is ``max eᵀμ + hᵀλ`` s.t. ``(Eᵀμ + Gᵀλ)_j = c_j`` (j ∉ P),
    ``(Eᵀμ + Gᵀλ)_j ≤ c_j`` (j ∈ P), ``λ ≥ 0``. Level ``k+1``'s LP keeps level ``k``'s
    constraints, adds its own soft rows and slacks, the dual feasibility of level ``k`` over new
    variables ``(μ_k, λ_k)``, and the *reversed weak-duality row* ``eᵀμ_k + hᵀλ_k ≥ c_kᵀz``:
    only a zero duality gap satisfies it, so level ``k``'s violation is held at its optimum
    without ever solving level ``k``. Sign-constrained variables are kept as column signs
    (they dualise to inequality rows, not to new variables). One solve of the last LP gives
    every level's optimum.

    Args:
        el: the elastic LP (its structure; numbers are read by :meth:`gather`).
        active: LP levels with rows, in priority order (at least one).
        cls: :func:`row_classes` of ``el``.
        box: :func:`box_classes` of ``el``.
        scale_costs: divide each level's slack costs by their largest (:class:`_Source`).
    """

    def __init__(
        self,
        el: ElasticLP,
        active: list[int],
        cls: np.ndarray,
        box: np.ndarray,
        *,
        scale_costs: bool = True,
    ) -> None:
        self.src = _Source(el, scale_costs)
        rows = _Rows(el, self.src, cls)
        lp = first_level(el, active[0], rows, box)
        for k in active[1:]:
            lp = fold(lp, el, k, rows)
        ne, nrow = lp.e.size, lp.e.size + lp.h.size
        r = np.concatenate([lp.E.row, ne + lp.G.row])
        col = np.concatenate([lp.E.col, lp.G.col])
        order = np.lexsort((col, r))
        self.starts = np.searchsorted(r[order], np.arange(nrow)).astype(np.int32)
        self.index = col[order].astype(np.int32)
        self._values = _Gather(np.concatenate([lp.E.tag, lp.G.tag])[order])
        self._row_lb = _Gather(np.concatenate([lp.e, lp.h]))
        self._row_ub = _Gather(lp.e)  # the ≥ rows' upper bounds stay +∞
        self._c = _Gather(lp.c)
        self._src = np.zeros(self.src.size)
        self.row_ub = np.full(nrow, np.inf)
        self.col_lb = np.where(lp.nonneg, 0.0, -np.inf)
        self.col_ub = np.full(lp.ncol, np.inf)
        self.shape = (nrow, lp.ncol)
        # x bounds left out, checked against the answer.
        self.left_out_lo = ((box & (_EQ | _LO)) == 0) & (el.x_lb > -np.inf)
        self.left_out_hi = ((box & (_EQ | _HI)) == 0) & (el.x_ub < np.inf)

    @property
    def nnz(self) -> int:
        return int(self._values.out.size)

    def gather(self, el: ElasticLP) -> RowwiseLP:
        """The folded LP with this call's numbers (arrays reused between calls)."""
        s = self._src
        self.src.fill(el, s)
        ne = self._row_ub.out.size
        self.row_ub[:ne] = self._row_ub(s)
        return RowwiseLP(self._c(s), self.col_lb, self.col_ub, self._row_lb(s), self.row_ub,
                         self.starts, self.index, self._values(s))  # fmt: skip

    def misses_left_out(self, el: ElasticLP, x: np.ndarray) -> bool:
        """Does ``x`` violate an x bound the plan left out?"""
        lo, hi = self.left_out_lo, self.left_out_hi
        return bool(np.any(x[lo] < el.x_lb[lo]) or np.any(x[hi] > el.x_ub[hi]))


class _Gather:
    """``out = sign · source[index]`` for a fixed tag array (preallocated output)."""

    def __init__(self, tags: np.ndarray) -> None:
        self.index = np.abs(tags)
        self.sign = np.where(tags < 0, -1.0, 1.0)
        self.out = np.zeros(tags.size)

    def __call__(self, source: np.ndarray) -> np.ndarray:
        np.take(source, self.index, out=self.out)
        self.out *= self.sign
        return self.out
