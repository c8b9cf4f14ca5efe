# Four methods on the dual-arm assembly from perturbed start states and targets.
#
#   taskstack sweep examples/10_sweep_methods.yaml --workers 2 --out sweep_methods
#
# 4 methods × 4 seeds = 16 headless runs of 2 s each (well under a minute on two cores).
# Each seed moves the start pose (N(0, 0.03²) rad per joint, kept 0.05 rad inside the joint
# ranges) and the path end points (N(0, 0.02²) m per coordinate); every method of a seed meets
# the same scene. Writes sweep_methods/cells.parquet (CSV without pyarrow), summary.md (median
# and p95 of each metric per method) and plots/*.png; a rerun skips the cells already done.
# The format: docs/SWEEPS.md. On a Ray cluster: add --ray auto.
name: sweep_methods
kind: scenes
targets: [dual_arm_assembly]
axes:
  method: [wlp-adaptive, slp, dt, hqp]
  regularization: l1
  duration: 2.0  # [s] simulated
seeds: 4
perturb:
  start_q_sigma: 0.03  # [rad]
  start_margin: 0.05  # [rad]
  target_sigma: 0.02  # [m]
seed: 0
timeout_s: 120  # [s] per cell; a cell past it is recorded as timeout and retried once
