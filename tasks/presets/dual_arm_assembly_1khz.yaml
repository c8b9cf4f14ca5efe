# Dual-arm assembly at 1 kHz: dual_arm_assembly with Ts = 0.001 s (one MuJoCo step per control
# step), for torque-loop rates, solved by WLP (below). Everything else is that preset's, line
# for line (a test holds the two equal but for name, description, ts and method): the rows
# scale with Ts themselves (acceleration bounds |q̇ − q̇_prev| ≤ q̈_max·Ts, position and
# progress limits one step ahead), the gains and rates are per second. `taskstack run
# dual_arm_assembly_1khz --headless` and `taskstack serve --preset dual_arm_assembly_1khz`
# step the same problems.
#
# Dual-arm assembly — the letter's Table II stack (§V-D), the letter's numbers.
#
# Decision vector (17), in the model's joint order (the turntable is the root of both arms, so
# it comes first in the MJCF/Pinocchio tree — the letter lists it last):
#   x = [θ̇, q̇_left (7), q̇_right (7), ṡ_left, ṡ_right]
#
# Level 0 (hard) = 46 inequality rows. The letter's count only works with this reading:
#   15  velocity limits      |q̇| ≤ 50 °/s                 (all 15 joints)
#   15  acceleration bounds  |q̇ − q̇_prev| ≤ 150 °/s²·Ts  (all 15 joints)
#   14  position limits      q_min ≤ q + q̇·Ts ≤ q_max     (the 14 ARM joints; the turntable's
#                            ±3.054 rad is not a row — with it the count would be 47; the MJCF
#                            joint range still holds it in simulation)
#    2  progress bounds      0 ≤ s + ṡ·Ts ≤ 1             (s_left, s_right)
#   ---
#   46  (each double-sided row counted once)
# Levels 1–4: 12 equality rows (4 + 6 + 1 + 1) and 1 inequality (collision) at level 1.
# Level 5 (regularisation) is the solver setting `regularization: l1` (all 17 ẋ = 0 rows,
# added by the core), not a level of this document.
#
# Task frame: the mechanical FLANGE (sites left_flange / right_flange, 0.126 m past joint 6 —
# the authors' end frame "0.081 + 0.045"; tasks/robot/models.py). Not the joint-7 frame
# (0.081 past J6): with iiwa14 links that frame cannot be at A with the tool pointing down
# inside the letter's joint-4 limit. The spherical shoulder (J2, z = 0.36) and wrist (J6) fix
# the elbow angle: joint-7 frame at A, |W − S| = 0.4028 m → |q4| = 2.1157 rad > 2.094 (the hard
# position rows would be infeasible at the start); flange at A, |W − S| = 0.4185 m →
# |q4| = 2.0713 rad (inside). The authors' iiwa7 (d1 0.34, d3 0.40) and the iiwa14 flange are
# nearly the same geometry: the re-solved pose is close to the letter's. (*_tool is the tool
# centre point, = the flange: no tool is mounted.)
#
# Start pose: re-solved for the iiwa14 kinematics of tasks/robot/models (the letter's numbers
# are for iiwa7) by damped least squares from the letter's pose, θ = 0, q7 unchanged: both
# flanges at the path start points A with the flange z axis pointing straight down (residual
# < 1e-12 m; asserted by tests/presets/test_presets_dual_arm.py).
name: dual_arm_assembly_1khz
joints_actuated_optimum: 10  # per arm 3 translations + 2 rotations pinned (letter §V-D)
description: >-
  The dual-arm assembly at 1 kHz (Ts = 1 ms). Two iiwa14 on a turntable pick up two parts
  close to each other (letter §V-D, Table II).
  The right arm, whose progress has lower priority, backs off to let the left arm pass.
model: dual_iiwa
duration: 5.0  # [s] 5000 steps of Ts
initial_state:
  q:  # [rad]
    turntable: 0.0
    left_joint1: -0.553321701602
    left_joint2: 0.169760153773
    left_joint3: -0.132991069228
    left_joint4: -2.071328910935
    left_joint5: 0.028553422795
    left_joint6: 0.902172682051
    left_joint7: -0.7033
    right_joint1: 0.360358935172
    right_joint2: 0.177924077247
    right_joint3: 0.345357904604
    right_joint4: -2.071328910935
    right_joint5: -0.076318081411
    right_joint6: 0.904060841383
    right_joint7: 0.7513
  s: {s_left: 0.0, s_right: 0.0}  # [–]
stack:
  name: dual_arm_assembly_1khz
  robot: dual_iiwa
  variables: [s_left, s_right]
  solver:
    # The fixed-weight WLP (one LP a step): adaptive WLP's start transient solves 3 LPs a step,
    # over the live solve budget at 1 ms (`taskstack bench step --ts 0.001`), and a step over
    # it applies the safe stop instead: no longer the headless answers.
    method: wlp
    regularization: l1
    ts: 0.001  # [s] 1 kHz
  levels:
    - name: limits  # level 0, hard: 46 rows
      tasks:
        - name: velocity_limits
          type: joint_velocity_limit
          limit: 0.8726646259971648  # [rad/s] 50 °/s, all 15 joints
        - name: acceleration_limits
          type: joint_acceleration_limit
          limit: 2.6179938779914944  # [rad/s²] 150 °/s², all 15 joints
        - name: position_limits
          type: joint_position_limit  # robot's limits ±2.967/±2.094/±3.054 [rad]
          brake_acceleration: 2.618  # [rad/s²] = 150°/s², the rate bound: stop before the limit
          joints: [left_joint1, left_joint2, left_joint3, left_joint4, left_joint5, left_joint6,
                   left_joint7, right_joint1, right_joint2, right_joint3, right_joint4,
                   right_joint5, right_joint6, right_joint7]
        - {name: progress_left_bounds, type: progress_limit, progress: s_left, lower: 0.0, upper: 1.0}
        - {name: progress_right_bounds, type: progress_limit, progress: s_right, lower: 0.0, upper: 1.0}
    - name: vertical_tools_and_collision  # level 1: 4 equalities + 1 inequality
      tasks:
        - {name: left_tool_vertical, type: frame_angular_velocity, frame: left_flange,
           axes: xy, reference: world, target: [0.0, 0.0]}
        - {name: right_tool_vertical, type: frame_angular_velocity, frame: right_flange,
           axes: xy, reference: world, target: [0.0, 0.0]}
        - {name: tool_clearance, type: collision_avoidance, frame_a: left_flange,
           frame_b: right_flange, d_min: 0.3, gain: 5.0}  # d = 0.3 − ‖p_L − p_R‖, K = 5
    - name: paths  # level 2: 6 equalities
      tasks:
        - {name: left_path, type: path_following, frame: left_flange, progress: s_left,
           start: [0.3, -0.24, 0.4], end: [0.6, 0.2, 0.25], gain: 1.0}
        - {name: right_path, type: path_following, frame: right_flange, progress: s_right,
           start: [0.3, 0.54, 0.4], end: [0.6, 0.1, 0.25], gain: 1.0}
    # Levels 3–4: the letter's rates for the first 5 s (its whole experiment); then the
    # progress runs back for 5 s and forward again (period 10 s): the assembly cycles.
    - name: left_progress  # level 3: 1 equality
      tasks:
        - {name: left_progress_rate, type: progress_rate, progress: s_left, rate: 0.25,
           period: 10.0}
    - name: right_progress  # level 4: 1 equality
      tasks:
        - {name: right_progress_rate, type: progress_rate, progress: s_right, rate: 0.5,
           period: 10.0}
