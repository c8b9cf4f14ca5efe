"""Lexicographic least squares (HQP baseline): DAQP's native hierarchy, or a ProxSuite cascade.

Level ``k`` solves, over ``(x, v)`` with ``v`` free,

    min ½‖v‖²   s.t.  lb_k ≤ A_k x − v ≤ ub_k,  hard rows and bounds,
                      every higher level's residuals v_j* kept   (j < k),

in the problem's own units (``v`` is row ``j``'s distance to ``[lb_j, ub_j]`` in the document's
units, not normalised). Regularisation is HQP's Tikhonov damping: the last level adds ``½ δ xᵀQx``
(``δ = HQP_DAMPING``; ``l1`` and ``l2`` both mean it here, since the least-squares version of the
rows ``x = 0`` is ``½‖x‖²``). The letter's ℓ2 baseline: its ℓ1 violations are reported, not
minimised. The backends, the scaling and the retries: :class:`LexLeastSquares`.
"""

from __future__ import annotations

import time
from types import ModuleType

import numpy as np
from taskstack.hlp import kernels
from taskstack.hlp.backends.daqp import DaqpQP, Hierarchy, solve_hierarchy
from taskstack.hlp.backends.proxsuite import ProxQP
from taskstack.hlp.backends.qp import QP_BACKENDS
from taskstack.hlp.elastic import ElasticLP, kernel_layout
from taskstack.hlp.methods import hqp_check
from taskstack.hlp.methods.common import Outcome, Tally, failed
from taskstack.hlp.methods.hqp_check import check_or_repair, judged_levels, level_rows
from taskstack.hlp.methods.hqp_hierarchy import HierarchyLayout, build_hierarchy, sqrt_factor
from taskstack.hlp.model import BackendSolution, BackendStatus, LinearModel
from taskstack.hlp.problem import Rows, row_norms
from taskstack.hlp.result import Verification
from taskstack.hlp.settings import Regularization
from taskstack.tolerances import (
    HQP_CHECK_FLOOR,
    HQP_DAMPING,
    HQP_DAQP_ATTEMPTS,
    HQP_FIX_TOL,
    HQP_HARD_RETRY,
    HQP_PAD,
    L2_HARD,
    QP_TIME_LIMIT,
    ZERO_ROW_NORM,
)


class LexLeastSquares:
    """Persistent lexicographic least squares.

    **DAQP** (``qp_backend="daqp"``, default): one call with ``break_points``
    (``taskstack.hlp.backends.daqp.solve_hierarchy``). DAQP weights each row of a level by
    ``1/‖a‖²`` (it normalises rows), while the levels here are in the problem's units. So every
    level's rows are given one common norm ``ν_k`` before DAQP sees them — normalising then only
    scales that level's objective by ``1/ν_k²``, which does not move its minimisers:

    * the level is divided by ``ν_k`` (its largest row norm): levels scaled 1e6 apart (the
      feasible-hierarchy family) made DAQP fail at the smaller one;
    * a row of norm ``‖a‖/ν_k ≥ HQP_PAD`` is padded with ``√(1 − ‖a‖²/ν_k²)`` on one extra column
      ``d`` fixed at 0 (its residual is unchanged, its norm becomes 1);
    * a shorter row (padding would cancel digits) gets a residual variable ``e``: hard rows
      ``lb/ν_k ≤ a·x/ν_k − e ≤ ub/ν_k``, soft row ``e = 0``;
    * the damping: rows ``√δ Lᵀx = 0`` (``Q = LLᵀ``) join the last level, padded the same way,
      so it minimises ``(Σ v_j² + δ xᵀQx)/ν_p²``.

    A first version with a residual variable for every row and 17 more variables carrying the
    damping was 2.7× slower inside DAQP; damping rows put straight into the last level without
    padding are normalised to weight 1 (both measured). DAQP fixes the residuals a level reached to
    its primal tolerance: the first attempt's 1e-11 makes it agree with an exact cascade to ~5e-10
    (its default 1e-6 to ~1e-6). What freedom is left after the last level goes to ``min ½‖z‖²``
    (DAQP's identity metric): with regularisation ``none`` the answer is the minimum-norm
    least-squares point.

    In a control loop the hierarchy's arrays are kept (``HierarchyLayout``, module
    ``hqp_hierarchy``): allocated with their constant entries when the structure is first seen
    (level sizes, short rows, damping) and refilled in place each step, with the elastic plan's
    own row norms and without its LP numbers (``ElasticLP(lp_values=False)``); a row without
    direction, or an empty level, takes the general build. ``tests/hlp/test_hqp_backends.py``
    checks the refilled arrays against the general build to the bit. With the kernels, the
    fill and the answer's first judgement (its hard violation, the level check's gradient
    test) are one compiled call each; the judgement also measures what the result reports
    (each level's ℓ1 violation, ``½xᵀQx``: ``Outcome.violations``), so the solver builds the
    result from it without a pass of its own.

    DAQP's dual active set can still fail on degenerate stacks (rank-deficient, duplicated rows)
    or return a point that misses a hard row by ~1e-8, erratically in its settings. So the call
    tries ``HQP_DAQP_ATTEMPTS`` — pairs (ρ, primal tolerance), the later ones looser — until an
    answer meets the hard level to ``HQP_HARD_RETRY``; an answer off it by more than ``L2_HARD``
    is never returned. Measured on the feasible-hierarchy family (200 problems, 1–40 variables,
    levels scaled 10^±6): 185 answered at the first attempt, all 200 within six; without the
    retries 11 failed. When no attempt answers and the hard level alone is infeasible, the
    status is INFEASIBLE (the solver then names the rows). An answer on the hard level that the
    level check (``hqp_check``) cannot verify also moves on to the next attempt before the exact
    cascade runs: on 4 of 5000 dual-arm steps the first answer sat a few 1e-10 off its level's
    stationarity, the cascade took ~10 ms (over the 2 ms budget) to confirm it, and the next
    attempt's answer passed the check.

    **ProxSuite** (``qp_backend="proxsuite"``): the former cascade, one kept QP per level (each
    solve started cold: see the backend); a solved level's residuals become equalities (slabs
    of ±``HQP_FIX_TOL`` on a retry). A separate last QP over the fixed set would be exact but is
    often a single point, which ProxSuite then calls infeasible: hence the damping folded into
    the last level.

    Args:
        qp_backend: ``daqp`` (one hierarchical DAQP call) or ``proxsuite`` (a cascade of
            ProxSuite QPs, one kept per level).
    """

    def __init__(self, qp_backend: str = "daqp") -> None:
        name = str(qp_backend)
        if name not in QP_BACKENDS:
            raise ValueError(f"unknown QP backend {qp_backend!r}; choose one of {QP_BACKENDS}")
        self.qp_backend = name
        self._qps: dict[int, ProxQP] = {}
        self._daqp = DaqpQP()
        self._layout: HierarchyLayout | None = None
        self._check_failed = False  # the level check failed on the DAQP answer of this call
        # (plan, its soft rows, hqp_point's arguments after x and the norms)
        self._point: tuple[ElasticLP, Rows, tuple[object, ...] | None] | None = None
        # (the plan's Q it was last asked for, √δ·Lᵀ, its row norms)
        self._damp: tuple[np.ndarray | None, np.ndarray, np.ndarray] | None = None

    def solve(self, el: ElasticLP, tally: Tally, *, time_limit_s: float | None = None) -> Outcome:
        """The lexicographic least-squares x of ``el``'s problem (module docstring).

        Args:
            el: the compiled problem (its levels, folded bounds, hard rows, ``Q``).
            tally: the call's tally (solves added; its deadline respected).
            time_limit_s: budget of this call [s] (``QP_TIME_LIMIT`` if None; the tally's
                deadline, when earlier, wins).
        """
        deadline = time.perf_counter() + (QP_TIME_LIMIT if time_limit_s is None else time_limit_s)
        if tally.deadline is not None:
            deadline = min(deadline, tally.deadline)
        if self.qp_backend == "daqp":
            self._check_failed = False
            out = self._solve_daqp(el, tally, deadline)
            if out.verification is not None:  # the level check verified it already
                return out
            return _checked(el, out, deadline, check=not self._check_failed)
        return _checked(el, self._solve_cascade(el, tally, deadline), deadline)

    # ------------------------------------------------------------------ DAQP
    def _solve_daqp(self, el: ElasticLP, tally: Tally, deadline: float) -> Outcome:
        n = el.n
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return Outcome(BackendStatus.TIME_LIMIT, None, "HQP: time budget used up")
        damping = None
        if el.regularization is not Regularization.NONE:
            damping = self._damping_rows(el)
        h = self._hierarchy(el, damping)
        if h is None:  # no relaxable rows: the Q-norm-minimal point of the hard level
            sol = tally.add(self._daqp.solve(_hard_qp(el), time_limit_s=left))
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "HQP regularisation")
            return Outcome(BackendStatus.OPTIMAL, np.asarray(sol.z, dtype=float)[:n].copy())
        best: tuple[float, np.ndarray] | None = None
        # the first answer on the hard level that the level check did not verify
        unverified: Outcome | None = None
        last = None
        for rho, primal_tol in HQP_DAQP_ATTEMPTS:
            sol = tally.add(solve_hierarchy(h, time_limit_s=left, rho_soft=rho,
                                            primal_tol=primal_tol))  # fmt: skip
            last = sol
            if sol.status in (BackendStatus.TIME_LIMIT, BackendStatus.ITERATION_LIMIT):
                # the budget is spent: no retry
                return failed(sol, "HQP") if unverified is None else unverified
            if sol.status == BackendStatus.OPTIMAL:
                z = sol.z
                assert z is not None
                hard, verified, report = self._judge(el, z)
                if hard <= HQP_HARD_RETRY:
                    x = z[:n]  # (z is this solve's own array)
                    if verified:
                        return Outcome(BackendStatus.OPTIMAL, x, hard_violation=hard,
                                       verification=Verification.VERIFIED,
                                       violations=report)  # fmt: skip
                    # An answer a few 1e-10 off its level's stationarity (DAQP's soft rows
                    # at this ρ) fails the check; another ρ's answer mostly passes it, at a
                    # hierarchy solve's cost instead of the exact cascade's (milliseconds).
                    if unverified is None:
                        unverified = Outcome(BackendStatus.OPTIMAL, x, hard_violation=hard)
                        self._check_failed = True
                elif unverified is None and (best is None or hard < best[0]):
                    best = (hard, z[:n].copy())
            left = deadline - time.perf_counter()
            if left <= 0.0:
                break
        if unverified is not None:  # no attempt verified: the repair decides from the first
            return unverified
        if best is not None and best[0] <= L2_HARD:
            return Outcome(BackendStatus.OPTIMAL, best[1], hard_violation=best[0])
        # No usable answer: an infeasible hard level is the likely reason; say so when it is.
        check = tally.add(self._daqp.solve(_hard_qp(el), time_limit_s=max(left, 1e-3)))
        if check.status == BackendStatus.INFEASIBLE:
            return Outcome(BackendStatus.INFEASIBLE, None, "HQP: the hard level is infeasible")
        if best is not None:
            msg = f"HQP: DAQP's answers violate the hard level by {best[0]:.1e}"
            return Outcome(BackendStatus.ERROR, None, msg)
        assert last is not None
        return failed(last, "HQP")

    def _judge(self, el: ElasticLP, z: np.ndarray) -> tuple[float, bool, tuple[float, ...] | None]:
        """At ``x = z[:n]``: the hard level's violation, whether the level check verifies
        x (only asked where x meets the hard level: ``hqp_check.kkt_holds``), and what the
        result reports at x (``SolveResult.violations``; None: the solver computes it). With
        the kernels one call gives the violations, the report and, where every level's
        gradient is under its floor (the control loop's usual step), the verdict; the rest is
        ``kkt_holds``'s (its compiled multipliers first: a limit or a target out of reach)."""
        n = el.n
        if kernels.compiled() is not None and z.flags.c_contiguous:
            args = self._point_args(el)
            if args is not None:
                hard, flat, reported = _hqp_kernels().hqp_answer(z, el.soft_norms, *args)
                if hard > HQP_HARD_RETRY:
                    return hard, False, None
                report = tuple(args[-4].tolist()) if reported else None
                if flat:
                    return hard, True, report
                return hard, hqp_check.kkt_holds(el, z[:n], judged_levels(el)), report
        x = z[:n]
        hard = el.hard_violation_at(x)
        return hard, hard <= HQP_HARD_RETRY and hqp_check.kkt_holds(el, x, judged_levels(el)), None

    def _point_args(self, el: ElasticLP) -> tuple[object, ...] | None:
        """``hqp_answer``'s arguments after x and the row norms (the plan's arrays, the same
        objects step after step: gathered again when the plan or its soft rows change), or
        None when the rows are not in the kernel's layout or no judged level has rows."""
        soft = el.soft_rows_shared()
        kept = self._point
        if kept is not None and kept[0] is el and kept[1] is soft:
            return kept[2]
        rows = level_rows(el)
        args = None
        if rows is not None and kernel_layout(soft):
            m, starts = rows
            hard_A, row_lb, row_ub = el.hard_rows_shared()
            l2 = el.regularization is Regularization.L2 and el.Q is not None
            Q = np.ascontiguousarray(el.Q, dtype=float) if l2 else _NO_Q
            out = np.zeros(el.p + (1 if l2 else 0))  # the report's buffer
            sizes = el.level_sizes
            level_of_row = np.repeat(np.arange(len(sizes)), sizes)  # (the plan's soft rows)
            args = (el.n, el.x_lb, el.x_ub, hard_A, row_lb, row_ub, soft.A, soft.lb, soft.ub,
                    starts, m, HQP_CHECK_FLOOR, level_of_row, out,
                    el.regularization is Regularization.L1, Q, ZERO_ROW_NORM)  # fmt: skip
        self._point = (el, soft, args)
        return args

    def _hierarchy(
        self, el: ElasticLP, damping: tuple[np.ndarray, np.ndarray] | None
    ) -> Hierarchy | None:
        """:func:`build_hierarchy`'s hierarchy, written into the kept layout of this plan while
        its structure holds (level sizes, which rows are short, damping); the general build
        where a level is empty or a row has no direction this step."""
        lay = self._layout
        # (a layout exists for this plan only where its levels all have rows: fixed per plan)
        if (lay is not None and lay.el is el and lay.damped == (damping is not None)
                and kernels.compiled() is not None):  # fmt: skip
            _hqp = _hqp_kernels()
            code = lay.fill_compiled(_hqp.hqp_scaled_fill, damping)
            if code == _hqp.FILLED:
                return lay.h
            if code == _hqp.GENERAL:
                return build_hierarchy(el, damping)
            # (RESHAPE, the short rows changed; None, another layout: numpy below)
        st = el.soft_rows_shared()
        sizes = el.level_sizes
        total = st.A.shape[0]
        if not total or 0 in sizes:
            return build_hierarchy(el, damping)
        norms = el.soft_norms
        if norms[norms.argmin()] < ZERO_ROW_NORM:  # left out of the hierarchy: the general build
            return build_hierarchy(el, damping)
        if lay is None or lay.el is not el or lay.sizes != sizes:
            lay = self._layout = HierarchyLayout(el, sizes)
        inv = (1.0 / np.maximum.reduceat(norms, lay.starts)).take(lay.level_of_row)
        rel = norms * inv
        short = rel < HQP_PAD
        if not lay.fits(short, damping is not None):
            lay.shape_for(short, damping is not None)
        return lay.fill(st, inv, rel, damping)

    def _damping_rows(self, el: ElasticLP) -> tuple[np.ndarray, np.ndarray]:
        """``√δ·Lᵀ`` (``LLᵀ = Q``) and its row norms, cached for equal Q (the plan's Q is its
        own copy, never written: it is held, not copied again)."""
        Q = el.Q
        cached = self._damp
        if cached is not None and cached[1].shape[0] == el.n:
            cq = cached[0]
            if (
                cq is Q
                or (Q is None and cq is None)
                or (Q is not None and cq is not None and np.array_equal(cq, Q))
            ):
                self._damp = (Q, cached[1], cached[2])  # the next call of this plan: `is`
                return cached[1], cached[2]
        factor = np.eye(el.n) if Q is None else sqrt_factor(Q)
        D = np.ascontiguousarray(np.sqrt(HQP_DAMPING) * factor)  # (the kernel's layout)
        self._damp = (Q, D, row_norms(D))
        return D, self._damp[2]

    # ------------------------------------------------------------- ProxSuite
    def _qp(self, k: int) -> ProxQP:
        return self._qps.setdefault(k, ProxQP())

    def _solve_cascade(self, el: ElasticLP, tally: Tally, deadline: float) -> Outcome:
        n = el.n
        fixed: list[Rows] = [el.hard_rows()]
        levels = [lv for lv in el.problem.levels if lv.rows.m > 0]
        x = None
        Q = el.Q if el.Q is not None else np.eye(n)
        damping = el.regularization.value != "none"
        for k, lv in enumerate(levels):
            A, lb, ub = lv.rows
            m = A.shape[0]
            F = Rows.stack(fixed, n)
            ncol = n + m
            H = np.zeros((ncol, ncol))
            H[n:, n:] = np.eye(m)
            if k == len(levels) - 1 and damping:  # Tikhonov step folded into the last level
                H[:n, :n] = HQP_DAMPING * Q
            rows_A = np.vstack([np.hstack([F.A, np.zeros((F.m, m))]), np.hstack([A, -np.eye(m)])])
            model = LinearModel(
                np.zeros(ncol), rows_A, np.concatenate([F.lb, lb]), np.concatenate([F.ub, ub]),
                np.concatenate([el.x_lb, np.full(m, -np.inf)]),
                np.concatenate([el.x_ub, np.full(m, np.inf)]), H,
            )  # fmt: skip
            sol = self._timed(k, model, tally, deadline)
            if sol.status == BackendStatus.INFEASIBLE and k > 0:
                # Fixed residuals consistent only to ProxSuite's accuracy: open them to
                # slabs of ±HQP_FIX_TOL and try once more.
                nf = fixed[0].m
                model.row_lb[nf : F.m] -= HQP_FIX_TOL
                model.row_ub[nf : F.m] += HQP_FIX_TOL
                sol = self._timed(k, model, tally, deadline)
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, f"HQP level {lv.name!r}")
            x, v = sol.z[:n], sol.z[n:]  # type: ignore[index]
            fixed.append(_fix(A, lb, ub, v))
        if x is None:  # no relaxable level: the min-norm point of the hard level
            F = Rows.stack(fixed, n)
            model = LinearModel(np.zeros(n), F.A, F.lb, F.ub, el.x_lb, el.x_ub, Q)
            sol = self._timed(len(levels), model, tally, deadline)
            if sol.status != BackendStatus.OPTIMAL:
                return failed(sol, "HQP regularisation")
            x = sol.z
        return Outcome(BackendStatus.OPTIMAL, np.asarray(x, dtype=float).copy())

    def _timed(self, k: int, model: LinearModel, tally: Tally, deadline: float) -> BackendSolution:
        left = deadline - time.perf_counter()
        if left <= 0.0:
            return BackendSolution(BackendStatus.TIME_LIMIT, None, float("nan"), 0, 0.0,
                                   "time budget used up")  # fmt: skip
        return tally.add(self._qp(k).solve(model, time_limit_s=left))


_NO_Q = np.zeros((0, 0))  # hqp_answer's Q without ℓ2: no ½xᵀQx entry
_kernel_module: list[ModuleType] = []


def _hqp_kernels() -> ModuleType:
    """hqp's kernels (:mod:`taskstack.hlp.kernels._hqp`), imported once the kernels are on
    (the import statement itself costs a microsecond per call)."""
    if not _kernel_module:
        from taskstack.hlp.kernels import _hqp

        _kernel_module.append(_hqp)
    return _kernel_module[0]


def _checked(el: ElasticLP, out: Outcome, deadline: float, *, check: bool = True) -> Outcome:
    """``out`` through the level check (:func:`check_or_repair`; ``check`` False: it failed on
    ``out.x`` already); a failed answer repaired from scratch while time is left (an
    infeasible hard level fails the cascade too)."""
    if out.status == BackendStatus.OPTIMAL:
        return check_or_repair(el, out, check=check, deadline=deadline)
    if time.perf_counter() < deadline:
        return check_or_repair(el, out, from_scratch=True, deadline=deadline)
    return out


def _hard_qp(el: ElasticLP) -> LinearModel:
    """``min ½ xᵀQx`` over the hard level (Q the identity without ℓ2)."""
    n = el.n
    A, lb, ub = el.hard_rows()
    Q = el.Q if el.Q is not None else np.eye(n)
    return LinearModel(np.zeros(n), A, lb, ub, el.x_lb.copy(), el.x_ub.copy(), Q)


def _fix(A: np.ndarray, lb: np.ndarray, ub: np.ndarray, v: np.ndarray) -> Rows:
    """Rows of a solved level with their least-squares residual ``v*`` kept.

    A row that was met (``|v*|`` within ``HQP_FIX_TOL``) keeps its own bounds; a violated
    row becomes the equality ``a·x = bound + v*`` on the side it violated (an equality
    row: ``b + v*``). Equalities, not thin slabs ``[b + v* − tol, b + v* + tol]``:
    ProxSuite's proximal iterations crawl on such slabs (MAX_ITER on the dual arm).
    """
    met = np.abs(v) <= HQP_FIX_TOL
    target = np.where(v > 0, ub + v, lb + v)  # v > 0: above ub; v < 0: below lb
    return Rows(A, np.where(met, lb, target), np.where(met, ub, target))
