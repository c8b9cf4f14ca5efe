r"""Strict priorities for `pink <https://github.com/stephane-caron/pink>`_ tasks.

pink's tasks and limits have the shape of mink's (pink came first): ``compute_error``,
``compute_jacobian``, ``gain`` and ``cost`` (None, a scalar or a vector) per task, and
``compute_qp_inequalities(configuration, dt) -> (G, h) | None`` per limit, over the same
displacement :math:`\Delta q = v\,\mathrm{d}t`. So the whole adapter is the one of
:mod:`taskstack.integrations.mink` (rows, units, cost masks: :mod:`taskstack.integrations._levels`)
with pink's readers: ``v = solve_ik_levels(configuration, [[tool], [posture]], dt)``.

``limits=None`` takes pink's default (the model's configuration and velocity limits, and its
floating-base velocity limit when set), as ``pink.solve_ik``. ``barriers`` contribute their
inequalities :math:`G \Delta q \le h` as hard rows; their QP objective term (the safe-displacement
regularisation) has no rows and is not used, nor are ``lm_damping`` and ``damping``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    import pink
    from pink.exceptions import PinkError
except ImportError as err:  # pragma: no cover - exercised without the extra only
    raise ImportError(
        "taskstack.integrations.pink needs pink: pip install 'taskstack[pink]'"
    ) from err

from taskstack import Method, Regularization, Solver
from taskstack.integrations._levels import (
    IKSolution,
    LevelStack,
    StackCache,
    TaskTerm,
    Weighting,
    cost_vector,
)

__all__ = ["IKSolution", "NoSolutionFound", "StrictIK", "build_ik_levels", "solve_ik_levels"]


class NoSolutionFound(PinkError):
    """The strict hierarchy has no solution (pink's own exception wants a qpsolvers problem)."""


class StrictIK(LevelStack):
    r"""A strict hierarchy of pink tasks with one kept, hot-started :class:`taskstack.Solver`.

    Args:
        levels: lists of pink ``Task`` objects, highest priority first.
        limits: pink ``Limit`` objects (hard). None: pink's default limits of the model.
        barriers: pink ``Barrier`` objects; their inequalities are hard rows.
        **kwargs: ``constraints`` (pink tasks held exactly), ``method``, ``regularization``,
            ``gamma``, ``names``, ``weighting``, ``solver``: as in
            :class:`taskstack.integrations.mink.StrictIK`.
    """

    def __init__(
        self,
        levels: Sequence[Sequence[Any]],
        *,
        limits: Sequence[Any] | None = None,
        barriers: Sequence[Any] | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(levels, limits=limits, **kwargs)
        self.barriers: tuple[Any, ...] = tuple(barriers or ())

    def active_limits(self, configuration: Any) -> tuple[Any, ...]:
        return (*super().active_limits(configuration), *self.barriers)

    def _check_task(self, task: Any, where: str) -> None:
        if not isinstance(task, pink.tasks.Task):
            raise TypeError(f"{where}: {type(task).__name__} is not a pink Task")

    def _task_term(self, task: Any, configuration: Any) -> TaskTerm:
        e, J = self._error_and_jacobian(task, configuration)
        e, J = np.atleast_1d(e), np.atleast_2d(J)
        return TaskTerm(J, -task.gain * e, cost_vector(task.cost, e.shape[0]))

    def _share_key(self, task: Any) -> tuple[Any, ...] | None:
        exact = type(task) is pink.tasks.FrameTask
        target = task.transform_target_to_world if exact else None
        if target is None:
            return None
        return (task.frame, target.homogeneous.tobytes())

    def _constraint_rows(self, task: Any, configuration: Any) -> tuple[np.ndarray, np.ndarray]:
        e = np.atleast_1d(task.compute_error(configuration))
        return np.atleast_2d(task.compute_jacobian(configuration)), -task.gain * e

    def _limit_rows(
        self, limit: Any, configuration: Any, dt: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        rows = limit.compute_qp_inequalities(configuration, dt)
        if rows is None:
            return None
        G, h = rows
        return np.atleast_2d(G), np.atleast_1d(h)

    def _default_limits(self, configuration: Any) -> tuple[Any, ...]:
        model = configuration.model
        found = (
            getattr(model, "configuration_limit", None),
            getattr(model, "velocity_limit", None),
            getattr(model, "floating_base_velocity_limit", None),
        )
        return tuple(limit for limit in found if limit is not None)

    def _nv(self, configuration: Any) -> int:
        return int(configuration.model.nv)

    def _check_limits(self, configuration: Any, safety_break: bool) -> None:
        configuration.check_limits(safety_break=safety_break)


def build_ik_levels(
    configuration: pink.Configuration,
    levels: Sequence[Sequence[Any]],
    dt: float,
    *,
    limits: Sequence[Any] | None = None,
    barriers: Sequence[Any] | None = None,
    constraints: Sequence[Any] | None = None,
    names: Sequence[str] | None = None,
    weighting: Weighting = "mask",
) -> Any:
    r"""The :class:`taskstack.HierarchicalProblem` over :math:`\Delta q` (pink's ``build_ik``)."""
    stack = StrictIK(
        levels,
        limits=limits,
        barriers=barriers,
        constraints=constraints,
        names=names,
        weighting=weighting,
    )
    return stack.build(configuration, dt)


_STACKS = StackCache()


def solve_ik_levels(
    configuration: pink.Configuration,
    levels: Sequence[Sequence[Any]],
    dt: float,
    *,
    limits: Sequence[Any] | None = None,
    barriers: Sequence[Any] | None = None,
    constraints: Sequence[Any] | None = None,
    method: Method | str = Method.WLP_ADAPTIVE,
    regularization: Regularization | str = Regularization.L1,
    gamma: float | None = None,
    solver: Solver | None = None,
    weighting: Weighting = "mask",
    safety_break: bool = True,
) -> np.ndarray:
    r"""Strictly prioritised differential IK: ``pink.solve_ik`` with levels instead of weights.

    Args and behaviour as :func:`taskstack.integrations.mink.solve_ik_levels` (``safety_break``
    defaults to True, as in pink); ``barriers`` are hard rows.

    Returns:
        Velocity :math:`v = \Delta q / \mathrm{d}t` in tangent space.

    Raises:
        NoSolutionFound: the hierarchy has no solution.
    """
    stack = _STACKS.get(
        levels,
        (limits, barriers, constraints),
        (str(method), str(regularization), gamma, weighting, solver),
        lambda: StrictIK(
            levels,
            limits=limits,
            barriers=barriers,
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
        raise NoSolutionFound(
            f"taskstack {stack.solver.method.value}: {sol.status.value} {sol.result.message}"
        )
    return sol.v
