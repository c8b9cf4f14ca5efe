"""The fused fill (tasks/stack/fused.py) against the per-task kernels and the numpy reference."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.presets import list_presets, load_preset
from taskstack.server.sim.session import Session
from taskstack.stack import edits, kernels
from taskstack.stack import fused as fused_fill
from taskstack.stack.build import CompiledStack, compile_stack
from taskstack.stack.context import StackState, UnknownVariableError
from taskstack.stack.document import StackDocument
from taskstack.stack.fused import FRAME_SLOTS
from taskstack.stack.progress_rate import ProgressRateTask


def _per_task(stack: CompiledStack) -> CompiledStack:
    """The same stack filled task by task through the per-task kernels (no fused call)."""
    stack._fused = None
    return stack


def _arrays(stack: CompiledStack, p: HierarchicalProblem) -> list[np.ndarray]:
    assert p.stacked is not None and p.x_lb is not None and p.x_ub is not None
    return [a.copy() for a in (p.x_lb, p.x_ub, *p.stacked, *p.hard, stack._bound_lo,
                               stack._bound_hi)]  # fmt: skip


def _assert_same(a: CompiledStack, b: CompiledStack, state: StackState, where: str) -> None:
    for x, y in zip(_arrays(a, a.fill(state)), _arrays(b, b.fill(state)), strict=True):
        assert x.shape == y.shape, where
        assert np.array_equal(x, y, equal_nan=True), where
        assert np.array_equal(np.signbit(x), np.signbit(y)), where  # −0.0 stays −0.0


def test_recorded_dual_arm_run_is_the_per_task_fill_bit_for_bit() -> None:
    """Along a closed-loop dual-arm run the fused fill writes exactly the per-task kernels' bits,
    every soft task and every bound task in the one call."""
    preset = load_preset("dual_arm_assembly")
    run = Session(preset, capacity=1)
    fused = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    assert fused._fused is not None and not fused._fused.rest
    tasks = _per_task(compile_stack(preset.stack, preset.make_robot(), compiled=True))
    for k in range(300):
        q, _ = run.read_state()
        state = StackState(q, run.qdot_prev, dict(run.progress), run.t)
        _assert_same(tasks, fused, state, f"step {k}")
        run.step()


@pytest.mark.parametrize("name", list_presets())
def test_random_states_of_every_preset_fill_the_same_bits(name: str) -> None:
    """At random states (joints past their limits, fast previous commands, any progress and
    time) every preset's fused fill is its per-task fill, bit for bit."""
    preset = load_preset(name)
    fused = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    tasks = _per_task(compile_stack(preset.stack, preset.make_robot(), compiled=True))
    rng = np.random.default_rng(11)
    for k in range(40):
        q = fused.robot.random_configuration(rng, margin=-0.2)
        qdot = rng.uniform(-2.0, 2.0, fused.robot.nv)
        s = {v: float(rng.uniform(-0.1, 1.1)) for v in fused.layout.extra}
        _assert_same(tasks, fused, StackState(q, qdot, s, float(rng.uniform(0.0, 20.0))),
                     f"{name} state {k}")  # fmt: skip


def _dual_arm_doc(change: dict) -> tuple[StackDocument, StackState]:
    preset = load_preset("dual_arm_assembly")
    data = preset.stack.model_dump(mode="python")
    for level in data["levels"]:
        for task in level["tasks"]:
            task.update(change.get(task["type"], {}))
    return StackDocument.model_validate(data), preset.initial_state_for(preset.make_robot())


@pytest.mark.parametrize("rate", [0.0, 0.3, -0.2])
def test_progress_rate_reverses_at_half_period_as_its_numpy_rows(rate: float) -> None:
    """A progress rate with a period writes +rate before and −rate after each half period (a
    zero rate stays +0.0), as ProgressRateTask.compute_rows does."""
    doc, state = _dual_arm_doc({"progress_rate": {"rate": rate, "period": 0.7}})
    preset = load_preset("dual_arm_assembly")
    fused = compile_stack(doc, preset.make_robot(), compiled=True)
    ref = compile_stack(doc, preset.make_robot(), compiled=False)
    tasks = [t for lvl in fused.levels for t in lvl.tasks if isinstance(t, ProgressRateTask)]
    assert tasks
    for t in np.linspace(0.0, 2.1, 31):
        at = StackState(state.q, state.qdot_prev, state.s, float(t))
        _assert_same(ref, fused, at, f"t = {t}")


def test_an_edited_limit_is_in_the_next_compiled_stacks_bounds() -> None:
    """A live edit of a bound task's limit reaches the fused bounds (tables are per compile)."""
    preset = load_preset("dual_arm_assembly")
    task = next(t for t in preset.stack.levels[0].tasks if t.type == "joint_velocity_limit")
    doc = edits.patch_task(preset.stack, task.name, parameters={"limit": 0.002})
    robot = preset.make_robot()
    before = compile_stack(preset.stack, robot, compiled=True)
    after = compile_stack(doc, robot, compiled=True)
    state = preset.initial_state_for(robot)
    before.fill(state)
    p = after.fill(state)
    assert p.x_ub is not None and before._filled.x_ub is not None
    assert float(p.x_ub[: robot.nv].max()) <= 0.002 < float(before._filled.x_ub[: robot.nv].max())
    _assert_same(compile_stack(doc, preset.make_robot(), compiled=False), after, state, "edit")


def test_tasks_the_kernel_lacks_keep_their_writers() -> None:
    """Local-axes velocity tasks are left to their own writers beside the fused ones, with the
    same rows as the numpy reference."""
    doc, state = _dual_arm_doc({"frame_angular_velocity": {"reference": "local"}})
    preset = load_preset("dual_arm_assembly")
    fused = compile_stack(doc, preset.make_robot(), compiled=True)
    assert fused._fused is not None
    assert {type(t).__name__ for t in fused._fused.rest} == {"FrameAngularVelocityTask"}
    ref = compile_stack(doc, preset.make_robot(), compiled=False)
    p_ref, p_fused = ref.fill(state), fused.fill(state)
    assert p_ref.stacked is not None and p_fused.stacked is not None
    for a, b in zip(p_ref.stacked, p_fused.stacked, strict=True):
        np.testing.assert_allclose(b, a, rtol=0.0, atol=1e-12)


def test_frames_beyond_the_slots_keep_their_writers() -> None:
    """A stack whose tasks read more frames than the kernel's slots fills the rest per task."""
    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    data = preset.stack.model_dump(mode="python")
    names = robot.frame_names
    extra = [f for f in names if "link" in f and names.count(f) == 1][: FRAME_SLOTS + 1]
    data["levels"][-1]["tasks"] += [
        {
            "type": "frame_linear_velocity",
            "name": f"still_{i}",
            "frame": f,
            "axes": "z",
            "target": [0.0],
        }
        for i, f in enumerate(extra)
    ]
    doc = StackDocument.model_validate(data)
    fused = compile_stack(doc, robot, compiled=True)
    assert fused._fused is not None and fused._fused.rest
    state = preset.initial_state_for(robot)
    _assert_same(_per_task(compile_stack(doc, preset.make_robot(), compiled=True)), fused, state,
                 "frames")  # fmt: skip


def test_fused_fill_checks_the_state_as_the_context_does() -> None:
    """A wrong-length previous command or an undeclared progress variable is refused by name."""
    preset = load_preset("dual_arm_assembly")
    stack = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    state = preset.initial_state_for(stack.robot)
    with pytest.raises(ValueError, match="qdot_prev has shape"):
        stack.fill(StackState(state.q, np.zeros(stack.robot.nv + 1), state.s, 0.0))
    with pytest.raises(UnknownVariableError, match="nope"):
        stack.fill(StackState(state.q, None, {"nope": 0.5}, 0.0))


def test_a_task_changed_in_place_is_read_again_on_refresh() -> None:
    """The fused tables copy the tasks' parameters at compile; refresh reads them again."""
    preset = load_preset("dual_arm_assembly")
    stack = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    task = next(t for t in stack.hard.tasks if type(t).__name__ == "JointVelocityLimitTask")
    state = StackState(preset.initial_state_for(stack.robot).q, None, {}, 0.0)
    before = float(stack.fill(state).x_ub[int(task.iv[0])])  # type: ignore[index]
    task.limit[0] = 1e-3
    assert float(stack.fill(state).x_ub[int(task.iv[0])]) == before  # type: ignore[index]
    stack.refresh()
    assert float(stack.fill(state).x_ub[int(task.iv[0])]) == 1e-3  # type: ignore[index]


def test_frame_jacobians_are_pinocchios_to_the_bit() -> None:
    """The kernel's frame Jacobians (from the joint Jacobians) are getFrameJacobian's bits at
    random configurations, on every frame the dual arm's tasks read."""
    preset = load_preset("dual_arm_assembly")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot, compiled=True)
    assert stack._fused is not None and stack._fused.own_jacobians
    frames = stack._fused.frames
    rng = np.random.default_rng(3)
    for _ in range(200):
        robot.update(robot.random_configuration(rng, margin=-0.2))
        out = np.zeros((len(frames), 6, robot.nv))
        positions = [robot.frame_position_view(f) for f in frames]
        positions += [positions[0]] * (FRAME_SLOTS - len(positions))
        kernels.frame_jacobians(robot.joint_jacobians_view(), stack._fused._support, *positions,
                                out)  # fmt: skip
        for k, fid in enumerate(frames):
            assert np.array_equal(out[k], robot.frame_jacobian(fid)), fid


def test_pinocchios_jacobians_copied_in_fill_the_same_bits(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Where the kernel's Jacobians would not be Pinocchio's bits, the fill copies Pinocchio's
    and writes the same rows."""
    preset = load_preset("dual_arm_assembly")
    own = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    monkeypatch.setattr(fused_fill, "_kernel_writes_pinocchio_jacobians", lambda *_: False)
    copied = compile_stack(preset.stack, preset.make_robot(), compiled=True)
    assert copied._fused is not None and not copied._fused.own_jacobians
    rng = np.random.default_rng(5)
    for k in range(30):
        q = own.robot.random_configuration(rng, margin=-0.2)
        s = {v: float(rng.uniform(0.0, 1.0)) for v in own.layout.extra}
        _assert_same(own, copied, StackState(q, None, s, 0.1 * k), f"state {k}")


def test_a_session_calls_the_stack_kernels_with_warm_ups_signatures_only() -> None:
    """After the stack kernels' ``warm_up``, a dual-arm session's steps add no signature to
    them (another would be a compile in the middle of the loop)."""
    code = (
        "from taskstack.presets import load_preset\n"
        "from taskstack.server.sim.session import Session\n"
        "from taskstack.stack import _row_kernels as rk, kernels\n"
        "kernels.warm_up()\nall_ = (rk.stack_fill, rk.frame_jacobians)\n"
        "warm = [len(k.signatures) for k in all_]\n"
        "Session(load_preset('dual_arm_assembly'), capacity=1).run(60)\n"
        "print(warm == [len(k.signatures) for k in all_], set(warm))"
    )
    env = {**os.environ, "TASKSTACK_KERNELS": "numba"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=300, env=env)  # fmt: skip
    assert done.stdout.split()[-2:] == ["True", "{1}"], done.stdout
