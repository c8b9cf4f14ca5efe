"""The ``dual_arm_assembly`` preset's scene as plain MuJoCo and numpy, for other IK libraries.

A stack written with mink's or pink's own task objects takes a MuJoCo (or Pinocchio) model,
a start configuration and targets. These give it the preset's: the dual-iiwa model (with two
colliding spheres at the tool tips for a clearance limit, on request), the start
configuration and the tool paths, so it runs the same motion as the preset::

    model = dual_iiwa_model(clearance=0.3)
    q0 = preset_start(model)
    (a, b, rate) = preset_paths()["left"]  # target at t: a + min(1, rate·t)·(b − a)
"""

from __future__ import annotations

import mujoco
import numpy as np
from taskstack.robot.models import dual_iiwa_path

PRESET = "dual_arm_assembly"
SIDES = ("left", "right")


def dual_iiwa_model(clearance: float | None = None) -> mujoco.MjModel:
    """The dual-iiwa MJCF (15 joints); with ``clearance``, two colliding spheres at the tool tips.

    Args:
        clearance: distance [m] the tool tips must keep (sphere radius ``clearance / 2``,
            geoms ``left_clearance`` / ``right_clearance``, ``contype = conaffinity = 1``, group
            3), for e.g. mink's ``CollisionAvoidanceLimit``. None: the file as it is (no geom
            collides).

    Returns:
        The compiled model (a copy: the file is not changed).
    """
    spec = mujoco.MjSpec.from_file(str(dual_iiwa_path()))
    if clearance is not None:
        for side in SIDES:
            site = spec.site(f"{side}_tool")
            spec.body(f"{side}_link7").add_geom(
                name=f"{side}_clearance",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[clearance / 2.0, 0.0, 0.0],
                pos=site.pos,
                contype=1,
                conaffinity=1,
                group=3,
                rgba=[0.2, 0.6, 1.0, 0.15],
            )
    return spec.compile()


def preset_start(model: mujoco.MjModel) -> np.ndarray:
    """The preset's start configuration [rad] in ``model``'s ``qpos`` order (tool tips at ``A``).

    Args:
        model: a model with the preset's joint names (:func:`dual_iiwa_model`).
    """
    from taskstack.presets import load_preset

    q0 = load_preset(PRESET).initial_state.q
    q = np.zeros(model.nq)
    for j in range(model.njnt):
        q[model.jnt_qposadr[j]] = q0[model.joint(j).name]
    return q


def preset_paths() -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """``side → (A, B, rate)``: each tool's path from ``A`` to ``B`` [m] and its progress
    rate [1/s]; the preset's target at time ``t`` is ``A + min(1, rate·t)·(B − A)``."""
    from taskstack.presets import load_preset

    tasks = {t.name: t for lv in load_preset(PRESET).stack.levels for t in lv.tasks}
    out = {}
    for side in SIDES:
        path = tasks[f"{side}_path"]
        rate = float(tasks[f"{side}_progress_rate"].rate)  # type: ignore[attr-defined]
        out[side] = (np.array(path.start), np.array(path.end), rate)  # type: ignore[attr-defined]
    return out
