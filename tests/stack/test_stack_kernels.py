"""The compiled fill (tasks/stack/kernels.py) against the tasks' numpy reference."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.presets import list_presets, load_preset
from taskstack.server.sim.session import Session
from taskstack.stack import collision
from taskstack.stack.build import compile_stack
from taskstack.stack.context import StackState
from taskstack.tolerances import STACK_KERNEL_ROWS


def _arrays(p: HierarchicalProblem) -> dict[str, np.ndarray]:
    assert p.stacked is not None and p.x_lb is not None and p.x_ub is not None
    return {"x_lb": p.x_lb, "x_ub": p.x_ub, "hard.A": p.hard.A, "hard.lb": p.hard.lb,
            "hard.ub": p.hard.ub, "A": p.stacked.A, "lb": p.stacked.lb,
            "ub": p.stacked.ub}  # fmt: skip


def _assert_close(ref: HierarchicalProblem, fast: HierarchicalProblem, where: str) -> None:
    for name, (a, b) in {k: (v, _arrays(fast)[k]) for k, v in _arrays(ref).items()}.items():
        assert a.shape == b.shape, (where, name)
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        if name.startswith("x_"):  # the bounds: no BLAS anywhere, bit for bit
            assert same.all(), (where, name)
        else:
            with np.errstate(invalid="ignore"):
                err = np.where(same, 0.0, np.abs(a - b))
            assert float(err.max(initial=0.0)) <= STACK_KERNEL_ROWS, (where, name)


def test_recorded_dual_arm_run_fills_the_same_problems() -> None:
    """Along a closed-loop dual-arm run the compiled and the numpy fill write the same rows."""
    preset = load_preset("dual_arm_assembly")
    run = Session(preset, capacity=1)
    ref = compile_stack(preset.stack, preset.make_robot(), compiled=False)
    fast = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    for k in range(400):
        q, _ = run.read_state()
        state = StackState(q, run.qdot_prev, dict(run.progress), run.t)
        _assert_close(ref.fill(state), fast.fill(state), f"step {k}")
        run.step()


@pytest.mark.parametrize("name", list_presets())
def test_random_states_fill_the_same_problems(name: str) -> None:
    """At random states (joints past their limits, fast previous commands, any progress) every
    preset's compiled fill matches its numpy fill."""
    preset = load_preset(name)
    robot_ref, robot_fast = preset.make_robot(), preset.make_robot()
    ref = compile_stack(preset.stack, robot_ref, compiled=False)
    fast = compile_stack(preset.stack, robot_fast, compiled=True)
    rng = np.random.default_rng(7)
    for k in range(50):
        q = robot_ref.random_configuration(rng, margin=-0.2)  # some joints outside the range
        qdot = rng.uniform(-2.0, 2.0, robot_ref.nv)
        s = {v: float(rng.uniform(-0.1, 1.1)) for v in ref.layout.extra}
        state = StackState(q, qdot, s, float(rng.uniform(0.0, 20.0)))
        _assert_close(ref.fill(state), fast.fill(state), f"{name} state {k}")


def test_collision_row_below_the_zero_distance_uses_the_fallback_normal(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Below the zero distance (here raised past the tools' distance) the compiled collision
    row is the numpy row of the fallback normal."""
    monkeypatch.setattr(collision, "ZERO_DISTANCE", 10.0)  # [m] every distance is "zero"
    preset = load_preset("dual_arm_assembly")
    ref = compile_stack(preset.stack, preset.make_robot(), compiled=False)
    fast = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    state = preset.initial_state_for(ref.robot)
    a, b = ref.fill(state), fast.fill(state)
    _assert_close(a, b, "zero distance")
    task = next(t for lvl in ref.levels for t in lvl.tasks if t.name == "tool_clearance")
    assert isinstance(task, collision.CollisionAvoidanceTask)
    robot = ref.robot
    jacobians = robot.frame_jacobian(task.fb)[:3] - robot.frame_jacobian(task.fa)[:3]
    row = [t.name for lvl in ref.levels for t in lvl.tasks for _ in range(t.m)].index(task.name)
    assert b.stacked is not None
    np.testing.assert_allclose(b.stacked.A[row, : robot.nv], task.zero_distance_normal @ jacobians,
                               rtol=0.0, atol=STACK_KERNEL_ROWS)  # fmt: skip
