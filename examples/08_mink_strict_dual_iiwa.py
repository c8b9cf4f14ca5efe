"""Example 8: the dual-iiwa assembly stack written with mink tasks, solved with strict priorities.

The ``dual_arm_assembly`` preset with mink objects (mink has no path-progress variables, so the
tool targets move along the preset's paths instead). Levels, highest priority first:

1. tools vertical — two orientation-only ``FrameTask`` s (rows in rad),
2. left tool tip on its path — a position-only ``FrameTask`` (m),
3. right tool tip on its path (m): lower priority, so it is the one that yields,
4. posture — ``PostureTask`` to the start pose (rad).

Hard: the configuration and 50 °/s velocity limits, and a 0.3 m tool clearance
(``CollisionAvoidanceLimit`` between two spheres at the tool tips). The paths end 0.1 m apart:
levels 2 and 3 conflict, the left tool reaches its end point, the right one stops 0.3 m from it.
Run: ``.venv/bin/python examples/08_mink_strict_dual_iiwa.py``
"""

from __future__ import annotations

import time

import mink
import numpy as np
from taskstack.integrations.mink import StrictIK
from taskstack.presets.dual_arm import dual_iiwa_model, preset_paths, preset_start

DT = 0.005  # [s]
DURATION = 5.0  # [s]
SIDES = ("left", "right")

model = dual_iiwa_model(clearance=0.3)  # + spheres "left_clearance", "right_clearance"
configuration = mink.Configuration(model)
q0 = preset_start(model)
configuration.update(q0)

vertical = {
    s: mink.FrameTask(f"{s}_tool", "site", position_cost=0.0, orientation_cost=1.0) for s in SIDES
}
for task in vertical.values():
    task.set_target_from_configuration(configuration)  # the start pose: tool pointing down
tool = {
    s: mink.FrameTask(f"{s}_tool", "site", position_cost=1.0, orientation_cost=0.0) for s in SIDES
}
posture = mink.PostureTask(model, cost=1e-2)
posture.set_target(q0)
joints = [model.joint(j).name for j in range(model.njnt)]
limits = [
    mink.ConfigurationLimit(model),
    mink.VelocityLimit(model, dict.fromkeys(joints, np.deg2rad(50.0))),
    mink.CollisionAvoidanceLimit(
        model,
        [(["left_clearance"], ["right_clearance"])],
        minimum_distance_from_collisions=0.0,
        collision_detection_distance=0.05,
    ),
]

names = ["vertical tools [rad]", "left tool [m]", "right tool [m]", "posture [rad]"]
ik = StrictIK(
    [[vertical["left"], vertical["right"]], [tool["left"]], [tool["right"]], [posture]],
    limits=limits,
    names=names,
)  # one kept, hot-started solver for the whole loop
paths = preset_paths()  # side → (A, B, progress rate [1/s])


def tilt_deg(side: str) -> float:
    z = configuration.get_transform_frame_to_world(f"{side}_tool", "site").rotation().as_matrix()
    return float(np.degrees(np.arccos(np.clip(-z[2, 2], -1.0, 1.0))))


def tip(side: str) -> np.ndarray:
    return configuration.get_transform_frame_to_world(f"{side}_tool", "site").translation()


print(__doc__.split("\n\n")[0])
print(
    f"{'t [s]':>5} | "
    + " | ".join(f"{n:>20}" for n in names)
    + " | tilt L/R [deg] | off target L/R [mm] | tool gap [m]"
)
call_us = []
for k in range(round(DURATION / DT)):
    t = k * DT
    for s, (a, b, rate) in paths.items():
        tool[s].set_target(mink.SE3.from_translation(a + min(1.0, rate * t) * (b - a)))
    t0 = time.perf_counter()
    sol = ik.solve(configuration, DT)
    call_us.append((time.perf_counter() - t0) * 1e6)
    if not sol.ok:
        raise SystemExit(f"step {k}: {sol.status}")
    configuration.integrate_inplace(sol.v, DT)
    if (k + 1) % 100 == 0:
        off = [1e3 * np.linalg.norm(tool[s].compute_error(configuration)[:3]) for s in SIDES]
        gap = np.linalg.norm(tip("left") - tip("right"))
        print(
            f"{t + DT:5.1f} | "
            + " | ".join(f"{v:20.3g}" for v in sol.violations)
            + f" | {tilt_deg('left'):6.3f} {tilt_deg('right'):6.3f}"
            + f"  | {off[0]:8.2f} {off[1]:8.2f}     | {gap:.4f}"
        )

print(
    f"\nper call (StrictIK.solve: rows + hierarchical solve): median {np.median(call_us):.0f} µs, "
    f"p99 {np.percentile(call_us, 99):.0f} µs over {len(call_us)} steps"
)
print("violations: ℓ1 of each level's rows J·Δq + α·e at the answer, in the tasks' units")
