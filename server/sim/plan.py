"""A stack made ready for one simulated robot: compiled once, checked before it is installed.

:func:`compile_plan` turns a stack document into a :class:`Plan` (the compiled stack and what
a step derives from it: rate limits for the safe stop, clearance pairs, task frames, MuJoCo
substeps); :func:`check_plan` (with :func:`check_rows` and :func:`hard_conflict`) says whether
it can run from a state, fitted to its progress variables by :func:`fit_progress`.
Every refusal is a :class:`StackRefused` naming the document's field; an infeasible hard level
is told by task and joint (:func:`describe_conflict`, also what a failed step reports).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import ValidationError
from taskstack.hlp.diagnose import conflicting_set
from taskstack.hlp.methods.dt_plan import dt_refusal
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.rows import RowRef
from taskstack.hlp.settings import Method, SolverSettings
from taskstack.limits import MAX_MAGNITUDE, MAX_TS
from taskstack.stack import CompiledStack, InitialState, StackDocument, StackState, compile_stack
from taskstack.stack.conflict import ConflictMember, conflict_members
from taskstack.stack.edits import validation_errors

if TYPE_CHECKING:
    from taskstack.robot import Robot


class StackRefused(ValueError):
    """A stack a session cannot run; ``errors`` are ``(field, message)`` pairs of the
    document (``levels.0``, ``solver.ts``), ``conflict`` the tasks (and joints) whose hard
    rows and bounds contradict each other at the current state (an irreducible set), if that
    is why."""

    def __init__(self, errors: list[tuple[str, str]],
                 conflict: tuple[ConflictMember, ...] = ()) -> None:  # fmt: skip
        if conflict:  # told once per message, however many tasks share it
            told = "; ".join(dict.fromkeys(m.message for m in conflict))
            errors = [(f, INFEASIBLE_NOW + told) if f == "levels.0" else (f, m) for f, m in errors]
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.errors = errors
        self.conflict = conflict


INFEASIBLE_NOW = "the hard level is infeasible now: "


@dataclass(frozen=True, eq=False)
class Plan:
    """A compiled stack and what the session derives from it once (compared by identity:
    two compilations of one document are two plans, and arrays have no truth value)."""

    stack: CompiledStack
    rate_limit: np.ndarray  # [rad/s²] per velocity coordinate, for the safe stop
    pairs: tuple[tuple[str, int, int], ...]  # clearances: (label, frame a, frame b)
    frames: tuple[tuple[str, int], ...]  # task frames for velocity telemetry
    substeps: int  # MuJoCo steps per control step

    @property
    def document(self) -> StackDocument:
        return self.stack.document


def compile_plan(
    doc: StackDocument | dict[str, Any],
    robot: Robot,
    start: InitialState,
    timestep: float,
    *,
    model: str | None = None,
) -> Plan:
    """Compile ``doc`` for ``robot`` (from ``start`` when it names no start state), its
    period a multiple of the MuJoCo ``timestep`` [s]; a document written for a scene other
    than ``model`` (its ``robot``) is refused.

    Raises:
        StackRefused: unknown frames or joints, a period that is not a multiple of the
            MuJoCo timestep (or over ``MAX_TS``), a task that cannot be built.
    """
    try:
        if isinstance(doc, dict):
            doc = StackDocument.model_validate(doc)
        if model is not None and doc.robot not in (None, model):
            raise StackRefused([("robot", f"the stack was written for {doc.robot!r}; this "
                                 f"session's robot is {model!r}")])  # fmt: skip
        if doc.start is None:  # the document says where it starts from
            doc = doc.model_copy(update={"start": start})
        unknown = [j for j in doc.start.q if j not in robot.joint_names]
        if unknown:  # e.g. another robot's document written back after a preset switch
            joints = ", ".join(robot.joint_names)
            raise StackRefused([(f"start.q.{j}", f"unknown joint {j!r}; joints: {joints}")
                                for j in unknown[:3]])  # fmt: skip
        stack = compile_stack(doc, robot)
    except ValidationError as err:
        raise StackRefused(validation_errors(err)) from None
    except StackRefused:
        raise
    except (KeyError, ValueError) as err:
        raise StackRefused([("levels", f"cannot build the stack: {err}")]) from None
    ts = stack.ts
    if not ts <= MAX_TS:
        raise StackRefused([("solver.ts", f"{ts} s is too long (at most {MAX_TS} s)")])
    n_sub = round(ts / timestep)
    if n_sub < 1 or abs(n_sub * timestep - ts) > 1e-9:
        raise StackRefused([("solver.ts", f"{ts} s is not a multiple of the MuJoCo "
                                          f"timestep {timestep} s")])  # fmt: skip
    rate = np.full(robot.nv, np.inf)
    pairs, frames = [], {}
    names = robot.model.frames
    for task in (t for lvl in (stack.hard, *stack.levels) for t in lvl.tasks):
        limits = task.rate_limits()
        if limits is not None:
            rate[limits[0]] = np.minimum(rate[limits[0]], limits[1])
        for c in task.clearances():
            a, b = robot.frame_id(c.frame_a), robot.frame_id(c.frame_b)
            pairs.append((f"{names[a].name}–{names[b].name}", a, b))
        for f in task.frames():
            frames.setdefault(f, robot.frame_id(f))
    rate = np.where(np.isfinite(rate), rate, robot.a_max)
    return Plan(stack, rate, tuple(pairs), tuple(frames.items()), n_sub)


def stack_settings(doc: StackDocument, **overrides: Any) -> SolverSettings:
    """The solver a stack document chooses, with the ``overrides`` that are not None.

    The document's own γ is not among them: compiling the stack gives it to every level
    without one, so the solver's default γ is only ever an override.
    """
    s = doc.solver
    chosen = SolverSettings(s.method, s.regularization, s.qp_backend)
    given = {k: v for k, v in overrides.items() if v is not None}
    return chosen.replace(**given) if given else chosen


def fit_progress(
    s: Mapping[str, float], plan: Plan, start: Mapping[str, float]
) -> dict[str, float]:
    """The progress values of ``plan``'s variables: those of ``s`` it shares, the others
    from ``start`` (0 when not there) — a state of one stack fitted to another's."""
    return {k: float(s[k]) if k in s else float(start.get(k, 0.0))
            for k in plan.stack.layout.extra}  # fmt: skip


def check_plan(
    plan: Plan, state: StackState, settings: SolverSettings, in_force: Plan,
    in_force_state: StackState,
) -> None:  # fmt: skip
    """Can ``plan`` run from ``state`` (fitted to its variables: :func:`fit_progress`) with
    the solver ``settings``? Its rows are finite and of a sane size, DT would not refuse its
    folded LP, and its hard level is feasible now — unless the hard level of ``in_force`` (at
    ``in_force_state``) is infeasible too (then refusing would not help the robot).

    Raises:
        StackRefused: naming the level, the hard rows in conflict (irreducible set), or
            ``solver.method`` when DT would refuse the stack's folded LP.
    """
    with np.errstate(all="ignore"):  # huge numbers are reported, not warned about
        try:
            problem = plan.stack.problem(state)
        except Exception as err:
            msg = f"cannot build the rows: {type(err).__name__}: {err}"
            raise StackRefused([("levels", msg)]) from None
    check_rows(problem)
    if settings.method == Method.DT:  # its folded LP doubles per level: refused, not run
        why = dt_refusal(problem, regularization=settings.regularization)
        if why is not None:
            raise StackRefused([("solver.method", why)])
    conflict = hard_conflict(plan.stack, problem)
    if conflict and not hard_conflict(in_force.stack, in_force.stack.problem(in_force_state)):
        names = ", ".join(str(r) for r in conflict)
        raise StackRefused([("levels.0", f"the hard level is infeasible now: {names}")], conflict)


def check_rows(problem: HierarchicalProblem) -> None:
    """Every level's rows finite and of a sane size (at most ``MAX_MAGNITUDE``).

    Raises:
        StackRefused: naming the level (``levels.k``).
    """
    blocks = [("levels.0", problem.hard)] + [
        (f"levels.{k + 1}", lv.rows) for k, lv in enumerate(problem.levels)
    ]
    with np.errstate(all="ignore"):  # huge numbers are reported, not warned about
        for where, (A, lb, ub) in blocks:
            if not (np.isfinite(A).all() and not np.isnan(lb).any() and not np.isnan(ub).any()):
                raise StackRefused([(where, "its rows are not finite at the current state")])
            big = max(np.abs(A).max(initial=0.0), _finite_max(lb), _finite_max(ub))
            if big > MAX_MAGNITUDE:
                raise StackRefused([(where, f"row entries up to {big:.3g}, at most "
                                            f"{MAX_MAGNITUDE:g}")])  # fmt: skip


def hard_conflict(stack: CompiledStack, problem: HierarchicalProblem) -> tuple[ConflictMember, ...]:
    """The tasks whose hard rows and bounds contradict each other at the state ``problem``
    (:meth:`CompiledStack.problem`) was built at — an irreducible set, each member with its
    message (``str``); () when the hard level is feasible.

    Decided on :meth:`CompiledStack.fill`'s form of the same hard level (bound tasks as column
    bounds), the form a failed step names, so that both are told by the same words.
    """
    state = stack.last_state
    if state is None:
        return ()
    filled = stack.fill(state)
    hard_only = HierarchicalProblem(n=problem.n, levels=(), hard=filled.hard,
                                    x_lb=filled.x_lb, x_ub=filled.x_ub)  # fmt: skip
    found = conflicting_set(hard_only)
    if found is None or not found.rows:
        return ()
    messages, members = conflict_members(stack, found.rows)
    by_message = {m: tuple(x for x in members if x.message == m) for m in messages}
    return tuple(x for m in dict.fromkeys(messages) for x in by_message[m])


def describe_conflict(plan: Plan, rows: Sequence[RowRef]) -> tuple[str, ...]:
    """One message per member of ``rows`` (a ``SolveResult.infeasible_rows`` of the problem
    ``plan.stack.fill`` made last), naming the task and joint it comes from.

    A hard row is its task's row label (``tool_clearance[2]``); a column bound names the bound
    tasks whose sides meet there with their numbers (``position_limits[joint4]: lower 1.5 >
    upper 1.0``; ``position_limits[joint4]: q = 1.7 outside [1.0, 1.5] and the rate bound 5.0
    rad/s² cannot bring it back within one step``). No LP: a few µs per member.
    """
    return conflict_members(plan.stack, rows)[0]


def conflict_tasks(plan: Plan, rows: Sequence[RowRef]) -> tuple[ConflictMember, ...]:
    """The tasks (with joint and message) behind ``rows``, as :func:`describe_conflict`."""
    return conflict_members(plan.stack, rows)[1]


def _finite_max(v: np.ndarray) -> float:
    a = np.abs(v[np.isfinite(v)])
    return float(a.max(initial=0.0))
