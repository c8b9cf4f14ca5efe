"""Run a preset (or a preset/stack file) headless, as fast as possible, and measure it."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import yaml
from pydantic import ValidationError
from taskstack.hlp.settings import SolverSettings
from taskstack.presets import Preset, list_presets, load_preset
from taskstack.server.sim.heap import settle_heap
from taskstack.server.sim.metrics import Metrics, compute_metrics
from taskstack.server.sim.session import Session, SessionError, SessionEvent
from taskstack.server.sim.telemetry import StepRecord
from taskstack.stack import InitialState, StackDocument
from taskstack.stack.drawing import Clearance

DEFAULT_DURATION = 5.0  # [s] when neither the caller nor the preset gives one


class TargetError(ValueError):
    """PRESET_OR_FILE does not name a preset or a readable, valid preset/stack file."""


@dataclass(frozen=True)
class HeadlessRun:
    """Everything a headless run produced."""

    metrics: Metrics
    records: tuple[StepRecord, ...]
    events: tuple[SessionEvent, ...]
    joint_names: tuple[str, ...]  # robot order, as in ``StepRecord.q``
    arm_joints: tuple[str, ...]


def _validation_lines(err: ValidationError) -> str:
    return "\n".join(
        f"  {'.'.join(str(p) for p in e['loc']) or '<root>'}: {e['msg']}" for e in err.errors()
    )


def load_target(target: str) -> Preset:
    """A preset by name, a preset file (``model`` + ``stack``) or a stack document file.

    A bare stack document runs on the scene named by its ``robot`` field, from the neutral
    configuration (q = 0) with progress 0.

    Raises:
        TargetError: with a readable message.
    """
    path = Path(target)
    if not (path.suffix in (".yaml", ".yml", ".json") or path.exists()):
        try:
            return load_preset(target)
        except KeyError:
            raise TargetError(
                f"{target!r} is neither a preset ({', '.join(list_presets())}) nor a file"
            ) from None
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise TargetError(f"cannot read {target}: {err.strerror}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as err:
        kind = "JSON" if path.suffix == ".json" else "YAML"
        raise TargetError(f"{target}: not valid {kind}: {err}") from None
    if not isinstance(data, dict):
        raise TargetError(f"{target}: expected a mapping (a preset or a stack document)")
    try:
        if "stack" in data:
            return Preset.model_validate(data)
        doc = StackDocument.model_validate(data)
    except ValidationError as err:
        raise TargetError(f"{target}: invalid document:\n{_validation_lines(err)}") from None
    if doc.robot is None:
        raise TargetError(f"{target}: a stack document needs `robot: <scene>` to be simulated")
    return Preset(name=doc.name, model=doc.robot, stack=doc,
                  initial_state=doc.start or InitialState())  # fmt: skip


def start_note(preset: Preset) -> str | None:
    """What a run assumes when its document names no start state (None when it names one)."""
    if preset.initial_state.q or preset.initial_state.s or preset.stack.start is not None:
        return None
    return (f"{preset.name}: no start state in the document: starting from the neutral "
            "configuration (q = 0), progress 0")  # fmt: skip


def clearance_of(doc: StackDocument) -> float | None:
    """Smallest clearance the document's enabled tasks keep [m] (None without)."""
    d = [c.d_min for lvl in doc.levels for t in lvl.tasks if t.enabled
         for c in t.drawables() if isinstance(c, Clearance)]  # fmt: skip
    return min(d) if d else None


def run_preset(
    preset: Preset,
    *,
    duration: float | None = None,
    solver: SolverSettings | None = None,
    on_step: Callable[[Session, int], None] | None = None,
    label: str | None = None,
    max_wall_s: float | None = None,
) -> HeadlessRun:
    """Simulate ``preset`` for ``duration`` [s] back to back and compute its metrics.

    Args:
        preset: what to run.
        duration: simulated time [s] (default: the preset's, else 5 s).
        solver: the solver to run (None: the one each stack document chooses;
            :func:`taskstack.server.sim.session.stack_settings` overrides some of it).
        on_step: called as ``on_step(session, k)`` before step ``k`` (tests inject changes).
        label: the ``preset`` field of the metrics (default the preset's name).
        max_wall_s: stop (between steps) once the run took this long [s]; the metrics then
            say ``truncated`` and count the steps done. A single solve is not interrupted.

    Raises:
        SessionError: the scene cannot be simulated.
    """
    session = Session(preset, solver=solver, capacity=1)
    duration = duration if duration is not None else (preset.duration or DEFAULT_DURATION)
    steps = max(1, round(duration / session.ts))
    session.telemetry = type(session.telemetry)(steps)
    records: list[StepRecord] = []
    settle_heap()  # no full collection of the start-up heap inside a step (heap.py)
    t0 = time.perf_counter()
    for k in range(steps):
        if max_wall_s is not None and time.perf_counter() - t0 > max_wall_s:
            break
        if on_step is not None:
            on_step(session, k)
        records.append(session.step())
    wall = time.perf_counter() - t0
    used = session.solver_settings
    metrics = compute_metrics(
        records,
        preset=label or preset.name,
        method=used.method.value,
        regularization=used.regularization.value,
        ts=session.ts,
        wall_time_s=wall,
        steps_planned=steps,
    )
    return HeadlessRun(
        metrics,
        tuple(records),
        tuple(session.events),
        tuple(session.robot.joint_names),
        tuple(session.arm_joints),
    )


__all__ = [
    "HeadlessRun",
    "SessionError",
    "TargetError",
    "clearance_of",
    "load_target",
    "run_preset",
]
