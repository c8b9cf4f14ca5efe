"""The pink adapter: the same rows from pink's tasks and limits, pink's answer where unique,
lexicographic optimality (SLP reference) on a few random pink stacks."""

from __future__ import annotations

from functools import cache

import numpy as np
import pink
import pinocchio as pin
import pytest
from taskstack import HierarchicalProblem, Level, Rows, Solver
from taskstack.integrations.pink import NoSolutionFound, StrictIK, solve_ik_levels
from taskstack.presets.dual_arm import preset_start
from taskstack.robot.models import VELOCITY_LIMIT, dual_iiwa_path

from tests.integrations.mink_scenes import FD_ATOL, FD_STEP
from tests.integrations.mink_scenes import model as mujoco_model
from tests.integrations.test_mink_lexicographic import check_step

DT = 0.005  # [s]


@cache
def _model() -> pin.Model:
    m = pin.buildModelFromMJCF(str(dual_iiwa_path()))
    m.velocityLimit = np.full(m.nv, VELOCITY_LIMIT)
    return m


def _q_start() -> np.ndarray:
    """The preset's start pose in Pinocchio's order (joints matched by name)."""
    mj = mujoco_model()
    by_name = {mj.joint(j).name: v for j, v in enumerate(preset_start(mj))}
    m = _model()
    q = pin.neutral(m)
    for jid in range(1, m.njoints):
        q[m.joints[jid].idx_q] = by_name[m.names[jid]]
    return q


def _random_q(rng: np.random.Generator) -> np.ndarray:
    m = _model()
    lo, hi = m.lowerPositionLimit, m.upperPositionLimit
    return rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))


def _configuration(q: np.ndarray) -> pink.Configuration:
    m = _model()
    return pink.Configuration(m, m.createData(), q)


def _frame(
    rng: np.random.Generator,
    cfg: pink.Configuration,
    frame: str,
    size: float,
    position_cost=1.0,
    orientation_cost=1.0,
    gain: float = 1.0,
) -> pink.FrameTask:
    t = pink.FrameTask(
        frame, position_cost=position_cost, orientation_cost=orientation_cost, gain=gain
    )
    pose = cfg.get_transform_frame_to_world(frame)
    t.set_target(pose * pin.exp6(size * rng.standard_normal(6)))
    return t


def _error_derivative(task, q: np.ndarray, d: np.ndarray) -> np.ndarray:
    e = [
        task.compute_error(_configuration(pin.integrate(_model(), q, s * FD_STEP * d)))
        for s in (1.0, -1.0)
    ]
    return (e[0] - e[1]) / (2.0 * FD_STEP)


def test_a_pose_split_into_levels_shares_its_error_and_jacobian() -> None:
    rng = np.random.default_rng(9)
    cfg = _configuration(_random_q(rng))
    pos = _frame(rng, cfg, "left_tool", 0.2, orientation_cost=0.0)
    ori = pink.FrameTask("left_tool", position_cost=0.0, orientation_cost=1.0)
    ori.set_target(pos.transform_target_to_world)
    other = _frame(rng, cfg, "left_tool", 0.2)
    want = [
        (t.compute_jacobian(cfg)[keep], -t.gain * t.compute_error(cfg)[keep])
        for t, keep in ((pos, slice(0, 3)), (ori, slice(3, 6)), (other, slice(None)))
    ]
    calls = [0, 0, 0]
    for i, t in enumerate((pos, ori, other)):

        def counted(c: pink.Configuration, own=t.compute_error, i=i) -> np.ndarray:
            calls[i] += 1
            return own(c)

        t.compute_error = counted  # type: ignore[method-assign]
    rows = StrictIK([[pos], [ori], [other]], limits=[]).level_rows(cfg)
    assert calls == [1, 0, 1]  # the orientation task reads the position task's
    for got, (J, b) in zip(rows, want, strict=True):
        np.testing.assert_array_equal(got.A, J)
        np.testing.assert_array_equal(got.lb, b)


def test_rows_are_the_tasks_error_and_jacobian() -> None:
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = _random_q(rng)
        cfg = _configuration(q)
        post = pink.PostureTask(cost=0.5, gain=0.4)
        post.set_target(_random_q(rng))
        tasks = [
            _frame(rng, cfg, "left_tool", 0.2, gain=0.7),
            _frame(
                rng, cfg, "right_flange", 0.2, position_cost=[1.0, 0.0, 2.0], orientation_cost=0.0
            ),
            post,
        ]
        for task in tasks:
            (rows,) = StrictIK([[task]], limits=[]).level_rows(cfg)
            e, J = task.compute_error(cfg), task.compute_jacobian(cfg)
            c = np.broadcast_to(np.asarray(task.cost, dtype=float), e.shape)
            keep = c > 0.0
            assert rows.m == int(keep.sum())
            np.testing.assert_allclose(rows.A, J[keep], rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(rows.lb, -task.gain * e[keep], rtol=1e-12, atol=1e-15)
            d = rng.standard_normal(_model().nv)
            de = _error_derivative(task, q, d)[keep]
            np.testing.assert_allclose(rows.A @ d, de, atol=FD_ATOL * max(1.0, np.abs(de).max()))


def test_default_limits_are_pinks() -> None:
    cfg = _configuration(_q_start())
    post = pink.PostureTask(cost=1.0)
    post.set_target(cfg.q)
    ik = StrictIK([[post]])
    limits = ik.active_limits(cfg)
    assert limits == (cfg.model.configuration_limit, cfg.model.velocity_limit)
    G = np.vstack([lim.compute_qp_inequalities(cfg, DT)[0] for lim in limits])
    np.testing.assert_allclose(ik.build(cfg, DT).hard.A, G)


def test_one_level_equals_pink_where_its_optimum_is_unique() -> None:
    rng = np.random.default_rng(0)
    q = _q_start()
    cfg = _configuration(q)
    for _ in range(3):
        sel = np.zeros((3, _model().nv))
        sel[[0, 1, 2], [0, 3, 10]] = 1.0  # turntable, left_joint3, right_joint3
        hold = pink.tasks.LinearHolonomicTask(sel, np.zeros(3), q + 1e-4 * rng.standard_normal(15))
        level = [_frame(rng, cfg, "left_tool", 1e-4), _frame(rng, cfg, "right_tool", 1e-4), hold]
        A = StrictIK([level], limits=[]).level_rows(cfg)[0].A
        assert A.shape == (15, 15) and np.linalg.matrix_rank(A) == 15
        v_pink = pink.solve_ik(cfg, level, DT, solver="daqp")
        v = solve_ik_levels(cfg, [level], DT)
        assert np.abs(v_pink).max() < 0.5 * VELOCITY_LIMIT
        np.testing.assert_allclose(v, v_pink, rtol=1e-6, atol=1e-8 * np.abs(v_pink).max())
        q = pin.integrate(_model(), q, v * DT)
        cfg = _configuration(q)


def _reference(cfg: pink.Configuration, levels, limits) -> HierarchicalProblem:
    lv = []
    for k, tasks in enumerate(levels):
        A, b = [], []
        for t in tasks:
            e = t.compute_error(cfg)
            keep = np.broadcast_to(np.asarray(t.cost, dtype=float), e.shape) != 0.0
            A.append(t.compute_jacobian(cfg)[keep])
            b.append(-t.gain * e[keep])
        lv.append(Level(f"L{k}", Rows(np.vstack(A), np.concatenate(b), np.concatenate(b))))
    G, h = zip(*(lim.compute_qp_inequalities(cfg, DT) for lim in limits), strict=True)
    h = np.concatenate(h)
    return HierarchicalProblem(
        n=_model().nv, levels=tuple(lv), hard=Rows(np.vstack(G), np.full(h.size, -np.inf), h)
    )


@pytest.mark.parametrize("seed", range(6))
def test_lexicographically_optimal_on_random_pink_stacks(seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = _random_q(rng)
    cfg = _configuration(q)
    post = pink.PostureTask(cost=float(rng.uniform(0.1, 1.0)), gain=float(rng.uniform(0.2, 1.0)))
    post.set_target(_random_q(rng))
    levels = [
        [_frame(rng, cfg, "left_tool", 0.3, gain=float(rng.uniform(0.2, 1.0)))],
        [_frame(rng, cfg, "right_tool", 0.3, orientation_cost=[1.0, 1.0, 0.0])],
        [_frame(rng, cfg, "left_flange", 0.3, orientation_cost=0.0), post],
    ]
    limits = [cfg.model.configuration_limit, cfg.model.velocity_limit]
    solver = Solver("wlp-adaptive", regularization="l1")
    ik = StrictIK(levels, limits=limits, solver=solver)
    for _ in range(3):
        sol = ik.solve(cfg, DT)
        assert sol.ok and sol.dq is not None, sol.status
        problem = _reference(cfg, levels, limits)
        check_step(problem, sol.dq)
        assert problem.hard_violation(sol.dq) <= 1e-9
        q = pin.integrate(_model(), q, sol.v * DT)
        cfg = _configuration(q)


def test_contradictory_constraint_raises() -> None:
    cfg = _configuration(_q_start())
    post = pink.PostureTask(cost=1.0)
    post.set_target(cfg.q)
    far = pink.PostureTask(cost=1.0)
    far.set_target(cfg.q + 0.5)  # 0.5 rad in one step, the velocity limit allows 4.4 mrad
    with pytest.raises(NoSolutionFound, match="infeasible_hard"):
        solve_ik_levels(cfg, [[post]], DT, constraints=[far])
