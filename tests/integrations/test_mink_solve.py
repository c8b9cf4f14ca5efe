"""The adapter's answers: mink's where its QP has a unique optimum, strict where weights trade."""

from __future__ import annotations

import subprocess
import sys

import mink
import numpy as np
import pytest
from taskstack import Solver, Status
from taskstack.integrations import mink as adapter
from taskstack.integrations.mink import StrictIK, solve_ik_levels
from taskstack.presets.dual_arm import preset_start

from tests.integrations.mink_scenes import DT, configuration, joint_names, model, random_pose

VMAX = 0.8726646259971648  # [rad/s] 50 °/s


def _limits() -> list[mink.Limit]:
    return [
        mink.ConfigurationLimit(model()),
        mink.VelocityLimit(model(), dict.fromkeys(joint_names(), VMAX)),
    ]


def _full_rank_level(rng: np.random.Generator, cfg: mink.Configuration) -> list[mink.Task]:
    """Two pose tasks (12 rows) and a posture on 3 joints: 15 independent rows, small errors."""
    tasks: list[mink.Task] = []
    for site in ("left_tool", "right_tool"):
        t = mink.FrameTask(site, "site", position_cost=1.0, orientation_cost=0.5)
        t.set_target(random_pose(rng, cfg, site, 1e-4))
        tasks.append(t)
    cost = np.zeros(model().nv)
    cost[[0, 3, 10]] = [1.0, 0.2, 0.2]  # turntable, left_joint3, right_joint3
    post = mink.PostureTask(model(), cost=cost)
    post.set_target(cfg.q + 1e-4 * rng.standard_normal(model().nq))
    tasks.append(post)
    return tasks


@pytest.mark.parametrize("weighting", ["mask", "cost"])
def test_one_level_equals_mink_where_its_optimum_is_unique(weighting: str) -> None:
    rng = np.random.default_rng(0)
    cfg = configuration(preset_start(model()))
    limits = _limits()
    for _ in range(5):
        tasks = _full_rank_level(rng, cfg)
        A = StrictIK([tasks], limits=[]).level_rows(cfg)[0].A
        assert A.shape == (15, 15) and np.linalg.matrix_rank(A) == 15  # unique optimum
        v_mink = mink.solve_ik(cfg, tasks, DT, solver="daqp", limits=limits)
        v = solve_ik_levels(cfg, [tasks], DT, limits=limits, weighting=weighting)
        assert np.abs(v_mink).max() < 0.5 * VMAX  # no limit active: both reach zero residual
        np.testing.assert_allclose(v, v_mink, rtol=1e-6, atol=1e-8 * np.abs(v_mink).max())
        cfg.integrate_inplace(v, DT)


def _trade_scene() -> tuple[mink.Configuration, list[list[mink.Task]], list[mink.Limit]]:
    """Tools vertical now (level 1) and a left target 0.3 m away (level 2): limits bind."""
    cfg = configuration(preset_start(model()))
    vertical = []
    for site in ("left_tool", "right_tool"):
        t = mink.FrameTask(site, "site", position_cost=0.0, orientation_cost=1.0)
        t.set_target_from_configuration(cfg)
        vertical.append(t)
    reach = mink.FrameTask("left_tool", "site", position_cost=1.0, orientation_cost=0.0)
    pose = cfg.get_transform_frame_to_world("left_tool", "site")
    reach.set_target(mink.SE3.from_translation(np.array([0.3, 0.0, -0.1])) @ pose)
    post = mink.PostureTask(model(), cost=1e-2)
    post.set_target(cfg.q)
    return cfg, [vertical, [reach], [post]], _limits()


def test_weights_trade_the_high_level_and_strict_does_not() -> None:
    cfg, levels, limits = _trade_scene()
    ik = StrictIK(levels, limits=limits)
    sol = ik.solve(cfg, DT)
    assert sol.ok and sol.v is not None
    v_w = mink.solve_ik(cfg, [t for lv in levels for t in lv], DT, solver="daqp", limits=limits)
    weighted = ik.violations(cfg, v_w, DT)
    strict = np.asarray(sol.violations)
    np.testing.assert_allclose(strict, ik.violations(cfg, sol.v, DT), rtol=1e-9, atol=1e-12)
    assert strict[0] <= 1e-9  # tools stay vertical ...
    assert weighted[0] > 1e-4  # ... the weighted QP tilts them to move the tool further
    e0 = np.abs(levels[1][0].compute_error(cfg)[:3]).sum()  # 0.4 m: the velocity box binds
    assert 0.5 * e0 < strict[1] < e0 and weighted[1] < strict[1]
    assert ik.hard_violation(cfg, sol.v, DT) <= 1e-9
    assert ik.hard_violation(cfg, v_w, DT) <= 1e-6


def test_solve_returns_v_over_dt_and_task_level_violations() -> None:
    cfg, levels, limits = _trade_scene()
    sol = StrictIK(levels, limits=limits, names=["vertical", "reach", "posture"]).solve(cfg, DT)
    assert sol.level_names == ("vertical", "reach", "posture")
    assert len(sol.violations) == 3
    assert sol.result.level_names[-1] == "regularization"  # ‖Δq‖₁, the solver's last level
    assert sol.dq is not None and sol.v is not None
    np.testing.assert_allclose(sol.v * DT, sol.dq)
    np.testing.assert_allclose(sol.result.violations[-1], np.abs(sol.dq).sum(), rtol=1e-9)


def test_calls_with_the_same_objects_share_one_kept_solver() -> None:
    cfg, levels, limits = _trade_scene()
    adapter._STACKS.clear()
    solve_ik_levels(cfg, levels, DT, limits=limits)
    solve_ik_levels(cfg, [list(lv) for lv in levels], DT, limits=list(limits))
    assert len(adapter._STACKS._stacks) == 1
    solve_ik_levels(cfg, levels[:2], DT, limits=limits)
    assert len(adapter._STACKS._stacks) == 2
    mine = Solver("slp", regularization="l1")
    v = solve_ik_levels(cfg, levels, DT, limits=limits, solver=mine)
    stack = next(s for s in adapter._STACKS._stacks.values() if s.solver is mine)
    assert stack.solver.method.value == "slp"
    v_ref = solve_ik_levels(cfg, levels, DT, limits=limits)
    viol = stack.violations(cfg, v, DT)
    np.testing.assert_allclose(viol, stack.violations(cfg, v_ref, DT), rtol=1e-5, atol=1e-9)


def test_contradictory_limits_raise_no_solution_found() -> None:
    cfg, levels, _ = _trade_scene()
    far = mink.PostureTask(model(), cost=1.0)
    far.set_target(cfg.q + 0.5)  # held exactly (a constraint) but 0.5 rad > VMAX·dt away
    limits = _limits()
    sol = StrictIK(levels, limits=limits, constraints=[far]).solve(cfg, DT)
    assert sol.status == Status.INFEASIBLE_HARD and sol.v is None and sol.dq is None
    assert all(np.isnan(sol.violations))
    with pytest.raises(mink.NoSolutionFound, match="infeasible_hard"):
        solve_ik_levels(cfg, levels, DT, limits=limits, constraints=[far])


def test_import_tasks_does_not_need_mink() -> None:
    code = (
        "import sys, tasks, taskstack.integrations; "
        "assert 'mink' not in sys.modules and 'pink' not in sys.modules, 'imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
