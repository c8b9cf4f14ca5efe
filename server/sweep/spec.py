"""The sweep specification: what to run (scenes or raw problems) over which axes, as YAML.

A spec is validated whole before any cell runs; every mistake is reported as ``field: reason``
(:class:`SpecError`) so the CLI can exit 2 naming it. The shape (``docs/SWEEPS.md``)::

    name: methods_dual_arm
    kind: scenes                  # scenes (headless runs) | problems (raw hierarchical LPs)
    targets: [dual_arm_assembly]  # presets or experiment/stack files (relative to the spec)
    axes:                         # each a value, a list, or {uniform|log_uniform: [lo, hi]}
      method: [wlp-adaptive, slp, dt, hqp]
      duration: 1.0               # [s]
    seeds: 50                     # perturbation seeds 0..49, an axis of its own
    perturb: {start_q_sigma: 0.05, target_sigma: 0.02}
    draws: null                   # null: the full grid; N: N random cells
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from taskstack.errors import FieldError, error_fields
from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.limits import MAX_GAMMA, MAX_LEVELS, MAX_MAGNITUDE, MAX_TS, MAX_VARIABLES

MAX_CELLS = 10_000_000  # a spec expanding beyond this is refused before anything runs
MAX_DURATION = 3600.0  # [s] simulated time of one cell
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
#: Axes with a continuous range (``{uniform: [lo, hi]}`` in a random design) and their bounds.
CONTINUOUS: dict[str, tuple[float, float]] = {
    "gamma": (0.0, MAX_GAMMA), "rate_bound": (0.0, MAX_MAGNITUDE), "ts": (0.0, MAX_TS),
    "duration": (0.0, MAX_DURATION),
}  # fmt: skip
SCENE_AXES = ("method", "regularization", "qp_backend", "gamma", "rate_bound", "ts", "robot",
              "duration")  # fmt: skip
PROBLEM_AXES = ("method", "regularization", "qp_backend", "gamma")


class SpecError(ValueError):
    """An invalid spec; ``fields`` are ``(field, reason)`` pairs."""

    def __init__(self, fields: list[tuple[str, str]]) -> None:
        super().__init__("; ".join(f"{f or '(root)'}: {r}" for f, r in fields))
        self.fields = fields

    @property
    def lines(self) -> list[str]:
        return [f"{f or '(root)'}: {r}" for f, r in self.fields]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Range(_Strict):
    """A continuous axis of a random design: one of ``uniform`` or ``log_uniform`` [lo, hi]."""

    uniform: tuple[float, float] | None = None
    log_uniform: tuple[float, float] | None = None

    @model_validator(mode="after")
    def _one(self) -> Range:
        given = [k for k in ("uniform", "log_uniform") if getattr(self, k) is not None]
        if len(given) != 1:
            raise FieldError("", "give exactly one of uniform, log_uniform")
        lo, hi = getattr(self, given[0])
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
            raise FieldError(given[0], f"need 0 < lo ≤ hi (finite), got [{lo}, {hi}]")
        return self

    @property
    def kind(self) -> str:
        return "uniform" if self.uniform is not None else "log_uniform"

    @property
    def bounds(self) -> tuple[float, float]:
        return self.uniform if self.uniform is not None else self.log_uniform  # type: ignore[return-value]


class Axes(_Strict):
    """The varied settings; an axis left out keeps each target's own value."""

    method: list[Method] | None = None
    regularization: list[Regularization] | None = None
    qp_backend: list[QPBackend] | None = None
    gamma: list[Positive | None] | Range | None = None  # γ of levels without one
    rate_bound: list[Positive | None] | Range | None = None  # [rad/s²] hard joint-rate bound
    ts: list[Positive] | Range | None = None  # [s] control period
    robot: list[str] | None = None  # scene (robot.models) or example robot
    duration: list[Positive] | Range | None = None  # [s] simulated time

    @model_validator(mode="before")
    @classmethod
    def _scalars_to_lists(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return {k: v if isinstance(v, list | dict) else [v] for k, v in data.items()}
        return data

    @model_validator(mode="after")
    def _check(self) -> Axes:
        for name, (_, hi) in CONTINUOUS.items():
            values = getattr(self, name)
            if isinstance(values, Range):
                b = values.bounds[1]
                if b > hi:
                    raise FieldError(f"{name}.{values.kind}", f"at most {hi:g}, got {b:g}")
            elif values is not None:
                for i, v in enumerate(values):
                    if v is not None and v > hi:
                        raise FieldError(f"{name}.{i}", f"at most {hi:g}, got {v:g}")
        for name in SCENE_AXES:
            values = getattr(self, name)
            if isinstance(values, list) and not values:
                raise FieldError(name, "an axis needs at least one value")
        return self

    def given(self) -> dict[str, list[Any] | Range]:
        """The axes the spec names, in :data:`SCENE_AXES` order (enums as their values)."""
        out: dict[str, list[Any] | Range] = {}
        for name in SCENE_AXES:
            v = getattr(self, name)
            if v is not None:
                out[name] = v if isinstance(v, Range) else [getattr(x, "value", x) for x in v]
        return out


class Perturbation(_Strict):
    """How a scene's seed perturbs it (seed 0 perturbs too; σ = 0 switches a part off).

    Start state: every joint of the robot gets ``q += N(0, start_q_sigma²)`` [rad], then is
    clipped to its range shrunk by ``start_margin`` [rad] at each end. Targets: each enabled
    ``frame_position`` target and each ``path_following`` end point gets ``+= N(0,
    target_sigma² I₃)`` [m] (the path start stays: the tool starts on its path).
    """

    start_q_sigma: Annotated[float, Field(ge=0.0, le=math.pi, allow_inf_nan=False)] = 0.0
    start_margin: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 0.05
    target_sigma: Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False)] = 0.0  # [m]

    @property
    def active(self) -> bool:
        return self.start_q_sigma > 0.0 or self.target_sigma > 0.0


class Family(_Strict):
    """The letter's random family (``taskstack.hlp.random_family.random_problem``)."""

    levels: list[Annotated[int, Field(ge=2, le=MAX_LEVELS)]] = Field(min_length=1)
    problems: Annotated[int, Field(ge=1, le=MAX_CELLS)] = 300  # per level count
    n: Annotated[int, Field(ge=1, le=MAX_VARIABLES)] = 25
    m: Annotated[int, Field(ge=1, le=MAX_VARIABLES)] = 25
    rank: Annotated[int, Field(ge=1, le=MAX_VARIABLES)] = 15

    @model_validator(mode="after")
    def _rank(self) -> Family:
        if self.rank > min(self.m, self.n):
            raise FieldError("rank", f"at most min(m, n) = {min(self.m, self.n)}")
        if max(self.levels) > self.m:
            raise FieldError("levels", f"at most m = {self.m} levels (one row each)")
        return self


class SweepSpec(_Strict):
    """A validated spec; ``base`` is the folder relative paths are read from."""

    name: str = Field(default="sweep", min_length=1, max_length=200)
    kind: Literal["scenes", "problems"] = "scenes"
    targets: list[str] = Field(default_factory=list)  # scenes: presets or files
    family: Family | None = None  # problems: the letter's family
    documents: list[str] = Field(default_factory=list)  # problems: problem document files
    axes: Axes = Field(default_factory=Axes)
    seeds: Annotated[int, Field(ge=1, le=MAX_CELLS)] = 1
    perturb: Perturbation = Field(default_factory=Perturbation)
    draws: Annotated[int, Field(ge=1, le=MAX_CELLS)] | None = None
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    timeout_s: Annotated[float, Field(gt=0.0, le=86400.0, allow_inf_nan=False)] = 600.0
    base: Path = Path(".")

    @model_validator(mode="after")
    def _check_kind(self) -> SweepSpec:
        given = self.axes.given()
        if self.kind == "scenes":
            if not self.targets:
                raise FieldError("targets", "a scenes sweep needs at least one preset or file")
            for key in ("family", "documents"):
                if getattr(self, key):
                    raise FieldError(key, "only for kind: problems")
        else:
            if self.family is None and not self.documents:
                raise FieldError("family", "a problems sweep needs a family or documents")
            if self.targets:
                raise FieldError("targets", "only for kind: scenes (use family or documents)")
            for name in given:
                if name not in PROBLEM_AXES:
                    raise FieldError(f"axes.{name}", f"not an axis of problems "
                                     f"({', '.join(PROBLEM_AXES)})")  # fmt: skip
            if self.seeds != 1 or self.perturb.active:
                raise FieldError("perturb" if self.perturb.active else "seeds",
                                 "only for kind: scenes")  # fmt: skip
        if self.draws is None:
            for name, values in given.items():
                if isinstance(values, Range):
                    raise FieldError(f"axes.{name}", "a range needs a random design (draws: N)")
        return self

    def resolve(self, path: str) -> Path:
        """``path`` as given in the spec, read relative to the spec's folder."""
        p = Path(path).expanduser()
        return p if p.is_absolute() else self.base / p


def parse_spec(data: Any, *, base: Path = Path(".")) -> SweepSpec:
    """A spec from its parsed YAML.

    Raises:
        SpecError: naming every offending field.
    """
    if not isinstance(data, dict):
        raise SpecError([("", "a spec is a mapping (name, kind, targets, axes, ...)")])
    if "base" in data:
        raise SpecError([("base", "unknown field")])
    try:
        return SweepSpec.model_validate({**data, "base": base})
    except ValidationError as err:
        raise SpecError(error_fields(err.errors())) from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a spec file.

    Raises:
        SpecError: unreadable file, invalid YAML, or invalid fields.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise SpecError([("", f"cannot read {p}: {err.strerror}")]) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise SpecError([("", f"{p}: not valid YAML: {err}")]) from None
    return parse_spec(data, base=p.resolve().parent)


__all__ = ["Axes", "Family", "Perturbation", "Range", "SpecError", "SweepSpec", "load_spec",
           "parse_spec"]  # fmt: skip
