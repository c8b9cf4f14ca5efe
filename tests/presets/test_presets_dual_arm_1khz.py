"""The 1 kHz dual-arm preset: the dual-arm assembly at Ts = 1 ms, solved by WLP."""

from __future__ import annotations

from taskstack.hlp.settings import Method
from taskstack.presets import load_preset
from taskstack.server.sim.headless import run_preset

BASE = load_preset("dual_arm_assembly")
KHZ = load_preset("dual_arm_assembly_1khz")


def test_it_is_the_base_preset_at_one_millisecond_with_wlp() -> None:
    """Everything but the name, description, period and method is the base preset's."""
    assert KHZ.stack.solver.ts == 0.001 and BASE.stack.solver.ts == 0.005
    assert KHZ.stack.solver.method == Method.WLP
    assert KHZ.stack.solver.regularization == BASE.stack.solver.regularization
    assert KHZ.stack.levels == BASE.stack.levels
    assert KHZ.stack.variables == BASE.stack.variables and KHZ.stack.robot == BASE.stack.robot
    assert KHZ.initial_state == BASE.initial_state and KHZ.model == BASE.model
    assert KHZ.duration == BASE.duration and KHZ.timeline == BASE.timeline
    assert KHZ.joints_actuated_optimum == BASE.joints_actuated_optimum
    assert KHZ.name == KHZ.stack.name == "dual_arm_assembly_1khz"


def test_a_headless_second_runs_one_mujoco_step_per_control_step_without_failures() -> None:
    """A second of the preset: 1000 steps of 1 ms, every one solved, the clearance kept."""
    run = run_preset(KHZ, duration=1.0)
    assert run.metrics.steps == 1000 and run.metrics.failures == 0
    assert run.metrics.progress_final["s_left"] > 0.2  # the left arm advanced (0.25/s)
    assert run.metrics.min_distance is not None and run.metrics.min_distance >= 0.3 - 1e-3  # [m]
