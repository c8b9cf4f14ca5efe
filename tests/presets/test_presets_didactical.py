"""The didactical preset: the timeline of priority switches and its stacks."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError
from taskstack.presets import Preset, list_presets, load_preset
from taskstack.stack import StackState, compile_stack

PRESET = load_preset("didactical")
ROBOT = PRESET.make_robot()


def levels_at(t: float) -> list[list[str]]:
    return [[task.name for task in lvl.tasks] for lvl in PRESET.stack_at(t).relaxable_levels]


def test_list_presets() -> None:
    assert {"dual_arm_assembly", "didactical"} <= set(list_presets())
    with pytest.raises(KeyError, match="didactical"):
        load_preset("didactic")


@pytest.mark.parametrize(
    ("t", "expected"),
    [
        (0.0, [["S1"], ["S2"], ["S3"]]),
        (0.999, [["S1"], ["S2"], ["S3"]]),
        (1.0, [["S2"], ["S1"], ["S3"]]),
        (1.5, [["S2"], ["S1"], ["S3"]]),
        (2.0, [["S1", "S2"], ["S3"]]),
        (2.9, [["S1", "S2"], ["S3"]]),
        (3.0, [["vy_zero"], ["vx_stretch"]]),
        (5.5, [["vy_zero"], ["vx_stretch"]]),
    ],
)
def test_timeline(t: float, expected: list[list[str]]) -> None:
    assert levels_at(t) == expected


def test_task_sets_are_the_letters() -> None:
    tasks = {task.name: task for lvl in PRESET.stack_at(0.0).levels for task in lvl.tasks}
    assert tasks["S1"].target == [0.2, 0.2] and tasks["S1"].axes == ("x", "y")
    assert tasks["S2"].target == [-0.1, -0.1]
    assert tasks["S3"].target == [0.0, 0.0]
    late = {task.name: task for lvl in PRESET.stack_at(4.0).levels for task in lvl.tasks}
    assert late["vy_zero"].axes == ("y",) and late["vy_zero"].target == [0.0]
    assert late["vx_stretch"].axes == ("x",) and late["vx_stretch"].target == [1.0]
    assert PRESET.duration == 5.5
    solver = PRESET.stack.solver
    assert solver.ts == 0.005 and solver.regularization == "l1"
    assert solver.rate_bound == pytest.approx(np.deg2rad(60.0))


def test_start_state() -> None:
    state = PRESET.initial_state_for(ROBOT)
    np.testing.assert_allclose(state.q, [0.5, 0.1867, -0.1323, -2.0676, 0.0312, 0.8890, -0.7033])


def test_every_segment_builds_at_random_states() -> None:
    rng = np.random.default_rng(3)
    sizes = []
    for seg in PRESET.segments:
        compiled = compile_stack(seg, ROBOT)
        for _ in range(10):
            state = StackState(ROBOT.random_configuration(rng), rng.uniform(-0.8, 0.8, 7))
            p = compiled.problem(state)
            assert p.n == 7
            assert p.hard.m == 14  # |q̇| ≤ 50 °/s and the 60 °/s² rate bound
            assert all(np.all(np.isfinite(lvl.rows.A)) for lvl in p.levels)
        sizes.append([lvl.rows.m for lvl in p.levels])
    assert sizes == [[2, 2, 2], [2, 2, 2], [4, 2], [1, 1]]


def test_timeline_must_start_at_zero_and_increase() -> None:
    data = PRESET.model_dump(mode="python")
    data["timeline"][0]["t_start"] = 0.5
    with pytest.raises(ValidationError, match=r"timeline\.0\.t_start"):
        Preset.model_validate(data)
    data["timeline"][0]["t_start"] = 0.0
    data["timeline"][2]["t_start"] = 1.0
    with pytest.raises(ValidationError, match=r"timeline\.2\.t_start"):
        Preset.model_validate(data)
