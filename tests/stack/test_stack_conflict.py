"""Inverted bounds are refused when a document is read, naming the field and the joint."""

from __future__ import annotations

import pytest
from pydantic import ValidationError
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.stack import StackDocument
from taskstack.stack.edits import validation_errors
from taskstack.stack.limit import number

ROBOT = Robot.from_mjcf(models.iiwa_path())


def _errors(task: dict, solver: dict | None = None) -> list[tuple[str, str]]:
    data = {"levels": [{"name": "hard", "tasks": [task]}], "solver": solver or {}}
    with pytest.raises(ValidationError) as err:
        StackDocument.parse(data, ROBOT)
    return validation_errors(err.value)


def test_inverted_joint_limit_names_the_joint_and_field() -> None:
    """lower 1.5 > upper 1.0 on joint4 (lists): refused at ``upper.3`` with the joint named."""
    lower, upper = [0.0] * 7, [1.0] * 7
    lower[3] = 1.5
    task = {"name": "position_limits", "type": "joint_position_limit", "lower": lower,
            "upper": upper}  # fmt: skip
    ((field, msg),) = _errors(task)
    assert field == "levels.0.tasks.0.joint_position_limit.upper.3"
    assert msg == "position_limits[joint4]: lower 1.5 > upper 1.0"


def test_scalar_limit_above_the_robot_default_is_refused() -> None:
    """A lower bound alone above the robot's upper limit crosses it on the first joint."""
    task = {"name": "pl", "type": "joint_position_limit", "joints": ["joint2"], "lower": 5.0}
    ((field, msg),) = _errors(task)
    assert field.endswith("joint_position_limit.lower")
    assert msg.startswith("pl[joint2]: lower 5.0 > upper ")


@pytest.mark.parametrize(
    ("task", "solver", "field"),
    [
        ({"name": "acc", "type": "joint_acceleration_limit", "limit": 0.0}, None, "limit"),
        ({"name": "v", "type": "joint_velocity_limit"}, {"rate_bound": 0.0}, "solver.rate_bound"),
        ({"name": "v", "type": "joint_velocity_limit"}, {"rate_bound": -5.0}, "solver.rate_bound"),
    ],
)
def test_a_rate_bound_that_is_not_positive_is_refused(task, solver, field) -> None:
    """A zero or negative rate would hold the joints at their last velocity for good."""
    errors = _errors(task, solver)
    assert any(field in f for f, _ in errors), errors


def test_numbers_in_messages_keep_a_decimal_point() -> None:
    """1.0 is written 1.0, six significant digits otherwise."""
    assert (number(1.0), number(1.5), number(2.96705972839036)) == ("1.0", "1.5", "2.96706")
