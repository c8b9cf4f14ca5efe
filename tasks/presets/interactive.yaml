# Interactive: each tool follows a target you drag (Viser gizmo, or PUT /api/targets/{task}).
#
# The dual-arm preset's hard level and safety level (both tools vertical, 0.3 m apart), then
# the left tool's target, then the right tool's. Drag the right target into the left arm's way
# and the right arm stops short: clearance outranks it. Drag the left one there and the right
# arm yields. Targets start where the tools are (the dual-arm start pose): at rest until moved.
name: interactive
joints_actuated_optimum: 10  # per arm 3 translations + 2 rotations pinned
description: >-
  Two iiwa14 on a turntable, each tool following a target you drag. Safety (tools vertical,
  0.3 m clearance) outranks the left target, which outranks the right one.
model: dual_iiwa
initial_state:
  q:  # [rad] the dual-arm start pose: tools at (0.3, -0.24, 0.4) and (0.3, 0.54, 0.4)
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
stack:
  name: interactive
  robot: dual_iiwa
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
        - {name: left_tool_vertical, type: frame_angular_velocity, frame: left_tool,
           axes: xy, reference: world, target: [0.0, 0.0]}
        - {name: right_tool_vertical, type: frame_angular_velocity, frame: right_tool,
           axes: xy, reference: world, target: [0.0, 0.0]}
        - {name: tool_clearance, type: collision_avoidance, frame_a: left_tool,
           frame_b: right_tool, d_min: 0.3, gain: 5.0}
    - name: left_target
      tasks:
        - {name: left_reach, type: frame_position, frame: left_tool,
           target: [0.3, -0.24, 0.4], gain: 2.0}
    - name: right_target
      tasks:
        - {name: right_reach, type: frame_position, frame: right_tool,
           target: [0.3, 0.54, 0.4], gain: 2.0}
