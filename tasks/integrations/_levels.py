"""The part of the mink and pink adapters that does not depend on either library.

The rows, the level violations and their weighting: :class:`LevelStack`.
"""

from __future__ import annotations

import abc
import itertools
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from typing import Any, Literal, NamedTuple

import numpy as np
from taskstack import (
    HierarchicalProblem,
    Level,
    Method,
    Regularization,
    Rows,
    Solver,
    SolveResult,
    Status,
)

Weighting = Literal["mask", "cost"]


class TaskTerm(NamedTuple):
    """One task's contribution at a configuration, as the adapter reads it.

    ``weighted`` says that ``jacobian`` and ``target`` already carry the cost
    (``diag(c) J`` and ``-diag(c) α e``, the form of mink's ``compute_qp_residual``).
    """

    jacobian: np.ndarray  # (k, nv): J, or diag(c) J when weighted
    target: np.ndarray  # (k,): −α e, or −diag(c) α e when weighted
    cost: np.ndarray  # (k,): c ≥ 0; rows with c = 0 are dropped
    weighted: bool = False


class IKSolution(NamedTuple):
    r"""What :meth:`LevelStack.solve` returns.

    Attributes:
        v: velocity in tangent space [rad/s, m/s], :math:`\Delta q / \mathrm{d}t` as
            ``mink.solve_ik`` returns it; None unless ``status`` is optimal.
        dq: the displacement :math:`\Delta q` over ``dt`` [rad, m]; None unless optimal.
        status: the solve's :class:`taskstack.Status`.
        level_names: one name per level of tasks.
        violations: ℓ1 violation of each level of tasks at ``dq`` (see the module docstring
            for the units); NaN unless optimal.
        result: the :class:`taskstack.SolveResult` of the hierarchical solve (its ``x`` is ``dq``;
            with regularisation its last violation is the regularisation term).
    """

    v: np.ndarray | None
    dq: np.ndarray | None
    status: Status
    level_names: tuple[str, ...]
    violations: tuple[float, ...]
    result: SolveResult

    @property
    def ok(self) -> bool:
        return self.status == Status.OPTIMAL


class LevelStack(abc.ABC):
    r"""Levels of another library's tasks, its limits, and one kept :class:`taskstack.Solver`.

    mink and pink define a kinematic task the same way: an error :math:`e(q) \in \mathbb{R}^k`, its
    Jacobian :math:`J(q) \in \mathbb{R}^{k \times n_v}` in the tangent space
    (:math:`e(q \oplus \Delta q) \approx e(q) + J \Delta q`), a gain :math:`\alpha \in [0, 1]` and a
    cost vector :math:`c \in \mathbb{R}^k_{\ge 0}`. Their weighted QP minimises

    .. math::

        \sum_t \tfrac12 \| \mathrm{diag}(c_t) (J_t \Delta q + \alpha_t e_t) \|^2
        \quad \text{s.t.} \quad G \Delta q \le h

    over the displacement :math:`\Delta q = v\,\mathrm{d}t` and returns
    :math:`v = \Delta q / \mathrm{d}t`. A limit gives rows :math:`G(q) \Delta q \le h(q)`.

    Here the decision variable is the same :math:`\Delta q` (tangent space, one displacement over
    ``dt``). Level :math:`k` (a list of tasks, highest priority first) becomes the rows

    .. math::

        J_{t,i} \Delta q = -\alpha_t e_{t,i} \qquad \text{for every task } t
        \text{ of the level and every row } i \text{ with } c_{t,i} > 0

    (rows of zero cost — cost masks — are dropped), each limit's :math:`G \Delta q \le h` and each
    equality constraint's :math:`J \Delta q = -\alpha e` are hard rows, and
    :class:`taskstack.Solver` finds the lexicographic optimum of the levels' ℓ1 violations

    .. math::

        v_k(\Delta q) = \sum_{t \in k} \sum_{i:\,c_{t,i} > 0} w_{t,i}\,
        | J_{t,i} \Delta q + \alpha_t e_{t,i} |

    with :math:`w = 1` (``weighting="mask"``, the default: :math:`v_k` is in the units of the task
    errors — m for a frame position, rad for a frame orientation or a posture) or
    :math:`w = c` (``weighting="cost"``: inside a level rows are traded by their cost, as in the
    weighted QP, and :math:`v_k` is in mink's/pink's [cost] units). Between levels the costs play
    no part: no violation of a level can be reduced without increasing a higher level's. The
    regularisation of the solver (``l1``: :math:`\|\Delta q\|_1`, ``l2``: :math:`\tfrac12\|\Delta
    q\|^2`, both in tangent units) chooses among the remaining optima; it replaces the weighted QP's
    Levenberg–Marquardt ``damping`` and each task's ``lm_damping``, which are not used.

    Subclasses read that library's objects (:meth:`_task_term`, :meth:`_limit_rows`, ...).
    Keep one instance per task stack in a control loop: its solver is hot-started from the last
    call (basis, γ, compiled plan), which needs the same tasks in the same levels.

    Args:
        levels: lists of tasks, highest priority first; each list is one level.
        limits: limits whose rows :math:`G \Delta q \le h` are hard. ``None``: the library's
            own default (see the subclass).
        constraints: tasks held exactly, :math:`J \Delta q = -\alpha e` (all rows, as the
            ``constraints`` of ``solve_ik``).
        method: the :class:`taskstack.Solver` method (``wlp-adaptive``, as the control loop).
        regularization: ``none``, ``l1`` (:math:`\|\Delta q\|_1` last) or ``l2``.
        gamma: the solver's γ (None: its default).
        names: one name per level (default ``"level 1"``, ...); adaptive WLP keeps γ by name.
        weighting: ``"mask"`` (a task's cost only drops its zero-cost rows) or ``"cost"``
            (rows scaled by their cost inside a level).
        solver: a :class:`taskstack.Solver` to use (and keep); overrides method, regularization
            and gamma.
    """

    def __init__(
        self,
        levels: Sequence[Sequence[Any]],
        *,
        limits: Sequence[Any] | None = None,
        constraints: Sequence[Any] | None = None,
        method: Method | str = Method.WLP_ADAPTIVE,
        regularization: Regularization | str = Regularization.L1,
        gamma: float | None = None,
        names: Sequence[str] | None = None,
        weighting: Weighting = "mask",
        solver: Solver | None = None,
    ) -> None:
        self.levels: tuple[tuple[Any, ...], ...] = tuple(tuple(lv) for lv in levels)
        if not self.levels:
            raise ValueError("levels: at least one level of tasks is needed")
        for k, lv in enumerate(self.levels):
            if not lv:
                raise ValueError(f"levels[{k}]: a level needs at least one task")
            for j, task in enumerate(lv):
                self._check_task(task, f"levels[{k}][{j}]")
        self.constraints: tuple[Any, ...] = tuple(constraints or ())
        for j, task in enumerate(self.constraints):
            self._check_task(task, f"constraints[{j}]")
        self.limits: tuple[Any, ...] | None = None if limits is None else tuple(limits)
        if names is None:
            names = [f"level {k + 1}" for k in range(len(self.levels))]
        self.level_names: tuple[str, ...] = tuple(names)
        if len(self.level_names) != len(self.levels):
            raise ValueError(f"names: {len(self.level_names)} names for {len(self.levels)} levels")
        if len(set(self.level_names)) != len(self.level_names):
            raise ValueError(f"names: not unique: {list(self.level_names)}")
        if weighting not in ("mask", "cost"):
            raise ValueError(f"weighting: {weighting!r}, expected 'mask' or 'cost'")
        self.weighting: Weighting = weighting
        self.solver = (
            solver
            if solver is not None
            else Solver(method, regularization=regularization, gamma=gamma)
        )
        self._default: tuple[int, tuple[Any, ...]] | None = None
        self._plans: dict[int, _Plan] = {}  # id(task) → its row plan (the stack holds the task)
        self._frame: _Frame | None = None  # solve's kept buffers, for the last block sizes
        self._terms: dict[Hashable, tuple[Any, Any]] = {}  # this call's, by _share_key
        self._tasks: tuple[Any, ...] = tuple(t for lv in self.levels for t in lv)  # flat
        # id(limit) → (what its rows depend on, the rows) for limits a subclass keeps
        self._kept_rows: dict[int, tuple[tuple[Any, ...], tuple[np.ndarray, np.ndarray]]] = {}

    # --------------------------------------------------------- what a subclass reads
    @abc.abstractmethod
    def _check_task(self, task: Any, where: str) -> None:
        """Raise TypeError unless ``task`` has an error, a Jacobian, a gain and a cost."""

    @abc.abstractmethod
    def _task_term(self, task: Any, configuration: Any) -> TaskTerm:
        """The task's Jacobian, target −αe and cost at ``configuration``."""

    def _share_key(self, task: Any) -> Hashable | None:
        """A key equal for tasks whose error and Jacobian are equal at every configuration (a
        frame task's frame and target), or None: :meth:`_error_and_jacobian` computes them
        once per call for each key."""
        return None

    @abc.abstractmethod
    def _constraint_rows(self, task: Any, configuration: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(J, −αe)`` of an equality constraint (every row)."""

    @abc.abstractmethod
    def _limit_rows(
        self, limit: Any, configuration: Any, dt: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(G, h)`` of the limit at ``configuration``, or None when it is inactive."""

    @abc.abstractmethod
    def _default_limits(self, configuration: Any) -> tuple[Any, ...]:
        """The library's limits when ``limits`` is None (built once per model)."""

    @abc.abstractmethod
    def _nv(self, configuration: Any) -> int:
        """Dimension of the tangent space."""

    @abc.abstractmethod
    def _check_limits(self, configuration: Any, safety_break: bool) -> None:
        """The library's own check that the configuration is within its limits."""

    # --------------------------------------------------------------------- the stack
    def active_limits(self, configuration: Any) -> tuple[Any, ...]:
        """The limits in use: the given ones, or the library's default for this model."""
        if self.limits is not None:
            return self.limits
        key = id(configuration.model)
        if self._default is None or self._default[0] != key:
            self._default = (key, self._default_limits(configuration))
        return self._default[1]

    def level_rows(self, configuration: Any) -> list[Rows]:
        """The rows of every level at ``configuration`` (equalities, in task units)."""
        soft = self._soft_blocks(configuration)
        frame = _Frame(self, _sizes(soft, []), 0, self._nv(configuration))
        frame.write(soft, [], [])
        return [lv.rows for lv in frame.problem.levels]

    def hard_rows(self, configuration: Any, dt: float) -> Rows:
        """Equality constraints and limit rows :math:`G \\Delta q \\le h` at ``configuration``
        (:meth:`build`'s hard level)."""
        return self.build(configuration, dt).hard

    def _hard_blocks(self, configuration: Any, dt: float) -> tuple[list[_Block], list[_Block]]:
        """``[(J, b)]`` of the equality constraints and ``[(G, h)]`` of the active limits."""
        eq = [self._constraint_rows(task, configuration) for task in self.constraints]
        ineq = []
        for limit in self.active_limits(configuration):
            rows = self._limit_rows(limit, configuration, dt)
            if rows is not None:
                ineq.append(rows)
        return eq, ineq

    def build(self, configuration: Any, dt: float) -> HierarchicalProblem:
        """The hierarchical problem over :math:`\\Delta q` at ``configuration``.

        Args:
            configuration: the library's configuration (kinematics up to date).
            dt: integration timestep [s] (limits use it; tasks do not).

        Returns:
            ``HierarchicalProblem(n = n_v)``: one level per level of tasks, hard rows from the
            constraints and limits, no box.
        """
        _check_dt(dt)
        soft = self._soft_blocks(configuration)
        eq, ineq = self._hard_blocks(configuration, dt)
        frame = _Frame(self, _sizes(soft, eq + ineq), len(eq), self._nv(configuration))
        frame.write(soft, eq, ineq)
        return frame.problem

    def solve(self, configuration: Any, dt: float, *, safety_break: bool = False) -> IKSolution:
        """Solve the stack at ``configuration``: the strict (lexicographic) answer.

        Args:
            configuration: the library's configuration (kinematics up to date).
            dt: integration timestep [s].
            safety_break: passed to the configuration's ``check_limits``.

        Returns:
            An :class:`IKSolution`; ``v`` is None unless the solve is optimal (e.g. the limits
            contradict each other: ``status`` is ``infeasible_hard``).
        """
        self._check_limits(configuration, safety_break)
        problem = self._fill(configuration, dt)
        res = self.solver.solve(problem)
        p = len(self.levels)
        if not res.ok or res.x is None:
            return IKSolution(
                None, None, res.status, self.level_names, tuple(float("nan") for _ in range(p)), res
            )
        dq = res.x
        return IKSolution(dq / dt, dq, res.status, self.level_names, res.violations[:p], res)

    def violations(self, configuration: Any, v: np.ndarray, dt: float) -> np.ndarray:
        """Each level's ℓ1 violation at the velocity ``v`` (any answer, e.g. ``solve_ik``'s).

        Args:
            configuration: the configuration ``v`` was computed at.
            v: velocity in tangent space; evaluated at :math:`\\Delta q = v\\,\\mathrm{d}t`.
            dt: integration timestep [s].

        Returns:
            One violation per level, in the units of :attr:`IKSolution.violations`.
        """
        problem = self.build(configuration, dt)
        return problem.violations(np.asarray(v, dtype=float) * dt)

    def hard_violation(self, configuration: Any, v: np.ndarray, dt: float) -> float:
        """Largest violation of a limit or constraint row at the velocity ``v``."""
        return self.build(configuration, dt).hard_violation(np.asarray(v, dtype=float) * dt)

    # ----------------------------------------------------------------------- rows
    def _soft_blocks(self, configuration: Any) -> list[_TaskRows]:
        """Every task's ``(J, −αe)`` with the rows to keep and their scale (the weighting's),
        level after level."""
        self._terms.clear()  # a new call: errors and Jacobians at this configuration
        plans, term = self._plans, self._task_term
        out: list[_TaskRows] = []
        for task in self._tasks:
            J, b, c, weighted = term(task, configuration)
            plan = plans.get(id(task))
            if plan is None or plan[1] != weighted or plan[0] != c.tobytes():
                plan = self._plan(task, c, weighted)
            m = plan[4]
            out.append((J, b, plan[2], plan[3], b.shape[0] if m is None else m))
        return out

    def _error_and_jacobian(self, task: Any, configuration: Any) -> tuple[Any, Any]:
        """``task.compute_error`` and ``task.compute_jacobian`` at ``configuration``, computed
        once per call for the tasks of one :meth:`_share_key` (a pose split into levels, e.g.
        position above orientation, is two tasks with one error and one Jacobian that differ
        only in their cost masks)."""
        key = self._share_key(task)
        terms = None if key is None else self._terms.get(key)
        if terms is None:
            terms = (task.compute_error(configuration), task.compute_jacobian(configuration))
            if key is not None:
                self._terms[key] = terms
        return terms

    def _fill(self, configuration: Any, dt: float) -> HierarchicalProblem:
        """:meth:`build` written into kept buffers: the same problem object every call while
        the blocks keep their sizes, so the solver refreshes its compiled LP in place (a limit
        turning inactive, or a cost mask changing, makes a new one)."""
        _check_dt(dt)
        soft = self._soft_blocks(configuration)
        eq, ineq = self._hard_blocks(configuration, dt)
        sizes = _sizes(soft, eq + ineq)
        frame = self._frame
        if frame is None or frame.sizes != sizes:
            frame = self._frame = _Frame(self, sizes, len(eq), self._nv(configuration))
        frame.write(soft, eq, ineq)
        return frame.problem

    def _plan(self, task: Any, c: np.ndarray, weighted: bool) -> _Plan:
        """Which rows of a task are kept and how they are scaled, cached while its cost holds."""
        key = c.tobytes()
        plan = self._plans.get(id(task))
        if plan is not None and plan[0] == key and plan[1] == weighted:
            return plan
        kept = c > 0.0
        rows = np.flatnonzero(kept)
        keep: np.ndarray | slice | None = None  # None: every row
        if rows.size < c.size:  # a mask: kept rows in one run (e.g. a frame's position) slice
            one_run = rows.size and rows[-1] - rows[0] + 1 == rows.size
            keep = slice(int(rows[0]), int(rows[-1]) + 1) if one_run else rows
        ck = c[kept]
        scale = None
        if weighted and self.weighting == "mask":  # diag(c)·J → J
            scale = 1.0 / ck
        elif not weighted and self.weighting == "cost":  # J → diag(c)·J
            scale = ck.copy()
        if scale is not None and np.all(scale == 1.0):
            scale = None
        m = None if keep is None else rows.size
        plan = self._plans[id(task)] = (key, weighted, keep, scale, m)
        return plan


# (cost bytes, weighted, the rows kept: all / a slice / indices, their scale, how many or None)
_Plan = tuple[bytes, bool, np.ndarray | slice | None, np.ndarray | None, int | None]
_Block = tuple[np.ndarray, np.ndarray]
# (J, −αe, the rows kept: None for all / a slice / indices, their scale or None, how many)
_TaskRows = tuple[np.ndarray, np.ndarray, np.ndarray | slice | None, np.ndarray | None, int]


def _sizes(soft: list[_TaskRows], hard: list[_Block]) -> tuple[int, ...]:
    """Rows per block (a frame's structure): each task's kept rows, then the hard blocks'."""
    return (*(t[4] for t in soft), *(J.shape[0] for J, _ in hard))


class _Frame:
    """The buffers of :meth:`LevelStack._fill` (kept) or :meth:`LevelStack.build` (fresh)
    for one set of block sizes, and the problem made of their views (the relaxable rows
    stacked, as a control loop's)."""

    def __init__(self, stack: LevelStack, sizes: tuple[int, ...], n_eq: int, nv: int) -> None:
        self.sizes = sizes  # rows per block: tasks (kept rows), constraints, limits
        n_soft = sum(len(lv) for lv in stack.levels)
        m = list(sizes)
        self._soft = _slices(m[:n_soft])
        self._hard = _slices(m[n_soft:])
        self._n_eq = n_eq
        ms, mh = sum(m[:n_soft]), sum(m[n_soft:])
        A, b = np.zeros((ms, nv)), np.zeros(ms)
        self._A, self._b = A, b
        self._Ah, self._lb_h, self._ub_h = np.zeros((mh, nv)), np.zeros(mh), np.zeros(mh)
        eq_end = self._hard[n_eq - 1].stop if n_eq else 0
        self._lb_h[eq_end:] = -np.inf  # limit rows G Δq ≤ h
        levels, start, t = [], 0, 0
        for name, lv in zip(stack.level_names, stack.levels, strict=True):
            stop = self._soft[t + len(lv) - 1].stop
            levels.append(Level(name, Rows(A[start:stop], b[start:stop], b[start:stop])))
            start, t = stop, t + len(lv)
        self.problem = HierarchicalProblem(
            n=nv, levels=tuple(levels), hard=Rows(self._Ah, self._lb_h, self._ub_h),
            stacked=Rows(A, b, b),
        )  # fmt: skip

    def write(self, soft: list[_TaskRows], eq: list[_Block], ineq: list[_Block]) -> None:
        """The blocks' rows into the buffers, each stacked in one pass (a cost-masked task's
        kept rows: a view when they are one run, as a frame's position or orientation)."""
        A, b = self._A, self._b
        np.concatenate([J if keep is None else J[keep] for J, _, keep, _, _ in soft],
                       axis=0, out=A)  # fmt: skip
        np.concatenate([r if keep is None else r[keep] for _, r, keep, _, _ in soft], out=b)
        for (_, _, _, scale, _), sl in zip(soft, self._soft, strict=True):
            if scale is not None:
                A[sl] *= scale[:, None]
                b[sl] *= scale
        if not self.sizes[len(soft) :]:
            return
        np.concatenate([J for J, _ in eq] + [G for G, _ in ineq], axis=0, out=self._Ah)
        np.concatenate([r for _, r in eq] + [h for _, h in ineq], out=self._ub_h)
        if eq:
            np.concatenate([r for _, r in eq], out=self._lb_h[: self._hard[self._n_eq - 1].stop])


def _check_dt(dt: float) -> None:
    if not dt > 0.0:
        raise ValueError(f"dt: {dt!r}, must be > 0")


def _slices(sizes: list[int]) -> list[slice]:
    ends = np.cumsum([0, *sizes]).tolist()
    return [slice(a, z) for a, z in itertools.pairwise(ends)]


class StackCache:
    """The stacks kept by ``solve_ik_levels``: one per set of task and limit objects.

    A call with the same objects (in the same levels) and settings gets the same stack, so its
    solver is hot-started; the ``size`` most recently used stacks are kept. A stack holds its
    objects, so their ids cannot be reused while it is cached.
    """

    def __init__(self, size: int = 16) -> None:
        self.size = size
        self._stacks: OrderedDict[tuple[Any, ...], LevelStack] = OrderedDict()

    def get(
        self,
        levels: Sequence[Sequence[Any]],
        groups: Sequence[Sequence[Any] | None],
        settings: tuple[Any, ...],
        make: Callable[[], LevelStack],
    ) -> LevelStack:
        """The kept stack of these levels, object groups (limits, ...) and settings."""
        key = (
            tuple(tuple(map(id, lv)) for lv in levels),
            tuple(None if g is None else tuple(map(id, g)) for g in groups),
            tuple(id(x) if isinstance(x, Solver) else x for x in settings),
        )
        stack = self._stacks.get(key)
        if stack is None:
            stack = self._stacks[key] = make()
            while len(self._stacks) > self.size:
                self._stacks.popitem(last=False)
        else:
            self._stacks.move_to_end(key)
        return stack

    def clear(self) -> None:
        self._stacks.clear()


def cost_vector(cost: Any, k: int) -> np.ndarray:
    """A task's cost as a length-``k`` vector (None: ones; a scalar: every row)."""
    if type(cost) is np.ndarray and cost.shape == (k,) and cost.dtype == np.float64:
        return cost  # (mink's and pink's own: read, never written)
    if cost is None:
        return np.ones(k)
    c = np.asarray(cost, dtype=float)
    if c.ndim == 0 or c.size == 1:
        return np.full(k, float(c.reshape(-1)[0]))
    if c.shape != (k,):
        raise ValueError(f"cost of shape {c.shape} for an error of dimension {k}")
    return c
