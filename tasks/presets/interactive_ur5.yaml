# Interactive, one arm: a UR5 (example-robot-data) whose tool follows a target you drag
# (Viser gizmo, or PUT /api/targets/reach).
#
# The `interactive` preset adapted to one arm: the hard level (joint velocity, acceleration
# and position limits), then the tool kept vertical, then the tool's target, ℓ1 regularisation
# last. Frame `tool` of the `ur5` scene = the UR5 flange `tool0` (no tool mounted; the site
# `flange` is the same point). The scene is converted from example-robot-data's URDF at first
# use (tasks/robot/models.py, `generated_model_path`).
#
# Limits: 50 °/s and 150 °/s² on every joint, as the iiwa presets (the UR5 itself allows
# 180 °/s; the MuJoCo actuators clamp at its URDF limits 3.15/3.2 rad/s); positions ±2π
# (elbow ±π), braking at 150 °/s².
#
# Start pose: the UR5 "home" pose q = (0, −π/2, π/2, −π/2, −π/2, 0): upper arm up, forearm
# forward, tool pointing straight down at (0.4869, 0.10915, 0.431859) — the target's start.
#
# Motion: the target runs a figure-eight on its own (`motion`, tasks/stack/target_motion.py:
# 0.2 m wide, 0.1 m high in the y–z plane, once every 12 s, centred on the start) until a drag
# or PUT /api/targets/reach sets it, which stops the motion. Reach: gain K = 2 /s with the
# target's velocity fed forward (the tool follows within 0.3 mm). Damping: the target level
# also holds `damping` (joint_damping, λ = 0.02 m/rad: rows λ·q̇ = 0), so a joint moves only
# where each rad/s of it lowers the target's residual by more than λ. An unreachable target
# (out of reach, or blocked by the vertical tool) then settles at the closest reachable pose
# (|q̇| < 1e-3 rad/s within 2 s of the tool's arrival) instead of swinging at 50 °/s.
name: interactive_ur5
joints_actuated_optimum: 5  # 3 translations + 2 rotations pinned
description: >-
  A UR5 whose tool follows a target running a slow figure-eight until you drag it, the tool
  kept vertical (the interactive stack on one arm).
model: ur5
initial_state:
  q:  # [rad]
    shoulder_pan_joint: 0.0
    shoulder_lift_joint: -1.5707963267948966
    elbow_joint: 1.5707963267948966
    wrist_1_joint: -1.5707963267948966
    wrist_2_joint: -1.5707963267948966
    wrist_3_joint: 0.0
stack:
  name: interactive_ur5
  robot: ur5
  solver:
    method: wlp-adaptive
    regularization: l1
    ts: 0.005  # [s]
  levels:
    - name: limits  # hard
      tasks:
        - name: velocity_limits
          type: joint_velocity_limit
          limit: 0.8726646259971648  # [rad/s] 50 °/s
        - name: acceleration_limits
          type: joint_acceleration_limit
          limit: 2.6179938779914944  # [rad/s²] 150 °/s²
        - name: position_limits
          type: joint_position_limit
          brake_acceleration: 2.618  # [rad/s²] stop before the limit
    - name: safety
      tasks:
        - {name: tool_vertical, type: frame_angular_velocity, frame: tool, axes: xy,
           reference: world, target: [0.0, 0.0]}
    - name: target
      tasks:
        - {name: reach, type: frame_position, frame: tool, target: [0.4869, 0.10915, 0.431859],
           gain: 2.0,
           motion: {type: figure_eight, width: 0.2, height: 0.1, period: 12.0, plane: yz}}
        - {name: damping, type: joint_damping, damping: 0.02}  # [m/rad] settles an unreachable target
