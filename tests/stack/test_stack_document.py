"""Stack documents: validation errors name the field; JSON and YAML load; building."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from pydantic import ValidationError
from taskstack.robot import models
from taskstack.robot.robot import Robot
from taskstack.stack import StackDocument, StackState, build_problem, compile_stack

ROBOT = Robot.from_mjcf(models.iiwa_path())

BASE: dict = {
    "name": "test",
    "variables": ["s"],
    "solver": {"method": "wlp", "regularization": "l1", "ts": 0.005, "rate_bound": 1.0},
    "levels": [
        {"name": "hard", "tasks": [{"name": "vel", "type": "joint_velocity_limit"}]},
        {
            "name": "one",
            "gamma": 10.0,
            "tasks": [
                {
                    "name": "reach",
                    "type": "frame_position",
                    "frame": "flange",
                    "target": [0.4, 0.0, 0.6],
                    "gain": 2.0,
                },
                {
                    "name": "vz",
                    "type": "frame_linear_velocity",
                    "frame": "tool",
                    "axes": "z",
                    "target": [0.0],
                },
            ],
        },
        {
            "name": "two",
            "tasks": [
                {
                    "name": "path",
                    "type": "path_following",
                    "frame": "flange",
                    "progress": "s",
                    "start": [0.4, 0.0, 0.6],
                    "end": [0.5, 0.1, 0.6],
                },
                {"name": "rate", "type": "progress_rate", "progress": "s", "rate": 0.5},
            ],
        },
    ],
}


def doc_with(path: tuple, value: object) -> dict:
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


def error_of(data: dict, robot: Robot | None = None) -> tuple[str, str]:
    """``(dotted location, message)`` of the first validation error."""
    with pytest.raises(ValidationError) as info:
        StackDocument.parse(data, robot)
    err = info.value.errors()[0]
    return ".".join(str(p) for p in err["loc"]), err["msg"]


def test_base_document_is_valid() -> None:
    doc = StackDocument.parse(BASE, ROBOT)
    assert doc.progress_variables() == ("s",)
    assert [lvl.name for lvl in doc.relaxable_levels] == ["one", "two"]


def test_unknown_task_type_names_the_tag() -> None:
    loc, msg = error_of(doc_with(("levels", 1, "tasks", 0, "type"), "frame_pose"))
    assert loc == "levels.1.tasks.0"
    assert "frame_pose" in msg and "frame_position" in msg


def test_unknown_frame_names_the_field() -> None:
    data = doc_with(("levels", 1, "tasks", 0, "frame"), "flang")
    loc, msg = error_of(data, ROBOT)
    assert loc == "levels.1.tasks.0.frame_position.frame"
    assert "'flang'" in msg and "did you mean 'flange'" in msg
    StackDocument.parse(data)  # without a robot, frames are not checked ...
    with pytest.raises(ValidationError, match="flang"):
        compile_stack(StackDocument.parse(data), ROBOT)  # ... but building checks them


def test_unknown_joint_names_the_field() -> None:
    data = doc_with(("levels", 0, "tasks", 0, "joints"), ["joint1", "joint8"])
    loc, msg = error_of(data, ROBOT)
    assert loc == "levels.0.tasks.0.joint_velocity_limit.joints.1"
    assert "joint8" in msg


def test_negative_gain_names_the_field() -> None:
    loc, msg = error_of(doc_with(("levels", 1, "tasks", 0, "gain"), -1.0))
    assert loc == "levels.1.tasks.0.frame_position.gain"
    assert "greater than or equal to 0" in msg


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (("levels", 1, "tasks", 0, "target"), [0.4, 0.0], "levels.1.tasks.0.frame_position.target"),
        (("levels", 2, "tasks", 0, "start"), [1, 2, 3, 4], "levels.2.tasks.0.path_following.start"),
        # 1 axis, 2 values
        (
            ("levels", 1, "tasks", 1, "target"),
            [0.0, 1.0],
            "levels.1.tasks.1.frame_linear_velocity.target",
        ),
        # 7 joints, 2 values
        (
            ("levels", 0, "tasks", 0, "limit"),
            [1.0, 1.0],
            "levels.0.tasks.0.joint_velocity_limit.limit",
        ),
    ],
)
def test_wrong_vector_length_names_the_field(path: tuple, value: object, field: str) -> None:
    loc, msg = error_of(doc_with(path, value), ROBOT)
    assert loc == field
    assert "expected" in msg and f"got {len(value)}" in msg  # type: ignore[arg-type]


def test_other_errors_name_their_field() -> None:
    assert error_of(doc_with(("solver", "method"), "lexls"))[0] == "solver.method"
    assert error_of(doc_with(("solver", "regularization"), "l3"))[0] == "solver.regularization"
    assert error_of(doc_with(("solver", "ts"), 0.0))[0] == "solver.ts"
    assert error_of(doc_with(("levels", 1, "gamma"), -2.0))[0] == "levels.1.gamma"
    msg = error_of(doc_with(("levels", 2, "tasks", 1, "progress"), "s2"))[1]
    assert "levels.2.tasks.1.progress" in msg and "s2" in msg
    msg = error_of(doc_with(("levels", 2, "tasks", 1, "name"), "reach"))[1]
    assert "duplicate task name 'reach'" in msg
    assert error_of(doc_with(("levels", 1, "tasks", 0, "colour"), "red"))[0].endswith("colour")
    assert error_of(doc_with(("levels",), []))[0] == "levels"


def test_json_and_yaml_round_trip() -> None:
    doc = StackDocument.parse(BASE)
    assert StackDocument.from_json(json.dumps(BASE)) == doc
    assert StackDocument.from_json(doc.model_dump_json()) == doc
    assert StackDocument.from_yaml(doc.to_yaml()) == doc


def test_load_from_files(tmp_path) -> None:
    (tmp_path / "s.json").write_text(json.dumps(BASE))
    (tmp_path / "s.yaml").write_text(StackDocument.parse(BASE).to_yaml())
    assert StackDocument.load(tmp_path / "s.json") == StackDocument.load(tmp_path / "s.yaml")


def test_build_layout_levels_and_rate_bound() -> None:
    compiled = compile_stack(StackDocument.parse(BASE), ROBOT)
    assert compiled.layout.n == 8 and compiled.layout.index("s") == 7
    state = StackState(np.full(7, 0.2), np.full(7, 0.1), {"s": 0.3})
    problem = compiled.problem(state)
    assert problem.n == 8
    assert problem.level_names == ["one", "two"]
    assert [lvl.gamma for lvl in problem.levels] == [10.0, None]
    assert problem.hard.m == 7 + 7  # velocity limits + the solver's rate bound
    hard_labels, level_labels = compiled.row_labels()
    assert hard_labels[7] == "rate_bound[joint1]" and len(level_labels[1]) == 4
    # the rate bound rows: 0.1 ± 1.0·Ts
    np.testing.assert_allclose(problem.hard.lb[7:], 0.1 - 0.005)
    np.testing.assert_allclose(problem.hard.ub[7:], 0.1 + 0.005)
    one_shot = build_problem(StackDocument.parse(BASE), ROBOT, state)
    np.testing.assert_array_equal(one_shot.levels[1].rows.A, problem.levels[1].rows.A)


def test_unknown_progress_value_in_state() -> None:
    compiled = compile_stack(StackDocument.parse(BASE), ROBOT)
    with pytest.raises(KeyError, match="s_left"):
        compiled.problem(StackState(np.zeros(7), None, {"s_left": 0.0}))
