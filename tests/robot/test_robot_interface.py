"""The Robot interface: unknown names, example-robot-data robots, caching."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.robot import models
from taskstack.robot.robot import Robot, UnknownFrameError, UnknownJointError


@pytest.fixture(scope="module")
def dual() -> Robot:
    return Robot.from_mjcf(models.dual_iiwa_path())


def test_unknown_frame_is_a_clear_key_error(dual: Robot) -> None:
    """An unknown frame raises UnknownFrameError naming it and the closest site."""
    with pytest.raises(KeyError) as info:
        dual.frame_position("left_flang")
    assert isinstance(info.value, UnknownFrameError)
    assert "left_flang" in str(info.value) and "left_flange" in str(info.value)
    with pytest.raises(UnknownFrameError):
        dual.frame_jacobian("nope")


def test_unknown_joint(dual: Robot) -> None:
    """An unknown joint raises UnknownJointError naming it."""
    with pytest.raises(UnknownJointError, match="left_joint9"):
        dual.joint_velocity_index("left_joint9")


def test_wrong_q_shape(dual: Robot) -> None:
    """A configuration of the wrong size is a ValueError naming its shape."""
    with pytest.raises(ValueError, match="shape"):
        dual.update(np.zeros(7))


def test_jacobian_cache_is_invalidated_on_update(dual: Robot) -> None:
    """An update at a new q gives new, read-only Jacobians."""
    dual.update(np.zeros(15))
    J0 = dual.frame_jacobian("left_flange").copy()
    q = np.full(15, 0.4)
    dual.update(q)
    J1 = dual.frame_jacobian("left_flange")
    assert J1.shape == (6, 15)
    assert np.abs(J1 - J0).max() > 1e-3
    with pytest.raises(ValueError):
        J1[0, 0] = 1.0  # read-only: cached per update


def test_update_at_the_same_q_keeps_the_kinematics_and_a_written_q_is_not_trusted(
    dual: Robot,
) -> None:
    """The same q keeps the caches; a q written in place is recomputed."""
    q = np.full(15, 0.2)
    dual.update(q)
    J = dual.frame_jacobian("left_flange")
    dual.update(q.copy())  # the same configuration: nothing recomputed, the caches hold
    assert dual.frame_jacobian("left_flange") is J
    p0 = dual.frame_position("left_flange").copy()
    dual.q[1] += 0.3  # a caller writes robot.q in place, then updates at it
    dual.update(dual.q)
    assert not np.allclose(dual.frame_position("left_flange"), p0)
    fresh = Robot.from_mjcf(models.dual_iiwa_path())
    fresh.update(dual.q)
    np.testing.assert_allclose(dual.frame_position("left_flange"),
                               fresh.frame_position("left_flange"))  # fmt: skip


@pytest.mark.parametrize(("name", "nv", "frame"), [("panda", 9, "panda_hand"), ("ur5", 6, "tool0")])
def test_example_robot_data_loads(name: str, nv: int, frame: str) -> None:
    """Example-robot-data robots load with finite velocity limits and consistent Jacobians."""
    robot = Robot.from_example_robot_data(name)
    assert robot.nv == nv
    assert np.all(np.isfinite(robot.v_max)) and np.all(robot.v_max > 0)
    q = robot.random_configuration(np.random.default_rng(1))
    robot.update(q)
    J = robot.frame_jacobian(frame)
    assert J.shape == (6, nv)
    # the linear Jacobian predicts the finite-difference motion of the frame
    v = np.random.default_rng(2).standard_normal(nv)
    h = 1e-6
    robot.update(robot.integrate(q, v, h))
    p_plus = robot.frame_position(frame)
    robot.update(robot.integrate(q, v, -h))
    p_minus = robot.frame_position(frame)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h), J[:3] @ v, atol=1e-7)


def test_unknown_example_robot() -> None:
    """An unknown example-robot-data name is a KeyError listing the known ones."""
    with pytest.raises(KeyError, match="iiwa"):
        Robot.from_example_robot_data("iiwa")


def test_model_names() -> None:
    """Scenes load by name, and an unknown name is a KeyError."""
    assert Robot.from_model_name("iiwa").nv == 7
    with pytest.raises(KeyError, match="unknown model"):
        models.model_path("triple_iiwa")


def test_data_views_follow_every_update_and_are_read_only(dual: Robot) -> None:
    """A frame's origin view and the joint Jacobians' view show each update's kinematics and
    refuse writes."""
    origin, joints = dual.frame_position_view("left_tool"), dual.joint_jacobians_view()
    for value in (0.1, -0.3):
        dual.update(np.full(15, value))
        assert np.array_equal(origin, dual.frame_position("left_tool"))
        assert np.array_equal(joints, dual.data.J)
    with pytest.raises(ValueError):
        origin[0] = 1.0


def test_frame_support_marks_the_columns_that_move_the_frame(dual: Robot) -> None:
    """The support of a tool frame is the columns where its Jacobian can be non-zero: its arm
    and whatever carries it, none of the other arm."""
    dual.update(np.full(15, 0.2))
    support = dual.frame_support("left_tool")
    J = dual.frame_jacobian("left_tool")
    assert set(np.flatnonzero(np.abs(J).sum(axis=0))) <= set(np.flatnonzero(support))
    right = [dual.joint_velocity_index(j) for j in dual.joint_names if j.startswith("right_")]
    assert right and not support[right].any()
    assert support[dual.joint_velocity_index("left_joint1")] == 1
