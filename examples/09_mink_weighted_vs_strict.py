"""Example 9: mink's weighted priorities beside strict ones, on the same mink tasks.

``mink.solve_ik`` minimises Σ cost²·‖J·Δq + α·e‖² over all tasks, so a high-priority task keeps
only its weight: the QP pays some of it for a lower one. The strict stack of the same objects
(``StrictIK``; default ``wlp-adaptive``, each level's ℓ1 violation minimised in turn, or
``method="hqp"``, each level's squared error: mink's measure) never does. On example 8's stack:

1. one call at the start pose, the left target 0.3 m away: the velocity limits bind; weighted,
   the tools tilt to move the left tool a little further;
2. the 5 s assembly run (0.3 m tool clearance), closed loop: weighted, the left tool (level 2)
   stays off its end point so that the right one (level 3) gets closer; strict, it arrives.

Violations: the ℓ1 of each level's rows J·Δq + α·e (rad, m, m, rad), for every answer alike.
Run: ``.venv/bin/python examples/09_mink_weighted_vs_strict.py``
"""

from __future__ import annotations

from collections.abc import Callable

import mink
import numpy as np
import qpsolvers
from taskstack.integrations.mink import StrictIK
from taskstack.presets.dual_arm import dual_iiwa_model, preset_paths, preset_start

DT, DURATION = 0.005, 5.0  # [s]
SIDES = ("left", "right")
NAMES = ["vertical tools [rad]", "left tool [m]", "right tool [m]", "posture [rad]"]


def scene(clearance: bool) -> tuple[mink.Configuration, list[list], dict, list]:
    """Configuration at the start pose, the levels, the tool tasks by side and the limits."""
    model = dual_iiwa_model(clearance=0.3 if clearance else None)
    cfg, q0 = mink.Configuration(model), preset_start(model)
    cfg.update(q0)
    vertical = [mink.FrameTask(f"{s}_tool", "site", position_cost=0.0, orientation_cost=1.0)
                for s in SIDES]  # fmt: skip
    tool = {s: mink.FrameTask(f"{s}_tool", "site", position_cost=1.0, orientation_cost=0.0)
            for s in SIDES}  # fmt: skip
    for task in (*vertical, *tool.values()):
        task.set_target_from_configuration(cfg)
    posture = mink.PostureTask(model, cost=1e-2)
    posture.set_target(q0)
    joints = [model.joint(j).name for j in range(model.njnt)]
    limits = [mink.ConfigurationLimit(model),
              mink.VelocityLimit(model, dict.fromkeys(joints, np.deg2rad(50.0)))]  # fmt: skip
    if clearance:
        limits.append(mink.CollisionAvoidanceLimit(
            model, [(["left_clearance"], ["right_clearance"])],
            minimum_distance_from_collisions=0.0, collision_detection_distance=0.05))  # fmt: skip
    return cfg, [vertical, [tool["left"]], [tool["right"]], [posture]], tool, limits


def solvers(levels: list[list], limits: list) -> tuple[StrictIK, dict[str, Callable]]:
    """The strict stack (its ``violations``) and label → (configuration → velocity)."""
    ik = StrictIK(levels, limits=limits, names=NAMES)
    hqp = StrictIK(levels, limits=limits, names=NAMES, method="hqp", regularization="l2")
    tasks = [t for level in levels for t in level]
    return ik, {"weighted": lambda c: mink.solve_ik(c, tasks, DT, solver="daqp", limits=limits),
                "strict": lambda c: ik.solve(c, DT).v,
                "strict hqp": lambda c: hqp.solve(c, DT).v}  # fmt: skip


def table(rows: dict[str, np.ndarray]) -> None:
    print(f"{'':>10} | " + " | ".join(f"{n:>20}" for n in NAMES))
    for label, v in rows.items():
        print(f"{label:>10} | " + " | ".join(f"{x:20.6g}" for x in v))


def tilt_deg(cfg: mink.Configuration, side: str) -> float:
    z = cfg.get_transform_frame_to_world(f"{side}_tool", "site").rotation().as_matrix()
    return float(np.degrees(np.arccos(np.clip(-z[2, 2], -1.0, 1.0))))


print(__doc__.split("\n\n")[0], "\n")
# 1. One call, the velocity box binding.
cfg, levels, tool, limits = scene(clearance=False)
pose = cfg.get_transform_frame_to_world("left_tool", "site")
tool["left"].set_target(mink.SE3.from_translation(np.array([0.3, 0.0, 0.0])) @ pose)
ik, solve = solvers(levels, limits)
v = {label: f(cfg) for label, f in solve.items()}
print("1. one call at the start pose, left target 0.3 m away (level violations):")
table({label: ik.violations(cfg, dq, DT) for label, dq in v.items()})
# The weighted QP with the tools' orientation rows held: what the left tool gets untilted.
held = mink.build_ik(cfg, [t for lv in levels[1:] for t in lv], DT, limits=limits)
held.A = np.vstack([t.compute_jacobian(cfg)[3:] for t in levels[0]])
held.b = np.concatenate([-t.compute_error(cfg)[3:] for t in levels[0]])
steps = {"weighted": v["weighted"] * DT, "held": qpsolvers.solve_problem(held, solver="daqp").x,
         "strict": v["strict"] * DT}  # fmt: skip
J, e = tool["left"].compute_jacobian(cfg)[:3], tool["left"].compute_error(cfg)[:3]
mm = {label: 1e3 * np.linalg.norm(J @ dq + e) for label, dq in steps.items()}
print(f"   left tool after the step, ‖J·Δq + e‖₂ (the QP's measure): weighted {mm['weighted']:.1f}"
      f" mm, weighted with the tools held vertical {mm['held']:.1f} mm, strict"
      f" {mm['strict']:.1f} mm")  # fmt: skip
print(f"   weighted: the tools tilt (level 1) to buy {mm['held'] - mm['weighted']:.1f} mm of"
      " level 2; strict keeps level 1 at 0.\n")  # fmt: skip

# 2. The assembly run, once per solver from the same start.
paths, runs, steps_n = preset_paths(), {}, round(DURATION / DT)
for label in ("weighted", "strict", "strict hqp"):
    cfg, levels, tool, limits = scene(clearance=True)
    (ik, solve), total = solvers(levels, limits), np.zeros(len(NAMES))
    for k in range(steps_n):
        for s, (a, b, rate) in paths.items():
            tool[s].set_target(mink.SE3.from_translation(a + min(1.0, rate * k * DT) * (b - a)))
        v = solve[label](cfg)
        total += ik.violations(cfg, v, DT)
        cfg.integrate_inplace(v, DT)
    off = [1e3 * np.linalg.norm(tool[s].compute_error(cfg)[:3]) for s in SIDES]
    runs[label] = (total / steps_n, [tilt_deg(cfg, s) for s in SIDES], off)

print(f"2. {DURATION:g} s assembly run, 0.3 m tool clearance — mean level violation per call:")
table({label: r[0] for label, r in runs.items()})
print("\n   at the end:  tilt left/right [deg]   left tool off its end point [mm]   right [mm]")
for label, (_, tilt, off) in runs.items():
    print(f"   {label:>10}:  {tilt[0]:6.3f} / {tilt[1]:6.3f}"
          f"          {off[0]:8.1f}                        {off[1]:8.1f}")  # fmt: skip
print("   weighted: the left tool (level 2) gives up ground to the right one (level 3);\n"
      "   strict (both): the left tool reaches its end point, the right one yields.")  # fmt: skip
