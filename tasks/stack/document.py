"""The task-stack document (JSON / YAML; later ``PUT /api/stack``), validated with pydantic v2.

Its shape and the rules every task follows: :class:`StackDocument`.
"""

from __future__ import annotations

import importlib
import json
import pkgutil
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, model_validator
from taskstack.errors import FieldError
from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.limits import MAX_GAMMA, MAX_LEVELS, MAX_MAGNITUDE, MAX_TASKS, MAX_TS
from taskstack.robot.robot import Robot
from taskstack.stack.task import TaskSpec

_NOT_TASK_MODULES = {"document", "build", "normalize", "context", "task", "limit", "edits",
                     "drawing", "conflict", "kernels", "_row_kernels"}  # fmt: skip


def _walk(cls: type) -> Iterator[type]:
    for sub in cls.__subclasses__():
        yield sub
        yield from _walk(sub)


def _discover_task_specs() -> dict[str, type[TaskSpec]]:
    """Import every module of ``taskstack.stack``; collect the TaskSpec classes with a ``type``."""
    pkg = importlib.import_module("taskstack.stack")
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name not in _NOT_TASK_MODULES:
            importlib.import_module(f"taskstack.stack.{info.name}")
    found: dict[str, type[TaskSpec]] = {}
    for cls in _walk(TaskSpec):
        field = cls.model_fields.get("type")
        if field is None:
            continue
        (tag,) = field.annotation.__args__  # type: ignore[union-attr]
        if tag in found and found[tag] is not cls:
            raise TypeError(f"task type {tag!r} is defined twice: {found[tag]} and {cls}")
        found[tag] = cls
    return dict(sorted(found.items()))


TASK_TYPES: dict[str, type[TaskSpec]] = _discover_task_specs()
"""Every task type of the library, by its document tag."""

TaskSpecUnion = Annotated[
    Union[tuple(TASK_TYPES.values())],  # noqa: UP007 — built at import time
    Field(discriminator="type"),
]


class InitialState(BaseModel):
    """Start state: joint positions by name [rad] (others at 0) and progress values [–]."""

    model_config = ConfigDict(extra="forbid")

    q: dict[str, Annotated[float, Field(allow_inf_nan=False)]] = Field(default_factory=dict)
    s: dict[str, Annotated[float, Field(allow_inf_nan=False)]] = Field(default_factory=dict)


class StackSolverSection(BaseModel):
    """The document's ``solver`` section: the solver choice (method, regularisation, QP
    backend, γ: a :class:`taskstack.hlp.settings.SolverSettings` once validated), the control
    period and the optional joint-rate bound."""

    model_config = ConfigDict(extra="forbid", use_enum_values=True)

    method: Method = Method.WLP
    regularization: Regularization = Regularization.L1
    qp_backend: QPBackend = QPBackend.DAQP  # QP solver of hqp and the ℓ2 steps
    ts: Annotated[float, Field(gt=0.0, le=MAX_TS, allow_inf_nan=False)] = 0.005  # [s] period
    # [rad/s²] |q̇ − q̇_prev| ≤ rate_bound·ts on every joint, hard, when set
    rate_bound: Annotated[float, Field(gt=0.0, le=MAX_MAGNITUDE, allow_inf_nan=False)] | None = None
    gamma: Annotated[float, Field(gt=0.0, le=MAX_GAMMA, allow_inf_nan=False)] | None = None


class LevelSpec(BaseModel):
    """One priority level: a name, an optional γ and its tasks."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1, max_length=200)
    gamma: Annotated[float, Field(gt=0.0, le=MAX_GAMMA, allow_inf_nan=False)] | None = None
    tasks: list[TaskSpecUnion] = Field(default_factory=list)


class StackDocument(BaseModel):
    """A whole task stack; ``levels[0]`` is the hard level, the rest relaxable, highest first.

    Shape::

        name: dual_arm_assembly
        robot: dual_iiwa                  # the scene the stack was written for
        start: {q: {...}, s: {...}}       # optional start state (default: q = 0, progress 0)
        variables: [s_left, s_right]      # extra decision variables (progress); optional
        solver:
          method: wlp                     # slp | wlp | wlp-adaptive | dt | hqp
          regularization: l1              # none | l1 | l2 (the core adds the term)
          qp_backend: daqp                # daqp | proxsuite: QPs of hqp and the ℓ2 steps
          ts: 0.005                       # [s] control period Ts
          rate_bound: null                # [rad/s²] optional |q̇ − q̇_prev| ≤ rate_bound·Ts, hard
          gamma: null                     # default γ of levels without their own
        levels:                           # highest priority first; levels[0] is the HARD level
          - name: limits
            tasks:
              - {name: vel, type: joint_velocity_limit, limit: 0.8727}
          - name: level1
            gamma: 150
            tasks: [...]

    Every task has ``name`` (unique in the document), ``type`` and ``enabled`` (default true: a
    disabled task stays in the document and adds no rows); the other fields depend on the type
    (see the ``*Spec`` classes, one per file in ``tasks/stack/``). Errors are
    ``pydantic.ValidationError`` whose location names the field, e.g.
    ``levels.1.tasks.0.frame_position.gain``. Frame and joint names are checked against a robot when
    the document is validated with one (:meth:`StackDocument.for_robot`, done by the builder).
    """

    model_config = ConfigDict(extra="forbid")

    name: str = "stack"
    robot: str | None = None
    # The state the stack starts from (a reset goes back to it); None: the neutral
    # configuration (q = 0) with progress 0. The live session fills in the one it runs from.
    start: InitialState | None = None
    variables: list[str] | None = None
    solver: StackSolverSection = Field(default_factory=StackSolverSection)
    levels: list[LevelSpec] = Field(min_length=1)

    @model_validator(mode="after")
    def _check_names_and_variables(self) -> StackDocument:
        if len(self.levels) > MAX_LEVELS:
            raise FieldError("levels", f"{len(self.levels)} levels, at most {MAX_LEVELS}")
        n_tasks = sum(len(lv.tasks) for lv in self.levels)
        if n_tasks > MAX_TASKS:
            raise FieldError("levels", f"{n_tasks} tasks, at most {MAX_TASKS}")
        seen: dict[str, str] = {}
        level_names: set[str] = set()
        for i, level in enumerate(self.levels):
            if level.name in level_names:
                raise FieldError(f"levels.{i}.name", f"duplicate level name {level.name!r}")
            level_names.add(level.name)
            for j, task in enumerate(level.tasks):
                where = f"levels.{i}.tasks.{j}.name"
                if task.name in seen:
                    raise FieldError(
                        where, f"duplicate task name {task.name!r} (also at {seen[task.name]})"
                    )
                seen[task.name] = where
                if self.variables is not None:
                    for var in task.progress_variables():
                        if var not in self.variables:
                            raise FieldError(
                                f"levels.{i}.tasks.{j}.progress",
                                f"variable {var!r} is not declared in variables {self.variables}",
                            )
        if self.variables is not None and len(set(self.variables)) != len(self.variables):
            raise FieldError("variables", f"duplicate names in {self.variables}")
        return self

    # ----------------------------------------------------------------- layout
    def progress_variables(self) -> tuple[str, ...]:
        """Extra decision variables: ``variables`` if given, else by first use in the levels."""
        if self.variables is not None:
            return tuple(self.variables)
        out: list[str] = []
        for level in self.levels:
            for task in level.tasks:
                for var in task.progress_variables():
                    if var not in out:
                        out.append(var)
        return tuple(out)

    @property
    def hard_level(self) -> LevelSpec:
        return self.levels[0]

    @property
    def relaxable_levels(self) -> list[LevelSpec]:
        return self.levels[1:]

    # ----------------------------------------------------------------- loading
    @classmethod
    def parse(cls, data: dict[str, Any], robot: Robot | None = None) -> StackDocument:
        """Validate a mapping; with ``robot``, frame and joint names are checked too."""
        return cls.model_validate(data, context={"robot": robot} if robot is not None else None)

    @classmethod
    def from_json(cls, text: str, robot: Robot | None = None) -> StackDocument:
        return cls.parse(json.loads(text), robot)

    @classmethod
    def from_yaml(cls, text: str, robot: Robot | None = None) -> StackDocument:
        return cls.parse(yaml.safe_load(text), robot)

    @classmethod
    def load(cls, path: str | Path, robot: Robot | None = None) -> StackDocument:
        """Load a ``.json``, ``.yaml`` or ``.yml`` file."""
        path = Path(path)
        text = path.read_text()
        if path.suffix == ".json":
            return cls.from_json(text, robot)
        return cls.from_yaml(text, robot)

    def for_robot(self, robot: Robot) -> StackDocument:
        """Re-validate against ``robot`` (unknown frames/joints, per-joint vector lengths)."""
        return type(self).parse(self.model_dump(mode="python"), robot)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json", exclude_none=True), sort_keys=False)
