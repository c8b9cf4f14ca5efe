# Didactical example (letter §V-A, Fig. 2).
#
# One iiwa14 on a fixed base; all tasks are on the flange's linear velocity (vx, vy) in the base
# (= world) frame: site `flange`, the mechanical flange 0.126 m past joint 6 (the authors' end
# frame "0.081 + 0.045"; tasks/robot/models.py). x = q̇ (7 joints). Hard: |q̇| ≤ 50 °/s and,
# optionally, |q̈| ≤ 60 °/s² (the solver's rate_bound; set it to null to drop it). ℓ1
# regularisation last throughout.
#
# The priority switches are data: `timeline` lists {t_start, levels}; from t_start on (until the
# next entry) the relaxable levels are `levels`, below the hard level of `stack`.
#   0–1 s    S1 ≻ S2 ≻ S3
#   1–2 s    S2 ≻ S1 ≻ S3
#   2–3 s    {S1, S2} (one level, a tie) ≻ S3
#   3–5.5 s  vy = 0 ≻ vx = 1.0   (the arm stretches toward a singularity)
# S3 = (0, 0) while it is in the stack (0–3 s): the letter writes (−0.05, −0.05), a value that
# only its 3–5.5 s segment could use — and S3 is not part of that segment's stack.
name: didactical
description: >-
  Conflicting flange velocity sets S1, S2, S3 with priority switches at 1, 2 and 3 s, then a
  stretch toward a singularity (letter §V-A).
model: iiwa
duration: 5.5  # [s]
initial_state:
  q:  # [rad]
    joint1: 0.5
    joint2: 0.1867
    joint3: -0.1323
    joint4: -2.0676
    joint5: 0.0312
    joint6: 0.8890
    joint7: -0.7033
stack:
  name: didactical
  robot: iiwa
  solver:
    method: wlp
    regularization: l1
    ts: 0.005  # [s]
    rate_bound: 1.0471975511965976  # [rad/s²] 60 °/s² (optional: null removes it)
  levels:
    - name: limits  # hard
      tasks:
        - {name: velocity_limits, type: joint_velocity_limit, limit: 0.8726646259971648}  # 50 °/s
task_sets:  # YAML anchors, reused by the timeline
  S1: &S1 {name: S1, type: frame_linear_velocity, frame: flange, axes: xy, target: [0.2, 0.2]}
  S2: &S2 {name: S2, type: frame_linear_velocity, frame: flange, axes: xy, target: [-0.1, -0.1]}
  S3: &S3 {name: S3, type: frame_linear_velocity, frame: flange, axes: xy, target: [0.0, 0.0]}
  VY0: &VY0 {name: vy_zero, type: frame_linear_velocity, frame: flange, axes: y, target: [0.0]}
  VX1: &VX1 {name: vx_stretch, type: frame_linear_velocity, frame: flange, axes: x, target: [1.0]}
timeline:
  - t_start: 0.0
    levels:
      - {name: S1, tasks: [*S1]}
      - {name: S2, tasks: [*S2]}
      - {name: S3, tasks: [*S3]}
  - t_start: 1.0
    levels:
      - {name: S2, tasks: [*S2]}
      - {name: S1, tasks: [*S1]}
      - {name: S3, tasks: [*S3]}
  - t_start: 2.0
    levels:
      - {name: S1_S2_tie, tasks: [*S1, *S2]}
      - {name: S3, tasks: [*S3]}
  - t_start: 3.0
    levels:
      - {name: vy_zero, tasks: [*VY0]}
      - {name: vx_stretch, tasks: [*VX1]}
