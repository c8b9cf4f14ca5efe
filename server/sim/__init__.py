"""Simulation: a MuJoCo session closed by the task-stack controller, telemetry, metrics, plots.

    from server.sim import Session, run_preset, load_target
    run = run_preset(load_target("dual_arm_assembly"), method="wlp", regularization="l1")
    run.metrics.to_json()

Modules: :mod:`~server.sim.session` (the control loop), :mod:`~server.sim.telemetry` (per-step
records, ring buffer), :mod:`~server.sim.metrics`, :mod:`~server.sim.plots`,
:mod:`~server.sim.headless`, :mod:`~server.sim.cli` (``taskstack run``).
"""

from server.sim.headless import HeadlessRun, TargetError, load_target, run_preset
from server.sim.metrics import Metrics, compute_metrics
from server.sim.session import Session, SessionError, SessionEvent, SolverConfig
from server.sim.telemetry import StepRecord, TelemetryBuffer

__all__ = [
    "HeadlessRun",
    "Metrics",
    "Session",
    "SessionError",
    "SessionEvent",
    "SolverConfig",
    "StepRecord",
    "TargetError",
    "TelemetryBuffer",
    "compute_metrics",
    "load_target",
    "run_preset",
]
