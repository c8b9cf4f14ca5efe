"""Example 4: pink tasks in strict levels, beside pink's weighted ``solve_ik``.

One iiwa14 (Pinocchio model of ``taskstack.robot.iiwa_path()``), joint velocities ≤ 50 °/s, and
the same pink tasks, highest priority first: 1. ``vertical``, an orientation-only
``FrameTask`` holding the tool's start orientation (rad); 2. ``reach``, a position-only
``FrameTask`` to a point 0.85 m away, out of reach (m); 3. ``posture`` (rad).
``pink.solve_ik`` minimises Σ cost²·‖J·Δq + α·e‖² over all three, so it tilts the tool to get
closer (level 1 pays for level 2); ``taskstack.integrations.pink.StrictIK`` keeps the tool
vertical and the reach keeps what is left. Both run the same 3 s closed loop; violations are the
ℓ1 of each level's rows J·Δq + α·e, for both alike (``StrictIK.violations``). The strict reach
is ℓ1-optimal per call, so its mean can be lower though the tilted tool ends closer; the strict
tool's tilt is what integrating Δq over a step adds (first order).

Run: ``.venv/bin/python examples/04_pink_strict_levels.py``
"""

from __future__ import annotations

import time

import numpy as np
import pink
import pinocchio as pin
from taskstack.integrations.pink import StrictIK
from taskstack.robot import VELOCITY_LIMIT, iiwa_path

DT = 0.005  # [s]
STEPS = 600  # 3 s
Q_START = np.array([0.5, 0.1867, -0.1323, -2.0676, 0.0312, 0.8890, -0.7033])  # [rad]
TARGET_OFFSET = np.array([0.8, 0.0, -0.3])  # [m] from the tool's start position, world axes
NAMES = ["vertical [rad]", "reach [m]", "posture [rad]"]


def scene() -> tuple[pink.Configuration, list[list[pink.tasks.Task]], pink.FrameTask]:
    """Configuration at the start pose, the three levels, and the reach task."""
    model = pin.buildModelFromMJCF(str(iiwa_path()))
    model.velocityLimit = np.full(model.nv, VELOCITY_LIMIT)  # [rad/s]: pink's default limits
    cfg = pink.Configuration(model, model.createData(), Q_START)
    vertical = pink.FrameTask("tool", position_cost=0.0, orientation_cost=1.0)
    vertical.set_target_from_configuration(cfg)
    reach = pink.FrameTask("tool", position_cost=1.0, orientation_cost=0.0)
    start = cfg.get_transform_frame_to_world("tool")
    reach.set_target(pin.SE3(start.rotation, start.translation + TARGET_OFFSET))
    posture = pink.PostureTask(cost=1e-2)
    posture.set_target(Q_START)
    return cfg, [[vertical], [reach], [posture]], reach


def tilt_deg(cfg: pink.Configuration, start: np.ndarray) -> float:
    """Angle between the tool's orientation and its start orientation [deg]."""
    R = cfg.get_transform_frame_to_world("tool").rotation
    return float(np.degrees(np.arccos(np.clip((np.trace(start.T @ R) - 1) / 2, -1.0, 1.0))))


print(__doc__.split("\n\n")[0], "\n")
rows = {}
for label in ("weighted", "strict"):
    cfg, levels, reach = scene()
    start = cfg.get_transform_frame_to_world("tool").rotation.copy()
    ik = StrictIK(levels, names=NAMES)  # one kept, hot-started solver for the loop
    total, call_us = np.zeros(len(NAMES)), []
    for _ in range(STEPS):
        t0 = time.perf_counter()
        if label == "weighted":
            v = pink.solve_ik(cfg, [t for level in levels for t in level], DT, solver="daqp")
        else:
            v = ik.solve(cfg, DT).v
        call_us.append((time.perf_counter() - t0) * 1e6)
        total += ik.violations(cfg, v, DT)
        cfg.integrate_inplace(v, DT)
    distance = 1e3 * np.linalg.norm(reach.compute_error(cfg)[:3])
    rows[label] = (total / STEPS, tilt_deg(cfg, start), distance, np.median(call_us))

print(f"{STEPS * DT:g} s closed loop — mean level violation per call:")
print(f"{'':>10} | " + " | ".join(f"{n:>15}" for n in NAMES))
for label, (mean, *_) in rows.items():
    print(f"{label:>10} | " + " | ".join(f"{v:15.6g}" for v in mean))
print("\nat the end:   tool tilt [deg]   tool to target [mm]   per call, median [µs]")
for label, (_, tilt, distance, us) in rows.items():
    print(f"{label:>10}:   {tilt:15.4f}   {distance:19.1f}   {us:21.0f}")
print("weighted: the tool tilts to get closer; strict: level 1 is held, the reach keeps the rest.")
