"""Example 2: mink's weighted priorities beside strict ones, on the same mink tasks.

``mink.solve_ik`` minimises Σ cost²·‖J·Δq + α·e‖² over all tasks: a high-priority task keeps
only its weight, so the QP pays some of it for a lower one. The strict stack of the same task
objects (``taskstack.integrations.mink.StrictIK``) never does — neither with its default
``wlp-adaptive`` (each level's ℓ1 violation minimised in turn) nor with ``method="hqp"`` (each
level's squared error minimised in turn, mink's own measure). Two cases, the stack of example 1:

1. One call at the start pose: the tools are vertical, the left target is 0.3 m away, so the
   velocity limits bind. Weighted, the tools tilt to move the left tool a little further.
2. The 5 s assembly run (targets along the preset's paths, 0.3 m tool clearance), closed loop
   for each: weighted, the left tool (level 2) stays off its end point so that the right one
   (level 3) gets closer; strict, the left tool arrives and the right one yields.

Every violation below is the ℓ1 of a level's rows J·Δq + α·e at the answer (rad, m, m, rad),
evaluated the same way for both answers (``StrictIK.violations``).

Run: ``.venv/bin/python examples/02_mink_weighted_vs_strict.py``
"""

from __future__ import annotations

import mink
import numpy as np
import qpsolvers
from taskstack.benchmarks.mink_baseline import dual_iiwa_model, preset_paths, preset_start
from taskstack.integrations.mink import StrictIK

DT = 0.005  # [s]
DURATION = 5.0  # [s]
SIDES = ("left", "right")
NAMES = ["vertical tools [rad]", "left tool [m]", "right tool [m]", "posture [rad]"]


def scene(clearance: bool):
    """Model, configuration at the start pose, the stack's tasks (levels) and the limits."""
    model = dual_iiwa_model(clearance=0.3 if clearance else None)
    cfg = mink.Configuration(model)
    q0 = preset_start(model)
    cfg.update(q0)
    vertical = [
        mink.FrameTask(f"{s}_tool", "site", position_cost=0.0, orientation_cost=1.0) for s in SIDES
    ]
    for task in vertical:
        task.set_target_from_configuration(cfg)
    tool = {
        s: mink.FrameTask(f"{s}_tool", "site", position_cost=1.0, orientation_cost=0.0)
        for s in SIDES
    }
    for task in tool.values():
        task.set_target_from_configuration(cfg)
    posture = mink.PostureTask(model, cost=1e-2)
    posture.set_target(q0)
    joints = [model.joint(j).name for j in range(model.njnt)]
    limits = [
        mink.ConfigurationLimit(model),
        mink.VelocityLimit(model, dict.fromkeys(joints, np.deg2rad(50.0))),
    ]
    if clearance:
        limits.append(
            mink.CollisionAvoidanceLimit(
                model,
                [(["left_clearance"], ["right_clearance"])],
                minimum_distance_from_collisions=0.0,
                collision_detection_distance=0.05,
            )
        )
    levels = [vertical, [tool["left"]], [tool["right"]], [posture]]
    return cfg, levels, tool, limits


def weighted(cfg, levels, limits) -> np.ndarray:
    """mink's answer: every task of every level in one weighted QP (costs as set above)."""
    return mink.solve_ik(cfg, [t for lv in levels for t in lv], DT, solver="daqp", limits=limits)


def table(rows: dict[str, np.ndarray]) -> None:
    print(f"{'':>10} | " + " | ".join(f"{n:>20}" for n in NAMES))
    for label, v in rows.items():
        print(f"{label:>10} | " + " | ".join(f"{x:20.6g}" for x in v))


def tilt_deg(cfg, side: str) -> float:
    z = cfg.get_transform_frame_to_world(f"{side}_tool", "site").rotation().as_matrix()
    return float(np.degrees(np.arccos(np.clip(-z[2, 2], -1.0, 1.0))))


print(__doc__.split("\n\n")[0], "\n")

# 1. One call, the velocity box binding.
cfg, levels, tool, limits = scene(clearance=False)
pose = cfg.get_transform_frame_to_world("left_tool", "site")
tool["left"].set_target(mink.SE3.from_translation(np.array([0.3, 0.0, 0.0])) @ pose)
ik = StrictIK(levels, limits=limits, names=NAMES)
v_w = weighted(cfg, levels, limits)
v_s = ik.solve(cfg, DT).v
v_h = (
    StrictIK(levels, limits=limits, names=NAMES, method="hqp", regularization="l2").solve(cfg, DT).v
)
print("1. one call at the start pose, left target 0.3 m away (level violations):")
table({"weighted": ik.violations(cfg, v_w, DT), "strict": ik.violations(cfg, v_s, DT),
       "strict hqp": ik.violations(cfg, v_h, DT)})  # fmt: skip
# The same weighted QP with the tools' orientation rows held (equalities): what the left tool
# gets without tilting. mink's own `constraints=` would hold all 6 rows of those tasks.
held = mink.build_ik(cfg, [t for lv in levels[1:] for t in lv], DT, limits=limits)
held.A = np.vstack([t.compute_jacobian(cfg)[3:] for t in levels[0]])
held.b = np.concatenate([-t.compute_error(cfg)[3:] for t in levels[0]])
dq_held = qpsolvers.solve_problem(held, solver="daqp").x
J, e = tool["left"].compute_jacobian(cfg)[:3], tool["left"].compute_error(cfg)[:3]
dist = {
    label: 1e3 * np.linalg.norm(J @ dq + e)
    for label, dq in (("weighted", v_w * DT), ("held", dq_held), ("strict", v_s * DT))
}
print(
    f"   left tool after the step, ‖J·Δq + e‖₂ (the QP's measure): weighted {dist['weighted']:.1f}"
    f" mm, weighted with the tools held vertical {dist['held']:.1f} mm, strict"
    f" {dist['strict']:.1f} mm"
)
print(
    f"   weighted: the tools tilt (level 1) to buy {dist['held'] - dist['weighted']:.1f} mm of"
    " level 2; strict keeps level 1 at 0.\n"
)

# 2. The assembly run, once per solver from the same start.
paths = preset_paths()
runs = {}
for label in ("weighted", "strict", "strict hqp"):
    cfg, levels, tool, limits = scene(clearance=True)
    ik = StrictIK(levels, limits=limits, names=NAMES)
    hqp = StrictIK(levels, limits=limits, names=NAMES, method="hqp", regularization="l2")
    total = np.zeros(len(NAMES))
    steps = round(DURATION / DT)
    for k in range(steps):
        for s, (a, b, rate) in paths.items():
            tool[s].set_target(mink.SE3.from_translation(a + min(1.0, rate * k * DT) * (b - a)))
        if label == "weighted":
            v = weighted(cfg, levels, limits)
        else:
            v = (ik if label == "strict" else hqp).solve(cfg, DT).v
        total += ik.violations(cfg, v, DT)
        cfg.integrate_inplace(v, DT)
    off = [1e3 * np.linalg.norm(tool[s].compute_error(cfg)[:3]) for s in SIDES]
    runs[label] = (total / steps, [tilt_deg(cfg, s) for s in SIDES], off)

print(f"2. {DURATION:g} s assembly run, 0.3 m tool clearance — mean level violation per call:")
table({label: r[0] for label, r in runs.items()})
print("\n   at the end:  tilt left/right [deg]   left tool off its end point [mm]   right [mm]")
for label, (_, tilt, off) in runs.items():
    print(
        f"   {label:>10}:  {tilt[0]:6.3f} / {tilt[1]:6.3f}"
        f"          {off[0]:8.1f}                        {off[1]:8.1f}"
    )
print("   weighted: the left tool (level 2) gives up ground to the right one (level 3);")
print(
    "   strict (both): the left tool reaches its end point, the right one stops at the clearance."
)
