"""The strict mink adapter's compiled rows are mink's own: ``compute_error`` bit for bit,
``compute_jacobian`` within ``MINK_ROWS_RELATIVE``, each limit's ``compute_qp_inequalities``
bit for bit, on random configurations, targets, gains and cost masks."""

from __future__ import annotations

import logging
from collections.abc import Iterator

import mink
import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.integrations._mink_rows import FastRows
from taskstack.integrations.mink import StrictIK
from taskstack.tolerances import MINK_ROWS_RELATIVE

from tests.integrations.mink_scenes import (
    DT,
    configuration,
    joint_names,
    model,
    random_pose,
    random_q,
)

SITES = ("left_tool", "right_tool", "right_flange")


@pytest.fixture(autouse=True)
def _compiled() -> Iterator[None]:
    """The compiled rows on (they follow the solver's kernels switch), whatever the env."""
    was = kernels.enabled()
    kernels.set_enabled(True)
    yield
    kernels.set_enabled(was)


def _tasks(rng: np.random.Generator, cfg: mink.Configuration) -> list[mink.Task]:
    """Frame tasks (full, position-only, orientation-masked) and a posture, random targets."""
    tasks: list[mink.Task] = []
    for site, pos, ori in zip(SITES, (1.0, [1.0, 0.0, 2.0], 0.0), (0.5, 0.0, [1.0, 1.0, 0.0]),
                              strict=True):  # fmt: skip
        t = mink.FrameTask(site, "site", position_cost=pos, orientation_cost=ori,
                           gain=float(rng.uniform(0.2, 1.0)))  # fmt: skip
        t.set_target(random_pose(rng, cfg, site, float(rng.uniform(0.0, 1.5))))
        tasks.append(t)
    posture = mink.PostureTask(model(), cost=1e-2, gain=float(rng.uniform(0.2, 1.0)))
    posture.set_target(random_q(rng))
    return [*tasks, posture]


def _limits() -> list[mink.Limit]:
    vmax = {n: 1.0 + 0.1 * i for i, n in enumerate(joint_names())}
    return [mink.ConfigurationLimit(model(), gain=0.9), mink.VelocityLimit(model(), vmax)]


def _fast_problem(stack: StrictIK, cfg: mink.Configuration) -> object:
    """The stack's problem from its compiled rows (the second call on one MjData on)."""
    for _ in range(2):
        stack._check_limits(cfg, safety_break=False)
        problem = stack._fill(cfg, DT)
    assert isinstance(stack._fast[1], FastRows)
    return problem


def _close(fast: np.ndarray, ref: np.ndarray) -> bool:
    return bool(np.all(np.abs(fast - ref) <= MINK_ROWS_RELATIVE * (1.0 + np.abs(ref).max())))


def _check_rows(stack: StrictIK, cfg: mink.Configuration, problem: object) -> None:
    """Each task's and limit's block of ``problem`` against mink's own calls."""
    frame = stack._frame
    A, b = problem.stacked.A, problem.stacked.lb
    for t, task in enumerate(stack._tasks):
        kept = np.flatnonzero(task.cost > 0.0)
        sl = frame._soft[t]
        assert np.array_equal(b[sl], (-task.gain * task.compute_error(cfg))[kept])
        assert _close(A[sl], task.compute_jacobian(cfg)[kept])
    for k, limit in enumerate(stack.limits):
        c = limit.compute_qp_inequalities(cfg, DT)
        sl = frame._hard[k]
        assert np.array_equal(problem.hard.A[sl], c.G)
        assert np.array_equal(problem.hard.ub[sl], c.h)
        assert np.all(problem.hard.lb[sl] == -np.inf)


@pytest.mark.parametrize("seed", range(8))
def test_fast_rows_are_minks_on_random_states(seed: int) -> None:
    """On random configurations and targets the compiled rows equal mink's (errors and limits
    bit for bit, Jacobians within MINK_ROWS_RELATIVE), the problem object kept between calls."""
    rng = np.random.default_rng(seed)
    cfg = configuration(random_q(rng))
    tasks = _tasks(rng, cfg)
    stack = StrictIK([tasks[:1], tasks[1:3], tasks[3:]], limits=_limits())
    problem = _fast_problem(stack, cfg)
    for _ in range(5):
        cfg.update(random_q(rng))
        for task in tasks[:3]:
            task.set_target(random_pose(rng, cfg, task.frame_name, float(rng.uniform(0, 2))))
            task.gain = float(rng.uniform(0.1, 1.0))
        stack._check_limits(cfg, safety_break=False)
        again = stack._fill(cfg, DT)
        assert again is problem and again.stacked is not None
        _check_rows(stack, cfg, again)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-6, 1e-3, np.pi - 1e-6, np.pi])
def test_fast_rows_follow_minks_small_and_large_angle_branches(angle: float) -> None:
    """A target at the frame's pose rotated by ``angle`` (the SE(3) log's and its Jacobian's
    series branches near 0, the wrap near π) gives mink's error and Jacobian."""
    rng = np.random.default_rng(3)
    cfg = configuration(random_q(rng))
    task = mink.FrameTask("left_tool", "site", position_cost=1.0, orientation_cost=1.0)
    axis = rng.standard_normal(3)
    twist = np.concatenate([1e-3 * rng.standard_normal(3), angle * axis / np.linalg.norm(axis)])
    task.set_target(cfg.get_transform_frame_to_world("left_tool", "site") @ mink.SE3.exp(twist))
    stack = StrictIK([[task]], limits=[])
    _check_rows(stack, cfg, _fast_problem(stack, cfg))


def test_uncovered_tasks_and_limits_keep_minks_rows_in_the_same_buffers() -> None:
    """A subclass of FrameTask, an AxisAlignTask and a collision limit go through mink's
    calls, beside the compiled rows, and the whole problem equals mink's path's."""

    class MyFrameTask(mink.FrameTask):
        pass

    rng = np.random.default_rng(5)
    m = model()
    cfg = configuration(random_q(rng))
    mine = MyFrameTask("right_tool", "site", position_cost=1.0, orientation_cost=1.0)
    mine.set_target(random_pose(rng, cfg, "right_tool", 0.2))
    align = mink.AxisAlignTask("left_tool", "site", axis=(0.0, 0.0, 1.0), cost=1.0)
    align.set_target(np.array([0.0, 0.3, -1.0]))
    tasks = _tasks(rng, cfg)
    geoms = [m.geom(g).name for g in range(m.ngeom) if m.geom(g).name]
    limits = _limits()
    if len(geoms) >= 2:
        limits.append(mink.CollisionAvoidanceLimit(m, [([geoms[0]], [geoms[-1]])],
                                                   collision_detection_distance=10.0))  # fmt: skip
    levels = [[align, tasks[0]], [mine], tasks[1:]]
    fast = StrictIK(levels, limits=limits)
    problem = _fast_problem(fast, cfg)
    kinds = [k for k, _ in fast._fast[1]._soft]
    assert kinds == ["mink", "frame", "mink", "frame", "frame", "posture"]
    ref = StrictIK(levels, limits=limits)
    ref._fast = (cfg.data, None)  # mink's path on every call
    ref._check_limits(cfg, safety_break=False)
    expect = ref._fill(cfg, DT)
    assert expect.hard.m == problem.hard.m and expect.stacked.m == problem.stacked.m
    assert np.array_equal(problem.stacked.lb, expect.stacked.lb)
    assert _close(problem.stacked.A, expect.stacked.A)
    assert np.array_equal(problem.hard.A, expect.hard.A)
    assert np.array_equal(problem.hard.ub, expect.hard.ub)


def test_a_cost_mask_change_lays_the_rows_out_again() -> None:
    """Zeroing a frame task's orientation cost between calls drops its rows, as mink's path."""
    rng = np.random.default_rng(7)
    cfg = configuration(random_q(rng))
    tasks = _tasks(rng, cfg)
    stack = StrictIK([tasks[:2], tasks[2:]], limits=_limits())
    before = _fast_problem(stack, cfg)
    tasks[0].set_orientation_cost(0.0)
    stack._check_limits(cfg, safety_break=False)
    after = stack._fill(cfg, DT)
    assert after is not before and after.stacked.m == before.stacked.m - 3
    _check_rows(stack, cfg, after)


def test_the_kernels_limit_check_raises_as_minks() -> None:
    """Outside a joint's range the compiled path runs mink's check: NotWithinConfigurationLimits
    with ``safety_break``, a debug log line without."""
    rng = np.random.default_rng(11)
    cfg = configuration(random_q(rng))
    stack = StrictIK([_tasks(rng, cfg)], limits=_limits())
    stack.solve(cfg, DT)
    stack.solve(cfg, DT)  # the compiled rows from here on
    assert isinstance(stack._fast[1], FastRows)
    q = cfg.q
    q[2] = model().jnt_range[2, 1] + 1e-3
    cfg.update(q)
    with pytest.raises(mink.NotWithinConfigurationLimits):
        stack.solve(cfg, DT, safety_break=True)
    logger = logging.getLogger("mink")
    seen: list[str] = []
    handler = logging.Handler()
    handler.emit = lambda record: seen.append(record.getMessage())  # type: ignore[method-assign]
    logger.addHandler(handler)
    level = logger.level
    logger.setLevel(logging.DEBUG)
    try:
        stack.solve(cfg, DT, safety_break=False)
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)
    assert any("outside of its limits" in s for s in seen)


def test_strict_answers_match_minks_path_in_a_closed_loop() -> None:
    """Over a closed loop the compiled rows' strict answers equal mink's path's, step by step."""
    rng = np.random.default_rng(13)
    cfg = configuration(random_q(rng, 0.5))
    tasks = _tasks(rng, cfg)
    levels = [tasks[:1], tasks[1:3], tasks[3:]]
    fast, ref = StrictIK(levels, limits=_limits()), StrictIK(levels, limits=_limits())
    for k in range(40):
        if k == 1:
            ref._fast = (cfg.data, None)
        a, b = fast.solve(cfg, DT), ref.solve(cfg, DT)
        assert a.ok and b.ok
        np.testing.assert_allclose(a.v, b.v, rtol=0, atol=1e-9)
        cfg.integrate_inplace(a.v, DT)
    assert isinstance(fast._fast[1], FastRows)


def test_a_posture_between_frame_tasks_reads_its_own_gain() -> None:
    """A posture listed before some frame tasks gets its own α, not a frame task's."""
    rng = np.random.default_rng(17)
    cfg = configuration(random_q(rng))
    frames, posture = _tasks(rng, cfg)[:3], _tasks(rng, cfg)[3]
    posture.gain, frames[0].gain = 0.25, 0.75
    stack = StrictIK([[frames[0]], [posture], frames[1:]], limits=_limits())
    _check_rows(stack, cfg, _fast_problem(stack, cfg))


@pytest.mark.parametrize(("detection", "minimum"), [(10.0, 0.01), (10.0, 5.0), (0.05, 0.01),
                                                    (1e-6, 0.01)])  # fmt: skip
def test_collision_rows_are_minks(detection: float, minimum: float) -> None:
    """The tool-clearance spheres' CollisionAvoidanceLimit rows (within the detection distance,
    nearer than the minimum one, beyond detection: h = ∞) equal mink's, on random
    configurations."""
    from taskstack.presets.dual_arm import dual_iiwa_model

    m = dual_iiwa_model(0.3)
    rng = np.random.default_rng(19)
    cfg = mink.Configuration(m)
    cfg.update(random_q(rng))
    limit = mink.CollisionAvoidanceLimit(m, [(["left_clearance"], ["right_clearance"])],
                                         minimum_distance_from_collisions=minimum,
                                         collision_detection_distance=detection,
                                         bound_relaxation=0.02)  # fmt: skip
    task = mink.PostureTask(m, cost=1.0)
    task.set_target(random_q(rng))
    stack = StrictIK([[task]], limits=[limit, mink.ConfigurationLimit(m)])
    problem = _fast_problem(stack, cfg)
    assert [k for k, _ in stack._fast[1]._hard] == ["collision", "config"]
    for _ in range(10):
        cfg.update(random_q(rng))
        stack._check_limits(cfg, safety_break=False)
        assert stack._fill(cfg, DT) is problem
        c = limit.compute_qp_inequalities(cfg, DT)
        sl = stack._frame._hard[0]
        assert np.array_equal(problem.hard.ub[sl], c.h)
        assert _close(problem.hard.A[sl], c.G)


FRAMES = [("right_link7", "body"), ("right_link6_g1", "geom"), (5, "body")]


@pytest.mark.parametrize(("name", "frame_type"), FRAMES)
def test_body_and_geom_frames_read_their_own_poses(name: str | int, frame_type: str) -> None:
    """Frame tasks on a body or a geom (by name or id) give mink's rows, as on a site."""
    rng = np.random.default_rng(23)
    cfg = configuration(random_q(rng))
    task = mink.FrameTask(name, frame_type, position_cost=1.0, orientation_cost=0.5, gain=0.6)
    pose = cfg.get_transform_frame_to_world(name, frame_type)
    task.set_target(pose @ mink.SE3.exp(0.3 * rng.standard_normal(6)))
    stack = StrictIK([[task]], limits=_limits())
    _check_rows(stack, cfg, _fast_problem(stack, cfg))
    assert [k for k, _ in stack._fast[1]._soft] == ["frame"]


def test_the_numpy_reference_switch_keeps_minks_path() -> None:
    """With the solver's kernels off (``TASKSTACK_KERNELS=numpy``) every row is mink's."""
    rng = np.random.default_rng(29)
    cfg = configuration(random_q(rng))
    stack = StrictIK([_tasks(rng, cfg)], limits=_limits())
    kernels.set_enabled(False)
    for _ in range(3):
        assert stack._rows_for(cfg) is None
