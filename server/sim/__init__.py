"""Simulation: a MuJoCo session closed by the task-stack controller, telemetry, metrics, plots.

    from taskstack.hlp.settings import SolverSettings
    from taskstack.server.sim import run_preset, load_target
    run = run_preset(load_target("dual_arm_assembly"), solver=SolverSettings("wlp", "l1"))
    run.metrics.to_json()

Modules: :mod:`~taskstack.server.sim.session` (the control loop; its parts
:mod:`~taskstack.server.sim.plant`, :mod:`~taskstack.server.sim.plan`,
:mod:`~taskstack.server.sim.records`),
:mod:`~taskstack.server.sim.telemetry` (per-step
records, ring buffer), :mod:`~taskstack.server.sim.metrics`, :mod:`~taskstack.server.sim.plots`,
:mod:`~taskstack.server.sim.headless`, :mod:`~taskstack.server.sim.cli` (``taskstack run``).
"""

from taskstack.server.sim.headless import HeadlessRun, TargetError, load_target, run_preset
from taskstack.server.sim.metrics import Metrics, compute_metrics
from taskstack.server.sim.session import Session, SessionError, SessionEvent, stack_settings
from taskstack.server.sim.telemetry import StepRecord, TelemetryBuffer

__all__ = [
    "HeadlessRun",
    "Metrics",
    "Session",
    "SessionError",
    "SessionEvent",
    "StepRecord",
    "TargetError",
    "TelemetryBuffer",
    "compute_metrics",
    "load_target",
    "run_preset",
    "stack_settings",
]
