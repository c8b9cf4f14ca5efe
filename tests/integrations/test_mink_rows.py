"""The adapter's rows are mink's own: task error and Jacobian (checked by finite differences),
cost masks, gains, limits as hard rows."""

from __future__ import annotations

from collections.abc import Callable

import mink
import numpy as np
import pytest
from taskstack.integrations.mink import StrictIK, build_ik_levels

from tests.integrations.mink_scenes import (
    DT,
    FD_ATOL,
    configuration,
    error_derivative,
    joint_names,
    model,
    random_pose,
    random_q,
)


def _frame(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.FrameTask("left_tool", "site", position_cost=1.0, orientation_cost=2.0, gain=0.7)
    t.set_target(random_pose(rng, cfg, "left_tool", 0.2))
    return t


def _frame_position_masked(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.FrameTask("right_flange", "site", position_cost=[1.0, 0.0, 3.0], orientation_cost=0.0)
    t.set_target(random_pose(rng, cfg, "right_flange", 0.2))
    return t


def _frame_orientation_masked(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.FrameTask("right_tool", "site", position_cost=0.0, orientation_cost=[0.5, 1.0, 0.0])
    t.set_target(random_pose(rng, cfg, "right_tool", 0.3))
    return t


def _axis_align(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.AxisAlignTask("left_tool", "site", axis=(0.0, 0.0, 1.0), cost=0.5, gain=0.5)
    t.set_target(np.array([0.0, 0.3, -1.0]))
    return t


def _look_at(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.LookAtTask("right_tool", "site", cost=2.0, gain=0.9)
    t.set_target(np.array([0.6, 0.2, 0.1]))
    return t


def _relative(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.RelativeFrameTask(
        "left_tool", "site", "right_tool", "site", position_cost=1.0, orientation_cost=1.0, gain=0.8
    )
    t.set_target(mink.SE3.exp(0.3 * rng.standard_normal(6)))
    return t


def _posture(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    cost = rng.uniform(0.1, 1.0, model().nv)
    cost[[0, 4, 9]] = 0.0
    t = mink.PostureTask(model(), cost=cost, gain=0.3)
    t.set_target(random_q(rng))
    return t


def _com(rng: np.random.Generator, cfg: mink.Configuration) -> mink.Task:
    t = mink.ComTask(cost=[1.0, 1.0, 0.0])
    t.set_target(np.array([0.2, 0.1, 0.5]))
    return t


MAKERS: dict[str, Callable[[np.random.Generator, mink.Configuration], mink.Task]] = {
    "frame": _frame,
    "frame_position_masked": _frame_position_masked,
    "frame_orientation_masked": _frame_orientation_masked,
    "axis_align": _axis_align,  # read through compute_qp_residual (fused)
    "look_at": _look_at,  # fused
    "relative_frame": _relative,
    "posture": _posture,
    "com": _com,
}
N_STATES = 4


def _single_rows(task: mink.Task, cfg: mink.Configuration, weighting: str = "mask"):
    (rows,) = StrictIK([[task]], limits=[], weighting=weighting).level_rows(cfg)  # type: ignore[arg-type]
    return rows


@pytest.mark.parametrize("name", sorted(MAKERS))
def test_rows_are_the_tasks_error_and_jacobian(name: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(N_STATES):
        q = random_q(rng)
        cfg = configuration(q)
        task = MAKERS[name](rng, cfg)
        e = task.compute_error(cfg)
        J = task.compute_jacobian(cfg)
        keep = np.asarray(task.cost) > 0.0
        rows = _single_rows(task, cfg)
        assert rows.m == int(keep.sum())
        np.testing.assert_allclose(rows.A, J[keep], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(rows.lb, -task.gain * e[keep], rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(rows.lb, rows.ub)  # equalities
        # J·δ = d/dh e(q ⊕ hδ): the rows predict the error's change (mink's conventions).
        for _ in range(2):
            d = rng.standard_normal(model().nv)
            de = error_derivative(task, q, d)[keep]
            np.testing.assert_allclose(rows.A @ d, de, atol=FD_ATOL * max(1.0, np.abs(de).max()))


@pytest.mark.parametrize("name", sorted(MAKERS))
def test_cost_weighting_scales_rows_by_cost(name: str) -> None:
    rng = np.random.default_rng(5)
    cfg = configuration(random_q(rng))
    task = MAKERS[name](rng, cfg)
    c = np.asarray(task.cost, dtype=float)
    keep = c > 0.0
    plain = _single_rows(task, cfg)
    weighted = _single_rows(task, cfg, "cost")
    np.testing.assert_allclose(weighted.A, c[keep, None] * plain.A, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(weighted.lb, c[keep] * plain.lb, rtol=1e-12, atol=1e-15)


def test_changed_cost_changes_the_mask() -> None:
    rng = np.random.default_rng(1)
    cfg = configuration(random_q(rng))
    task = _frame(rng, cfg)
    ik = StrictIK([[task]], limits=[])
    assert ik.level_rows(cfg)[0].m == 6
    task.set_orientation_cost(0.0)
    assert ik.level_rows(cfg)[0].m == 3
    task.set_position_cost([0.0, 1.0, 0.0])
    np.testing.assert_allclose(ik.level_rows(cfg)[0].A, task.compute_jacobian(cfg)[[1]])


def test_a_pose_split_into_levels_shares_its_error_and_jacobian() -> None:
    """Two FrameTasks on one frame and target (position above orientation) are evaluated
    once per call; the rows are each task's own; another target or frame is its own."""
    rng = np.random.default_rng(8)
    cfg = configuration(random_q(rng))
    pose = random_pose(rng, cfg, "left_tool", 0.2)
    pos = mink.FrameTask("left_tool", "site", position_cost=1.0, orientation_cost=0.0, gain=0.5)
    ori = mink.FrameTask("left_tool", "site", position_cost=0.0, orientation_cost=1.0)
    other = mink.FrameTask("left_tool", "site", position_cost=1.0, orientation_cost=1.0)
    right = mink.FrameTask("right_tool", "site", position_cost=1.0, orientation_cost=1.0)
    pos.set_target(pose)
    ori.set_target(pose)
    other.set_target(random_pose(rng, cfg, "left_tool", 0.2))
    right.set_target(pose)
    tasks = (pos, ori, other, right)
    want = []
    for t, keep in zip(tasks, (slice(0, 3), slice(3, 6), slice(None), slice(None)), strict=True):
        want.append((t.compute_jacobian(cfg)[keep], -t.gain * t.compute_error(cfg)[keep]))
    calls = dict.fromkeys(range(4), 0)
    for i, t in enumerate(tasks):

        def counted(c: mink.Configuration, own=t.compute_error, i=i) -> np.ndarray:
            calls[i] += 1
            return own(c)

        t.compute_error = counted  # type: ignore[method-assign]
    ik = StrictIK([[pos], [ori], [other, right]], limits=[])
    rows = ik.level_rows(cfg)
    assert calls == {0: 1, 1: 0, 2: 1, 3: 1}  # the orientation task reads the position task's
    for got, J, b in [
        (rows[0], *want[0]),
        (rows[1], *want[1]),
        (rows[2], np.vstack([want[2][0], want[3][0]]), np.concatenate([want[2][1], want[3][1]])),
    ]:
        np.testing.assert_array_equal(got.A, J)
        np.testing.assert_array_equal(got.lb, b)
    cfg.update(random_q(rng))  # a new call at a new configuration: evaluated again
    again = ik.level_rows(cfg)
    assert calls[0] == 2 and calls[1] == 0
    np.testing.assert_array_equal(again[1].A, ori.compute_jacobian(cfg)[3:])


def test_limits_and_constraints_are_hard_rows() -> None:
    rng = np.random.default_rng(2)
    cfg = configuration(random_q(rng))
    names = joint_names()
    limits = [
        mink.ConfigurationLimit(model()),
        mink.VelocityLimit(model(), dict.fromkeys(names, 1.0)),
    ]
    post = mink.PostureTask(model(), cost=1.0)
    post.set_target(random_q(rng))
    frame = _frame(rng, cfg)
    problem = build_ik_levels(cfg, [[post]], DT, limits=limits, constraints=[frame])
    G = np.vstack([lim.compute_qp_inequalities(cfg, DT).G for lim in limits])
    h = np.concatenate([lim.compute_qp_inequalities(cfg, DT).h for lim in limits])
    J, e = frame.compute_jacobian(cfg), frame.compute_error(cfg)
    np.testing.assert_allclose(problem.hard.A, np.vstack([J, G]))
    np.testing.assert_allclose(problem.hard.ub, np.concatenate([-frame.gain * e, h]))
    np.testing.assert_allclose(problem.hard.lb[:6], -frame.gain * e)
    assert np.all(problem.hard.lb[6:] == -np.inf)
    assert problem.n == model().nv and len(problem.levels) == 1
    assert np.all(np.isinf(problem.x_lb)) and np.all(np.isinf(problem.x_ub))


def test_default_limits_are_minks() -> None:
    cfg = configuration(random_q(np.random.default_rng(3)))
    post = mink.PostureTask(model(), cost=1.0)
    post.set_target(cfg.q)
    ik = StrictIK([[post]])
    (lim,) = ik.active_limits(cfg)
    assert isinstance(lim, mink.ConfigurationLimit)
    assert ik.active_limits(cfg)[0] is lim  # built once per model
    G = lim.compute_qp_inequalities(cfg, DT).G
    np.testing.assert_allclose(ik.build(cfg, DT).hard.A, G)


def test_refuses_what_has_no_rows() -> None:
    cfg = configuration(random_q(np.random.default_rng(4)))
    post = mink.PostureTask(model(), cost=1.0)
    with pytest.raises(TypeError, match=r"levels\[1\]\[0\].*KineticEnergyRegularizationTask"):
        StrictIK([[post], [mink.KineticEnergyRegularizationTask(cost=1.0)]])
    with pytest.raises(ValueError, match=r"levels\[0\]"):
        StrictIK([[]])
    with pytest.raises(ValueError, match="names"):
        StrictIK([[post], [post]], names=["a", "a"])
    with pytest.raises(ValueError, match="dt"):
        post.set_target(cfg.q)
        StrictIK([[post]]).build(cfg, 0.0)


@pytest.mark.parametrize("weighting", ["mask", "cost"])
def test_solve_fills_kept_buffers_with_builds_rows(weighting: str) -> None:
    """A loop of solves reuses one problem object (one compiled LP) and its numbers are
    build()'s (masked rows taken, scaled by cost or not); a constraint joining the stack's
    blocks makes a new one."""
    rng = np.random.default_rng(5)
    cfg = configuration(random_q(rng))
    limits = [mink.ConfigurationLimit(model()),
              mink.VelocityLimit(model(), dict.fromkeys(joint_names(), 1.0))]  # fmt: skip
    post = mink.PostureTask(model(), cost=1.0)
    post.set_target(random_q(rng))
    frame = _frame_position_masked(rng, cfg)
    ik = StrictIK([[frame], [post]], limits=limits, weighting=weighting)
    first = None
    for _ in range(4):
        cfg.update(random_q(rng))
        sol = ik.solve(cfg, DT)
        assert sol.ok
        problem = ik._fill(cfg, DT)
        fresh = ik.build(cfg, DT)
        first = problem if first is None else first
        assert problem is first
        for got, want in [(problem.hard, fresh.hard)] + [
            (a.rows, b.rows) for a, b in zip(problem.levels, fresh.levels, strict=True)
        ]:
            for g, w in zip(got, want, strict=True):
                np.testing.assert_array_equal(g, w)
    assert ik.solver.plan_builds == 1
    ik.constraints = (_frame(rng, cfg),)
    assert ik._fill(cfg, DT) is not first


def test_velocity_limit_rows_are_kept_while_dt_and_limits_hold() -> None:
    """A ``VelocityLimit``'s rows are mink's at every call: kept across configurations, made
    anew for another dt or a replaced limit vector (its arrays are read-only in mink)."""
    rng = np.random.default_rng(6)
    cfg = configuration(random_q(rng))
    vel = mink.VelocityLimit(model(), dict.fromkeys(joint_names(), 1.0))
    post = mink.PostureTask(model(), cost=1.0)
    post.set_target(random_q(rng))
    ik = StrictIK([[post]], limits=[vel])
    first = ik._limit_rows(vel, cfg, DT)
    assert first is not None
    cfg.update(random_q(rng))
    assert ik._limit_rows(vel, cfg, DT) is first  # the configuration plays no part
    for dt, scale in [(2 * DT, 1.0), (DT, 1.5)]:
        vel.limit = np.array(scale * np.ones(model().nv))
        rows = ik._limit_rows(vel, cfg, dt)
        want = vel.compute_qp_inequalities(cfg, dt)
        assert rows is not None and rows is not first
        np.testing.assert_array_equal(rows[0], want.G)
        np.testing.assert_array_equal(rows[1], want.h)
        np.testing.assert_array_equal(ik.build(cfg, dt).hard.ub, want.h)
