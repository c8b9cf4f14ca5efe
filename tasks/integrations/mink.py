"""Strict priorities for `mink <https://github.com/kevinzakka/mink>`_ tasks.

``mink.solve_ik(configuration, tasks, dt, solver)`` minimises one weighted sum of the tasks'
squared errors, so a task's priority is only its cost weight. :func:`solve_ik_levels` takes the
same mink ``Task`` and ``Limit`` objects arranged in levels (highest priority first) and returns
the strictly hierarchical answer, a velocity in tangent space like ``mink.solve_ik``'s:

.. code-block:: python

    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, vmax)]
    v = solve_ik_levels(configuration, [[vertical], [tool], [posture]], dt, limits=limits)
    configuration.integrate_inplace(v, dt)

Decision variable, rows, units and refused tasks: :class:`StrictIK`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

try:
    import mink
    from mink.exceptions import NoSolutionFound
except ImportError as err:  # pragma: no cover - exercised without the extra only
    raise ImportError(
        "taskstack.integrations.mink needs mink: pip install 'taskstack[mink]'"
    ) from err

from taskstack import Method, Regularization, Solver
from taskstack.hlp import kernels
from taskstack.integrations._levels import (
    IKSolution,
    LevelStack,
    StackCache,
    TaskTerm,
    Weighting,
    cost_vector,
)

if TYPE_CHECKING:
    from taskstack.integrations._mink_rows import FastRows

__all__ = ["IKSolution", "StrictIK", "build_ik_levels", "solve_ik_levels"]


def _fast_rows(stack: LevelStack, configuration: Any) -> FastRows | None:
    """The compiled rows of the stack's covered tasks and limits, or None (none covered)."""
    from taskstack.integrations._mink_rows import FastRows

    fast = FastRows(stack, configuration)
    return fast if fast.covered else None


# mink tasks whose compute_qp_residual (diag(c)·J, −diag(c)·α·e) shares the frame transform
# between error and Jacobian and is faster than calling both (measured: AxisAlignTask 19 vs
# 29 µs, LookAtTask 28 vs 49 µs; FrameTask and the others are faster through error and
# Jacobian). Exact types only: a subclass may redefine compute_error / compute_jacobian.
_FUSED: tuple[type, ...] = tuple(
    getattr(mink, name)
    for name in ("AxisAlignTask", "LookAtTask")
    if hasattr(mink, name) and hasattr(getattr(mink, name), "compute_qp_residual")
)


class StrictIK(LevelStack):
    r"""A strict hierarchy of mink tasks with one kept, hot-started :class:`taskstack.Solver`.

    Decision variable, rows and units (details in :mod:`taskstack.integrations._levels`): the
    displacement :math:`\Delta q = v\,\mathrm{d}t` in the tangent space, as in mink. A task ``t`` of
    level ``k`` gives the rows :math:`J_t \Delta q = -\alpha_t e_t` with ``J =
    task.compute_jacobian``, ``e = task.compute_error``, ``α = task.gain`` — mink's own Jacobian and
    error, so frame tasks keep mink's body-twist conventions — minus the rows whose ``task.cost`` is
    zero (cost masks). Each limit's ``compute_qp_inequalities(configuration, dt)`` (:math:`G \Delta
    q \le h`) and each ``constraints`` task (:math:`J \Delta q = -\alpha e`) are hard rows. Level
    violations are ℓ1 in the units of the task errors: m (``FrameTask`` position rows), rad
    (``FrameTask`` orientation, ``PostureTask``), 1 (``AxisAlignTask``); with ``weighting="cost"``
    times the rows' costs. Two exact ``FrameTask`` s on one frame with one target (a pose split into
    levels, e.g. position above orientation) share one error and Jacobian per call. ``lm_damping``
    and ``solve_ik``'s ``damping`` are not used: the solver's regularisation (``l1``:
    :math:`\|\Delta q\|_1`, default) decides among equal optima.

    Tasks that are not :class:`mink.Task` (e.g. ``KineticEnergyRegularizationTask``, only a
    quadratic objective) have no rows and are refused.

    From the second call on one configuration (with the solver's compiled kernels on, the
    default), the rows of the exact types ``FrameTask``, ``PostureTask``, ``ConfigurationLimit``,
    ``VelocityLimit`` and ``CollisionAvoidanceLimit`` (hinge and slide joints) and the limit check
    are computed in one compiled call from the same MuJoCo data, the same maths
    (:mod:`taskstack.integrations._mink_rows`); every other task and limit goes through mink's
    calls. The model and the limits' constants are read once: keep one per task stack in a
    control loop (targets, gains and costs may change between calls; the tasks, levels and limits
    should not).

    Args:
        levels: lists of mink ``Task`` objects, highest priority first.
        limits: mink ``Limit`` objects (hard). ``None``: ``[ConfigurationLimit(model)]``, as
            ``mink.solve_ik``; ``[]``: none.
        constraints: mink tasks held exactly (``solve_ik``'s ``constraints``).
        method: :class:`taskstack.Solver` method (default ``wlp-adaptive``).
        regularization: ``l1`` (default), ``l2`` or ``none``.
        gamma: the solver's γ (None: its default).
        names: a name per level (default ``level 1``, ``level 2``, ...).
        weighting: ``mask`` (default) or ``cost`` (see the module docstring).
        solver: an existing :class:`taskstack.Solver` to use and keep.

    Example:

    .. code-block:: python

        ik = StrictIK([[left_tool], [right_tool], [posture]], limits=limits)
        for _ in range(steps):
            sol = ik.solve(configuration, dt)
            configuration.integrate_inplace(sol.v, dt)
    """

    # (the configuration's MjData, its FastRows: False until the second call — a one-shot
    # solve loads no numba —, None when none of the tasks and limits is covered)
    _fast: tuple[Any, FastRows | bool | None] | None = None
    _rows: FastRows | None = None  # the fast rows of this solve (set by its limit check)
    _safety_break: bool = False

    def _rows_for(self, configuration: Any) -> FastRows | None:
        """The compiled rows for ``configuration`` (None: mink's path), from the second call
        on one ``MjData``, with the solver's kernels on."""
        data = configuration.data
        fast = self._fast
        if fast is None or fast[0] is not data:
            self._fast = (data, False)
            return None
        if not kernels.enabled():
            return None
        rows = fast[1]
        if rows is False:
            rows = _fast_rows(self, configuration)
            self._fast = (data, rows)
        return rows or None  # type: ignore[return-value]

    def _check_limits(self, configuration: Any, safety_break: bool) -> None:
        # solve checks the limits, then fills the rows: the fast rows check in their kernel
        self._rows = self._rows_for(configuration)
        if self._rows is None:
            configuration.check_limits(safety_break=safety_break)
        self._safety_break = safety_break

    def _fill(self, configuration: Any, dt: float) -> Any:
        rows, self._rows = self._rows, None
        if rows is None:
            return super()._fill(configuration, dt)
        return rows.fill(configuration, dt, self._safety_break)

    def _check_task(self, task: Any, where: str) -> None:
        if not isinstance(task, mink.Task):
            raise TypeError(
                f"{where}: {type(task).__name__} is not a mink.Task (no error and Jacobian: "
                "a quadratic-only objective cannot be a level of a strict hierarchy)"
            )

    def _task_term(self, task: Any, configuration: Any) -> TaskTerm:
        if type(task) in _FUSED:
            wJ, we, _ = task.compute_qp_residual(configuration)
            return TaskTerm(wJ, we, cost_vector(task.cost, we.shape[0]), weighted=True)
        e, J = self._error_and_jacobian(task, configuration)
        return TaskTerm(J, -task.gain * e, cost_vector(task.cost, e.shape[0]))

    def _share_key(self, task: Any) -> tuple[Any, ...] | None:
        target = task.transform_target_to_world if type(task) is mink.FrameTask else None
        if target is None:
            return None
        return (task.frame_name, task.frame_type, target.wxyz_xyz.tobytes())

    def _constraint_rows(self, task: Any, configuration: Any) -> tuple[np.ndarray, np.ndarray]:
        J = task.compute_jacobian(configuration)
        return J, -task.gain * task.compute_error(configuration)

    def _limit_rows(
        self, limit: Any, configuration: Any, dt: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        if type(limit) is mink.VelocityLimit:
            # Its rows depend on dt and its limits only (not on the configuration): mink's,
            # kept while those hold (the arrays are read, never written).
            P, limits = limit.projection_matrix, limit.limit.tobytes()
            hit = self._kept_rows.get(id(limit))
            if hit is not None:
                (P0, dt0, limits0), rows = hit
                if P0 is P and dt0 == dt and limits0 == limits:
                    return rows
            rows = self._mink_rows(limit, configuration, dt)
            if rows is not None:
                self._kept_rows[id(limit)] = ((P, dt, limits), rows)
            return rows
        return self._mink_rows(limit, configuration, dt)

    @staticmethod
    def _mink_rows(
        limit: Any, configuration: Any, dt: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The limit's own ``compute_qp_inequalities`` as ``(G, h)``, or None if inactive."""
        c = limit.compute_qp_inequalities(configuration, dt)
        if c.inactive:
            return None
        G, h = c.G, c.h
        return (G, h) if G.ndim == 2 and h.ndim == 1 else (np.atleast_2d(G), np.atleast_1d(h))

    def _default_limits(self, configuration: Any) -> tuple[Any, ...]:
        return (mink.ConfigurationLimit(configuration.model),)

    def _nv(self, configuration: Any) -> int:
        return int(configuration.model.nv)


def build_ik_levels(
    configuration: mink.Configuration,
    levels: Sequence[Sequence[mink.Task]],
    dt: float,
    *,
    limits: Sequence[mink.Limit] | None = None,
    constraints: Sequence[mink.Task] | None = None,
    names: Sequence[str] | None = None,
    weighting: Weighting = "mask",
) -> Any:
    r"""The :class:`taskstack.HierarchicalProblem` over :math:`\Delta q` (mink's ``build_ik``).

    Args:
        configuration: robot configuration.
        levels: lists of mink tasks, highest priority first.
        dt: integration timestep [s].
        limits: mink limits (hard); None: ``[ConfigurationLimit(model)]``.
        constraints: mink tasks held exactly.
        names: a name per level.
        weighting: ``mask`` or ``cost``.

    Returns:
        The problem: ``n = model.nv``, one level per list of tasks, hard limit rows.
    """
    stack = StrictIK(
        levels, limits=limits, constraints=constraints, names=names, weighting=weighting
    )
    return stack.build(configuration, dt)


_STACKS = StackCache()


def solve_ik_levels(
    configuration: mink.Configuration,
    levels: Sequence[Sequence[mink.Task]],
    dt: float,
    *,
    limits: Sequence[mink.Limit] | None = None,
    constraints: Sequence[mink.Task] | None = None,
    method: Method | str = Method.WLP_ADAPTIVE,
    regularization: Regularization | str = Regularization.L1,
    gamma: float | None = None,
    solver: Solver | None = None,
    weighting: Weighting = "mask",
    safety_break: bool = False,
) -> np.ndarray:
    r"""Strictly prioritised differential IK: ``mink.solve_ik`` with levels instead of weights.

    The answer :math:`v = \Delta q / \mathrm{d}t` is lexicographically optimal: level 1's ℓ1
    violation is the least the limits allow, level 2's the least among those, and so on (then
    the regularisation). Calls with the same task and limit objects share one kept
    :class:`StrictIK` (and so one hot-started solver; the 16 most recent stacks are kept).

    Args:
        configuration: robot configuration.
        levels: lists of mink tasks, highest priority first.
        dt: integration timestep [s].
        limits: mink limits (hard). None: ``[ConfigurationLimit(model)]`` (as ``solve_ik``).
        constraints: mink tasks held exactly.
        method: :class:`taskstack.Solver` method.
        regularization: ``l1`` (:math:`\|\Delta q\|_1`), ``l2`` or ``none``.
        gamma: the solver's γ.
        solver: a :class:`taskstack.Solver` to use (and keep) instead of the cached one.
        weighting: ``mask`` (cost masks only) or ``cost`` (rows scaled by cost in a level).
        safety_break: raise if the configuration is outside its limits (as ``solve_ik``).

    Returns:
        Velocity :math:`v` in tangent space.

    Raises:
        NoSolutionFound: the hierarchy has no solution (e.g. contradictory limits).
        NotWithinConfigurationLimits: outside the limits with ``safety_break``.
    """
    stack = _STACKS.get(
        levels,
        (limits, constraints),
        (str(method), str(regularization), gamma, weighting, solver),
        lambda: StrictIK(
            levels,
            limits=limits,
            constraints=constraints,
            method=method,
            regularization=regularization,
            gamma=gamma,
            weighting=weighting,
            solver=solver,
        ),
    )
    sol = stack.solve(configuration, dt, safety_break=safety_break)
    if sol.v is None:
        raise NoSolutionFound(f"taskstack {stack.solver.method.value} ({sol.status.value})")
    return sol.v
