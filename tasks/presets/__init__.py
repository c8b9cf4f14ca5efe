"""Preset task stacks (files in this directory): list and load them by name.

A preset is a YAML/JSON file holding a :class:`Preset`: the scene (``model``), a start state,
the stack document and, optionally, a ``timeline`` of priority switches — a list of
``{t_start, levels}``; from ``t_start`` on, ``levels`` replace the relaxable levels of ``stack``
(its level 0, the hard level, and its solver settings stay). :meth:`Preset.stack_at` returns the
stack in force at time t.

    preset = load_preset("didactical")
    robot = preset.make_robot()
    state = preset.initial_state_for(robot)
    doc = preset.stack_at(2.5)
"""

from __future__ import annotations

import bisect
import json
from functools import cache
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator
from taskstack.errors import FieldError
from taskstack.robot.robot import Robot
from taskstack.stack.context import StackState
from taskstack.stack.document import InitialState, LevelSpec, StackDocument

PRESETS_DIR = Path(__file__).resolve().parent
_SUFFIXES = (".yaml", ".yml", ".json")


class TimelineEntry(BaseModel):
    """From ``t_start`` [s] on, the relaxable levels are ``levels`` (highest first)."""

    model_config = ConfigDict(extra="forbid")

    t_start: Annotated[float, Field(ge=0.0)]  # [s]
    levels: list[LevelSpec]


class Preset(BaseModel):
    """A named scene + start state + stack (+ optional timeline of priority switches)."""

    model_config = ConfigDict(extra="forbid")

    name: str
    description: str = ""
    model: str  # a scene of taskstack.robot.models ("dual_iiwa", "iiwa") or an example robot
    duration: Annotated[float, Field(gt=0.0)] | None = None  # [s]
    # The sparsest "joints actuated" the tasks allow (the DOF they pin), for plots/reports.
    joints_actuated_optimum: Annotated[int, Field(ge=0)] | None = None
    initial_state: InitialState = Field(default_factory=InitialState)
    stack: StackDocument
    task_sets: dict[str, Any] | None = None  # YAML anchors only; not used after loading
    timeline: list[TimelineEntry] | None = None

    _segments: list[StackDocument] = PrivateAttr(default_factory=list)

    @model_validator(mode="after")
    def _build_segments(self) -> Preset:
        if not self.timeline:
            self._segments = [self.stack]
            return self
        starts = [e.t_start for e in self.timeline]
        if starts[0] != 0.0:
            raise FieldError("timeline.0.t_start", f"the first entry must be 0, not {starts[0]}")
        for i in range(1, len(starts)):
            if starts[i] <= starts[i - 1]:
                raise FieldError(f"timeline.{i}.t_start", f"times must increase ({starts})")
        base = self.stack.model_dump(mode="python")
        segments = []
        for entry in self.timeline:
            data = dict(base)
            data["levels"] = [base["levels"][0]] + [
                lvl.model_dump(mode="python") for lvl in entry.levels
            ]
            segments.append(StackDocument.model_validate(data))
        self._segments = segments
        return self

    # ----------------------------------------------------------------- timeline
    @property
    def switch_times(self) -> list[float]:
        """Start time of every segment [s] (``[0.0]`` without a timeline)."""
        return [e.t_start for e in self.timeline] if self.timeline else [0.0]

    def segment_index(self, t: float) -> int:
        """Index of the segment in force at time ``t`` (t_start_i ≤ t < t_start_{i+1})."""
        return max(0, bisect.bisect_right(self.switch_times, t) - 1)

    def stack_at(self, t: float) -> StackDocument:
        """The stack document in force at time ``t`` [s]."""
        return self._segments[self.segment_index(t)]

    @property
    def segments(self) -> list[StackDocument]:
        """One stack document per timeline segment (just ``[stack]`` without a timeline)."""
        return list(self._segments)

    # ----------------------------------------------------------------- robot and state
    def make_robot(self) -> Robot:
        """A fresh :class:`Robot` of the preset's scene."""
        return Robot.from_model_name(self.model)

    def initial_state_for(self, robot: Robot) -> StackState:
        """Start state as a :class:`StackState` (q in the robot's order, q̇_prev = 0)."""
        return StackState(
            q=robot.q_from_dict(self.initial_state.q),
            qdot_prev=None,
            s=dict(self.initial_state.s),
            t=0.0,
        )


def list_presets() -> list[str]:
    """Names of the preset files in this directory (without suffix), sorted."""
    return sorted(p.stem for p in PRESETS_DIR.iterdir() if p.suffix in _SUFFIXES)


def preset_path(name: str) -> Path:
    for suffix in _SUFFIXES:
        path = PRESETS_DIR / f"{name}{suffix}"
        if path.is_file():
            return path
    raise KeyError(f"unknown preset {name!r}; presets: {list_presets()}")


@cache
def _load_cached(name: str) -> Preset:
    path = preset_path(name)
    text = path.read_text()
    data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    return Preset.model_validate(data)


def load_preset(name: str) -> Preset:
    """Load and validate a preset by name (``"dual_arm_assembly"``, ``"didactical"``)."""
    return _load_cached(name).model_copy(deep=True)


__all__ = [
    "PRESETS_DIR",
    "InitialState",
    "Preset",
    "TimelineEntry",
    "list_presets",
    "load_preset",
    "preset_path",
]
