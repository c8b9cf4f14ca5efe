"""Shared mink objects of the adapter tests: the dual-iiwa model, states, finite differences."""

from __future__ import annotations

from functools import cache

import mink
import mujoco
import numpy as np
from taskstack.robot.models import dual_iiwa_path

DT = 0.005  # [s]
FD_STEP = 1e-6  # [rad]
FD_ATOL = 1e-6  # central differences (as tests/stack/test_stack_jacobians.py)


@cache
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(dual_iiwa_path()))


def joint_names() -> list[str]:
    m = model()
    return [m.joint(j).name for j in range(m.njnt)]


def random_q(rng: np.random.Generator, inside: float = 0.8) -> np.ndarray:
    """A configuration within ``inside`` of every joint's range."""
    m = model()
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * inside
    return rng.uniform(mid - half, mid + half)


def configuration(q: np.ndarray) -> mink.Configuration:
    cfg = mink.Configuration(model())
    cfg.update(q)
    return cfg


def random_pose(rng: np.random.Generator, cfg: mink.Configuration, site: str, size: float):
    """The site's pose moved by a random twist of magnitude ~``size``."""
    pose = cfg.get_transform_frame_to_world(site, "site")
    return pose @ mink.SE3.exp(size * rng.standard_normal(6))


def error_derivative(task: mink.Task, q: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Central difference of ``task.compute_error`` along ``q ⊕ h·direction``."""
    m = model()
    out = []
    for sign in (1.0, -1.0):
        qp = q.copy()
        mujoco.mj_integratePos(m, qp, sign * direction, FD_STEP)
        out.append(task.compute_error(configuration(qp)))
    return (out[0] - out[1]) / (2.0 * FD_STEP)
