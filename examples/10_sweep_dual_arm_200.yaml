# 200 cells: four methods × 50 perturbed start states of the dual-arm assembly, 5 s each.
#
#   taskstack sweep examples/10_sweep_dual_arm_200.yaml --workers 2 --out sweep_dual_arm_200
#
# Each seed moves every joint of the start pose by N(0, 0.05²) rad (kept 0.05 rad inside its
# range); the targets stay. Every method meets the same 50 start states. About two minutes on
# two cores; on a cluster add --ray auto (docs/SWEEPS.md).
name: sweep_dual_arm_200
kind: scenes
targets: [dual_arm_assembly]
axes:
  method: [wlp-adaptive, slp, dt, hqp]
  regularization: l1
  duration: 5.0  # [s] simulated: the letter's experiment
seeds: 50
perturb:
  start_q_sigma: 0.05  # [rad]
  start_margin: 0.05  # [rad]
seed: 0
timeout_s: 300  # [s] per cell
