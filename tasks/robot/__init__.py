"""Robot models and kinematics: :class:`Robot` over Pinocchio, MJCF scenes in ``models/``."""

from taskstack.robot.models import (
    ACCELERATION_LIMIT,
    VELOCITY_LIMIT,
    dual_iiwa_path,
    iiwa_path,
    model_path,
)
from taskstack.robot.robot import Robot, UnknownFrameError, UnknownJointError

__all__ = [
    "ACCELERATION_LIMIT",
    "VELOCITY_LIMIT",
    "Robot",
    "UnknownFrameError",
    "UnknownJointError",
    "dual_iiwa_path",
    "iiwa_path",
    "model_path",
]
