"""The typed channel between the API process and the loop process.

Two pipes. *Commands*: the API sends one :class:`Command` at a time with an ``id``; the loop
answers each with a :class:`Reply` of the same ``id`` between two control steps. *Telemetry*:
the loop sends a :class:`TelemetryBatch` about 30 times a second — every step record since
the previous batch, the latest one with its derived figures, and the loop's status. Both carry
plain dataclasses (pickled); nothing is shared, so neither process can stall the other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from taskstack.hlp.settings import SolverSettings
from taskstack.server.sim.failures import FailureReport
from taskstack.server.sim.phase import Phase
from taskstack.server.sim.telemetry import AppliedFigures, StepRecord
from taskstack.stack import StackDocument

MAIN = "main"  # the robot the stack edits drive
GHOST = "ghost"  # a second robot running another method on the same stack (when on)


# --------------------------------------------------------------------- state
@dataclass(frozen=True)
class SimStatus:
    """Where the live simulation is."""

    preset: str
    model: str
    paused: bool
    running: bool
    step: int  # control steps run since the preset was loaded (all resets)
    t: float  # [s] simulated
    ts: float  # [s] control period
    version: int  # stack version in force
    generation: int  # increments when the session is replaced (preset switch)
    failures: int
    realtime_factor: float | None  # simulated / wall time over the last second
    segment: int = 0  # timeline segment in force (presets with a timeline)
    speed: float = 1.0  # target simulated / wall time (0: as fast as possible)
    step_gap_s: float = 0.0  # [s] longest wall time between two steps since the last batch
    joints_actuated_optimum: int | None = None  # the preset's sparsest joints actuated
    joints: tuple[str, ...] = ()  # the robot's joint names, in the order of q and q̇
    # every command the loop applied (both robots, since it started), by fallback
    applied: dict[str, AppliedFigures] = field(default_factory=dict)
    epoch: int = 0  # increments at every reset and session switch (records of before: stale)
    serial: int = 0  # the loop's count of statuses: a larger one is newer
    failure_counts: FailureReport | None = None  # the main robot's failed steps
    phase: Phase | None = None  # the timeline segment or assembly cycle in force


@dataclass(frozen=True)
class StackView:
    """The stack in force and its version."""

    version: int
    document: StackDocument
    timeline: bool  # still following the preset's timeline (no edit yet)

    @property
    def disabled(self) -> tuple[str, ...]:
        return tuple(sorted(t.name for lv in self.document.levels for t in lv.tasks
                            if not t.enabled))  # fmt: skip


# --------------------------------------------------------------------- commands
@dataclass(frozen=True)
class Command:
    """Base of every command (``id`` pairs it with its reply)."""

    id: int


@dataclass(frozen=True)
class Install(Command):
    """Install ``document`` if the stack in force is still ``base_version``."""

    document: StackDocument
    base_version: int


@dataclass(frozen=True)
class GetStack(Command):
    pass


@dataclass(frozen=True)
class GetStatus(Command):
    pass


@dataclass(frozen=True)
class GetLP(Command):
    """The LP of ``robot``'s last step: its sparsity pattern and which rows are active."""

    robot: str = MAIN


@dataclass(frozen=True)
class Pause(Command):
    pass


@dataclass(frozen=True)
class Resume(Command):
    pass


@dataclass(frozen=True)
class Step(Command):
    n: int = 1


@dataclass(frozen=True)
class SetSpeed(Command):
    """Run at ``factor`` × real time (0: as fast as the steps go — fast-forward)."""

    factor: float


@dataclass(frozen=True)
class Reset(Command):
    """Back to the preset's start state; the stack in force stays."""


@dataclass(frozen=True)
class LoadPreset(Command):
    name: str


@dataclass(frozen=True)
class GetExperiment(Command):
    """The whole experiment as a preset document: scene, start state, stack, timeline."""


@dataclass(frozen=True)
class LoadExperiment(Command):
    """Replace the session by one of ``preset`` (a preset document, as exported)."""

    preset: dict[str, Any]


@dataclass(frozen=True)
class SetGhost(Command):
    """Switch the ghost on, running the solver ``settings`` (None: off)."""

    settings: SolverSettings | None


@dataclass(frozen=True)
class SyncGhost(Command):
    """Put the ghost onto the main robot's state."""


@dataclass(frozen=True)
class Stall(Command):
    """Test hook (only when the loop was started with ``allow_stall``): the next step takes
    ``seconds`` longer, holding the loop process busy."""

    seconds: float


@dataclass(frozen=True)
class SolveBudget(Command):
    """Test hook (only with ``allow_stall``): each step's solve may take ``fraction`` × Ts of
    wall time from now on (tiny: every step fails with ``time_limit``; None: no limit)."""

    fraction: float | None


@dataclass(frozen=True)
class Stop(Command):
    pass


# --------------------------------------------------------------------- replies
@dataclass(frozen=True)
class Reply:
    """``ok`` with a ``value``, or refused with ``errors`` (``(field, message)``) of a
    ``kind`` (see :mod:`taskstack.server.api.errors`)."""

    id: int
    ok: bool
    value: Any = None
    kind: str = ""
    errors: tuple[tuple[str, str], ...] = ()


# --------------------------------------------------------------------- telemetry
@dataclass(frozen=True)
class TelemetryBatch:
    """What the loop sends ~30 times a second."""

    sent: float  # time.time() of sending [s]
    status: SimStatus
    records: dict[str, list[StepRecord]]  # per robot, every step since the previous batch
    latest: dict[str, StepRecord]  # per robot, the last step with its derived figures
    qpos: dict[str, Any]  # per robot, MuJoCo qpos of the last step (the scene draws it)
    events: list[str] = field(default_factory=list)
    ghost: SolverSettings | None = None  # the ghost's solver, while it runs
    stack: StackView | None = None  # the stack in force, when it changed since the last batch
