"""Every task type: its Jacobian equals central finite differences of its error.

Direction x = (v, ṡ): q ← q ⊕ h·v on the configuration and s ← s + h·ṡ, so
(e(+h) − e(−h)) / 2h must equal J·x. Also: rows have the documented form.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np
import pytest
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.stack.context import Context, Pose, StackState, VariableLayout
from taskstack.stack.document import TASK_TYPES
from taskstack.stack.task import Task

FD_STEP = 1e-6  # [rad] / [–]
FD_ATOL = 1e-6  # central differences, |x| ~ 4: measured worst 3e-7 (orientation, log map)
N_STATES = 6
DT = 0.005  # [s]

ROBOT = Robot.from_mjcf(models.dual_iiwa_path())
LAYOUT = VariableLayout(ROBOT.nv, ("s_a", "s_b"))

# One spec per task type (every registered type must appear here: see the test below).
SPECS: dict[str, dict] = {
    "joint_position_limit": {"joints": ["left_joint2", "turntable", "right_joint7"]},
    "joint_velocity_limit": {},
    "joint_acceleration_limit": {"limit": 1.0},
    "frame_linear_velocity": {"frame": "left_flange", "axes": "xz", "target": [0.1, -0.2]},
    "frame_angular_velocity": {"frame": "right_tool", "axes": "xy", "target": [0.0, 0.3]},
    "frame_position": {"frame": "right_flange", "target": [0.4, 0.2, 0.5], "gain": 2.0},
    "frame_orientation": {
        "frame": "left_tool",
        "target": [0.2, 0.9, -0.1, 0.3],
        "gain": 3.0,
        "axes": "xyz",
    },
    "collision_avoidance": {
        "frame_a": "left_flange",
        "frame_b": "right_tool",
        "d_min": 0.3,
        "gain": 5.0,
    },
    "path_following": {
        "frame": "left_flange",
        "start": [0.3, -0.24, 0.4],
        "end": [0.6, 0.2, 0.25],
        "progress": "s_b",
        "gain": 1.0,
    },
    "progress_rate": {"progress": "s_a", "rate": 0.25},
    "progress_limit": {"progress": "s_b"},
    "regularization": {"variables": "all"},
    "joint_damping": {"damping": 0.05, "joints": ["left_joint2", "right_joint7"]},
}
LOCAL_VARIANTS = {
    "frame_linear_velocity": {"reference": "local", "axes": "xyz", "target": [0.0, 0.1, 0.2]},
    "frame_angular_velocity": {"reference": "local", "axes": "yz", "target": [0.1, 0.0]},
}


def make_task(type_: str, overrides: dict | None = None) -> Task:
    data = {"name": type_, "type": type_, **SPECS[type_], **(overrides or {})}
    spec = TASK_TYPES[type_].model_validate(data, context={"robot": ROBOT})
    return spec.make(ROBOT, LAYOUT)


def random_state(rng: np.random.Generator) -> StackState:
    q = ROBOT.random_configuration(rng, margin=0.05)
    s = {"s_a": rng.uniform(), "s_b": rng.uniform()}
    return StackState(q, rng.uniform(-0.5, 0.5, ROBOT.nv), s)


def context_at(state: StackState, anchors: dict[str, Pose] | None = None) -> Context:
    return Context.create(ROBOT, LAYOUT, state, DT, anchors)


def perturbed(state: StackState, x: np.ndarray, h: float) -> StackState:
    qdot, sdot = LAYOUT.split(x)
    return StackState(
        ROBOT.integrate(state.q, qdot, h),
        state.qdot_prev,
        {k: v + h * sdot[k] for k, v in state.s.items()},
    )


def check_fd(task: Task, state: StackState, x: np.ndarray) -> float:
    ctx0 = context_at(state)
    anchors = {name: ctx0.pose(name) for name in ROBOT.site_names}  # velocity tasks' anchors
    J = task.compute_jacobian(ctx0)
    e0 = task.compute_error(ctx0)
    assert J.shape == (task.m, LAYOUT.n)
    assert e0.shape == (task.m,)
    e_plus = task.compute_error(context_at(perturbed(state, x, FD_STEP), anchors))
    e_minus = task.compute_error(context_at(perturbed(state, x, -FD_STEP), anchors))
    fd = (e_plus - e_minus) / (2 * FD_STEP)
    return float(np.abs(fd - J @ x).max())


CASES = [(t, None) for t in SPECS] + list(LOCAL_VARIANTS.items())


@pytest.mark.parametrize(
    ("type_", "overrides"), CASES, ids=[f"{t}-{'local' if o else 'default'}" for t, o in CASES]
)
def test_jacobian_matches_finite_differences(type_: str, overrides: dict | None) -> None:
    task = make_task(type_, overrides)
    rng = np.random.default_rng(zlib.crc32(type_.encode()))  # hash() is salted per process
    worst = 0.0
    for _ in range(N_STATES):
        state = random_state(rng)
        x = rng.standard_normal(LAYOUT.n)
        worst = max(worst, check_fd(task, state, x))
    assert worst < FD_ATOL, f"{type_}: max |FD − J·x| = {worst:.2e}"


def test_every_task_type_is_covered() -> None:
    assert set(SPECS) == set(TASK_TYPES)


def test_a_wrong_jacobian_is_detected() -> None:
    """The finite-difference check is not vacuous: a sign slip fails it."""

    class Broken(type(make_task("frame_position"))):  # type: ignore[misc]
        def compute_jacobian(self, ctx: Context) -> np.ndarray:
            J = super().compute_jacobian(ctx)
            J[:, 0] *= -1.0  # e.g. the authors' Rz(−θ) slip on the turntable column
            return J

    task = make_task("frame_position")
    task.__class__ = Broken
    rng = np.random.default_rng(3)
    assert check_fd(task, random_state(rng), rng.standard_normal(LAYOUT.n)) > 1e-3


# --------------------------------------------------------------------- the documented rows
Form = Callable[[Task, Context, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _feedback(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return J, -task.gain * e, -task.gain * e  # type: ignore[attr-defined]


def _velocity(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return J, task.target, task.target  # type: ignore[attr-defined]


def _collision(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return J, np.array([-np.inf]), -task.gain * e  # type: ignore[attr-defined]


def _position_limit(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return DT * J, task.lower - e, task.upper - e  # type: ignore[attr-defined]


def _velocity_limit(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return J, -task.limit, task.limit  # type: ignore[attr-defined]


def _acceleration_limit(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    prev = J[:, : LAYOUT.nv] @ ctx.qdot_prev
    return J, prev - task.limit * DT, prev + task.limit * DT  # type: ignore[attr-defined]


def _progress_rate(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return J, np.array([task.rate]), np.array([task.rate])  # type: ignore[attr-defined]


def _regularization(task: Task, ctx: Context, J: np.ndarray, e: np.ndarray):
    return J, np.zeros(task.m), np.zeros(task.m)


FORMS: dict[str, Form] = {
    "joint_position_limit": _position_limit,
    "joint_velocity_limit": _velocity_limit,
    "joint_acceleration_limit": _acceleration_limit,
    "frame_linear_velocity": _velocity,
    "frame_angular_velocity": _velocity,
    "frame_position": _feedback,
    "frame_orientation": _feedback,
    "collision_avoidance": _collision,
    "path_following": _feedback,
    "progress_rate": _progress_rate,
    "progress_limit": _position_limit,
    "regularization": _regularization,
}


@pytest.mark.parametrize("type_", sorted(FORMS))
def test_rows_have_the_documented_form(type_: str) -> None:
    task = make_task(type_)
    ctx = context_at(random_state(np.random.default_rng(11)))
    rows = task.compute_rows(ctx)
    A, lb, ub = FORMS[type_](task, ctx, task.compute_jacobian(ctx), task.compute_error(ctx))
    assert rows.A.shape == (task.m, LAYOUT.n)
    np.testing.assert_allclose(rows.A, A, atol=1e-14)
    np.testing.assert_allclose(rows.lb, lb, atol=1e-14)
    np.testing.assert_allclose(rows.ub, ub, atol=1e-14)
    assert len(task.row_labels()) == task.m


def test_position_limit_is_one_step_ahead() -> None:
    """Ts·q̇ may take the joint exactly to its limit and no further."""
    task = make_task("joint_position_limit", {"joints": ["left_joint4"]})
    state = random_state(np.random.default_rng(5))
    ctx = context_at(state)
    rows = task.compute_rows(ctx)
    iv = ROBOT.joint_velocity_index("left_joint4")
    q = state.q[ROBOT.joint_position_index("left_joint4")]
    x = np.zeros(LAYOUT.n)
    x[iv] = (ROBOT.q_max[iv] - q) / DT  # lands on q_max
    assert (rows.A @ x)[0] == pytest.approx(rows.ub[0], abs=1e-12)
    x[iv] *= 1.001
    assert (rows.A @ x)[0] > rows.ub[0]


def test_progress_limit_keeps_s_in_the_unit_interval() -> None:
    task = make_task("progress_limit")
    ctx = context_at(StackState(np.zeros(15), None, {"s_a": 0.0, "s_b": 0.99}))
    rows = task.compute_rows(ctx)
    col = LAYOUT.index("s_b")
    x = np.zeros(LAYOUT.n)
    x[col] = 0.01 / DT
    assert (rows.A @ x)[0] == pytest.approx(rows.ub[0])
    x[col] = -0.99 / DT
    assert (rows.A @ x)[0] == pytest.approx(rows.lb[0])


@pytest.mark.parametrize(
    ("type_", "overrides"), CASES, ids=[f"{t}-{'local' if o else 'default'}" for t, o in CASES]
)
def test_rows_written_into_the_buffers_are_the_rows(type_: str, overrides: dict | None) -> None:
    """``write_rows`` (what ``CompiledStack.fill`` calls) writes exactly ``compute_rows``,
    every entry of its views (the buffers hold NaN before)."""
    task = make_task(type_, overrides)
    rng = np.random.default_rng(zlib.crc32(type_.encode()) + 1)
    for _ in range(N_STATES):
        ctx = context_at(random_state(rng))
        A = np.full((task.m + 2, LAYOUT.n), np.nan)
        lb, ub = np.full(task.m + 2, np.nan), np.full(task.m + 2, np.nan)
        task.write_rows(ctx, A[1:-1], lb[1:-1], ub[1:-1])
        want = task.compute_rows(ctx)
        np.testing.assert_array_equal(A[1:-1], want.A)
        np.testing.assert_array_equal(lb[1:-1], want.lb)
        np.testing.assert_array_equal(ub[1:-1], want.ub)
        assert np.isnan(A[[0, -1]]).all() and np.isnan(lb[[0, -1]]).all()  # nothing outside
