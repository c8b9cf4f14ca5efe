"""A moving target: the figure-eight's position and velocity, the rows it gives a frame
position task, and a target set by hand stopping it."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError
from taskstack.presets import load_preset
from taskstack.stack import StackState, compile_stack
from taskstack.stack.edits import patch_task
from taskstack.stack.target_motion import FigureEight

CENTER = np.array([0.4, 0.1, 0.4])  # [m]
H = 1e-6  # [s] central differences


def test_the_figure_starts_at_its_centre_and_closes_after_one_period() -> None:
    """At t = 0 and t = period the target is at the centre; in between it spans width ×
    height in its plane and never leaves it."""
    fig = FigureEight(width=0.2, height=0.1, period=10.0, plane="yz")
    np.testing.assert_allclose(fig.at(CENTER, 0.0)[0], CENTER, atol=1e-15)
    np.testing.assert_allclose(fig.at(CENTER, 10.0)[0], CENTER, atol=1e-12)
    pts = np.array([fig.at(CENTER, t)[0] for t in np.linspace(0.0, 10.0, 401)])
    span = pts.max(axis=0) - pts.min(axis=0)
    np.testing.assert_allclose(span, [0.0, 0.2, 0.1], atol=1e-4)


def test_the_velocity_is_the_positions_derivative() -> None:
    """``at``'s velocity matches central differences of its position."""
    fig = FigureEight(width=0.3, height=0.15, period=7.0, plane="xz")
    for t in (0.0, 1.3, 4.9):
        fd = (fig.at(CENTER, t + H)[0] - fig.at(CENTER, t - H)[0]) / (2 * H)
        np.testing.assert_allclose(fig.at(CENTER, t)[1], fd, atol=1e-8)


def test_bad_motion_fields_are_refused() -> None:
    """A period under 1 s, a negative width or an unknown field are validation errors."""
    for bad in ({"period": 0.5}, {"width": -0.1}, {"speed": 1.0}):
        with pytest.raises(ValidationError):
            FigureEight.model_validate(bad)


def test_the_rows_track_the_moving_target_with_feed_forward() -> None:
    """The reach task's rows at time t: ``−K·(p − p*(t)) + ṗ*(t)``."""
    preset = load_preset("interactive_ur5")
    robot = preset.make_robot()
    stack = compile_stack(preset.stack, robot)
    reach = next(t for lv in stack.levels for t in lv.tasks if t.name == "reach")
    assert reach.motion is not None
    q = preset.initial_state_for(robot).q
    ctx = stack.context(StackState(q, None, {}, 3.0))
    rows = reach.compute_rows(ctx)
    pos, vel = reach.motion.at(reach.target, 3.0)
    want = -reach.gain * (robot.frame_position("tool") - pos) + vel
    np.testing.assert_allclose(rows.lb, want, atol=1e-12)


def test_setting_the_target_by_hand_drops_the_motion() -> None:
    """A patch of ``target`` (a drag) drops ``motion``; a patch naming both keeps the new
    motion; other patches keep it."""
    doc = load_preset("interactive_panda").stack
    moved = patch_task(doc, "reach", parameters={"target": [0.4, 0.0, 0.4]})
    assert moved.levels[2].tasks[0].motion is None
    assert patch_task(doc, "reach", parameters={"gain": 3.0}).levels[2].tasks[0].motion
    again = patch_task(moved, "reach", parameters={"target": [0.4, 0.0, 0.4],
                                                   "motion": {"period": 20.0}})  # fmt: skip
    assert again.levels[2].tasks[0].motion == FigureEight(period=20.0)
