"""A recorded run as one file: what ``taskstack replay`` and the page's Replay read.

Format ``taskstack-recording`` version 1 (JSON, optionally gzip-compressed — ``.json.gz``):
``experiment`` (the preset document the run started from, as ``GET /api/experiment``),
``ghost`` (its solver, or null), ``preset``, ``ts`` [s], ``joints`` (robot order of every
``q``), ``method`` and ``regularization`` (the solver at the start), ``wall_time_s``,
``stacks`` (``{version, step, document}``: each stack version the run went through and the
first step it ran), ``records`` (one step record per control step, the fields of
``StepRecord.to_json``; q [rad] per step) and ``metrics`` (the figures of ``taskstack run
--metrics``, computed from these records when the recording ended).

The records are parsed back into :class:`StepRecord` so that :func:`recording_metrics` is
:func:`~taskstack.server.sim.metrics.compute_metrics` on the same data: the figures of a replay
are the figures of the run. A bad file is refused with the offending field named.
"""

from __future__ import annotations

import gzip
import io
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from taskstack.server.jsonable import finite_json
from taskstack.server.sim.metrics import Metrics, compute_metrics
from taskstack.server.sim.telemetry import StepRecord

FORMAT = "taskstack-recording"
VERSION = 1
GZIP_MAGIC = b"\x1f\x8b"
MAX_FILE_BYTES = 512 << 20  # a decompressed recording larger than this is refused


class RecordingError(ValueError):
    """A recording that cannot be read: ``field`` names what is wrong (``records.3.q``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}" if field else message)
        self.field, self.message = field, message


@dataclass(frozen=True)
class Recording:
    """A recorded run (see the module docstring for the fields)."""

    experiment: dict[str, Any]
    ghost: dict[str, Any] | None
    preset: str
    ts: float  # [s]
    joints: tuple[str, ...]
    method: str
    regularization: str
    wall_time_s: float  # [s]
    stacks: tuple[dict[str, Any], ...]
    records: tuple[StepRecord, ...]

    def metrics(self) -> Metrics:
        """The run's figures, as ``taskstack run --metrics`` computes them."""
        return compute_metrics(self.records, preset=self.preset, method=self.method,
                               regularization=self.regularization, ts=self.ts,
                               wall_time_s=self.wall_time_s)  # fmt: skip

    def to_json(self) -> dict[str, Any]:
        """The file's JSON document (non-finite numbers as null)."""
        return finite_json({
            "format": FORMAT, "version": VERSION, "experiment": self.experiment,
            "ghost": self.ghost, "preset": self.preset, "ts": self.ts,
            "joints": list(self.joints), "method": self.method,
            "regularization": self.regularization, "wall_time_s": self.wall_time_s,
            "stacks": list(self.stacks), "records": [r.to_json() for r in self.records],
            "metrics": self.metrics().to_json(),
        })  # fmt: skip


def _num(v: Any) -> float:
    if v is None:
        return math.nan  # JSON's null: a non-finite figure
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f"expected a number, got {type(v).__name__}")
    return float(v)


def _int(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError(f"expected an integer, got {type(v).__name__}")
    return v


def _str(v: Any) -> str:
    if not isinstance(v, str):
        raise ValueError(f"expected a string, got {type(v).__name__}")
    return v


def _vec(v: Any) -> np.ndarray:
    if not isinstance(v, list):
        raise ValueError(f"expected a list of numbers, got {type(v).__name__}")
    return np.array([_num(x) for x in v], dtype=float)


def _nums(v: Any) -> dict[str, float]:
    if not isinstance(v, dict):
        raise ValueError(f"expected an object of numbers, got {type(v).__name__}")
    return {_str(k): _num(x) for k, x in v.items()}


def _vec3s(v: Any) -> dict[str, tuple[float, float, float]]:
    if not isinstance(v, dict):
        raise ValueError(f"expected an object of 3-vectors, got {type(v).__name__}")
    out = {}
    for k, x in v.items():
        a = _vec(x)
        if a.shape != (3,):
            raise ValueError(f"{k}: expected 3 numbers, got {a.size}")
        out[_str(k)] = (float(a[0]), float(a[1]), float(a[2]))
    return out


def _optional_bool(v: Any) -> bool | None:
    if v is not None and not isinstance(v, bool):
        raise ValueError(f"expected true, false or null, got {type(v).__name__}")
    return v


def _bool(v: Any) -> bool:
    if not isinstance(v, bool):
        raise ValueError(f"expected true or false, got {type(v).__name__}")
    return v


def _conflict(v: Any) -> tuple[dict[str, Any], ...]:
    if not isinstance(v, list) or not all(isinstance(c, dict) for c in v):
        raise ValueError("expected a list of objects")
    return tuple(dict(c) for c in v)


# StepRecord field → (its JSON key, parser, required); the keys StepRecord.to_json writes.
_FIELDS: dict[str, tuple[str, Callable[[Any], Any], bool]] = {
    "step": ("step", _int, True),
    "t": ("t", _num, True),
    "q": ("q", _vec, True),
    "qdot_meas": ("qdot_meas", _vec, True),
    "qdot_cmd": ("qdot_cmd", _vec, True),
    "progress": ("progress", _nums, True),
    "progress_rate": ("progress_rate", _nums, True),
    "level_names": ("levels", lambda v: tuple(_str(x) for x in _list(v)), True),
    "violations": ("violations", lambda v: tuple(_num(x) for x in _list(v)), True),
    "joints_actuated": ("joints_actuated", _int, True),
    "status": ("status", _str, True),
    "ok": ("ok", _bool, True),
    "solver_time_s": ("solver_time_s", _num, True),
    "solve_wall_time_s": ("solve_wall_time_s", _num, True),
    "control_time_s": ("control_time_s", _num, True),
    "step_time_s": ("step_time_s", _num, True),
    "distances": ("distances", _nums, False),
    "frame_velocity_cmd": ("frame_velocity_cmd", _vec3s, False),
    "frame_velocity_meas": ("frame_velocity_meas", _vec3s, False),
    "hard_violation": ("hard_violation", _num, False),
    "hard_violation_by_task": ("hard_violation_by_task", _nums, False),
    "joint_limit_violation": ("joint_limit_violation", _num, False),
    "segment": ("segment", _int, False),
    "event": ("event", _str, False),
    "solves": ("solves", _int, False),
    "verification": ("verification", lambda v: None if v is None else _str(v), False),
    "measured": ("measured", _bool, False),
    "fallback": ("fallback", _str, False),
    "hard_satisfiable": ("hard_satisfiable", _optional_bool, False),
    "conflict": ("conflict", _conflict, False),
    "failure": ("failure", _str, False),
    "stack_version": ("stack_version", _int, False),
}


def _list(v: Any) -> list[Any]:
    if not isinstance(v, list):
        raise ValueError(f"expected a list, got {type(v).__name__}")
    return v


def record_from_json(data: Any, where: str = "record") -> StepRecord:
    """The :class:`StepRecord` of ``StepRecord.to_json`` output (null → NaN).

    Raises:
        RecordingError: naming ``where.<key>`` and why.
    """
    if not isinstance(data, dict):
        raise RecordingError(where, "expected an object (a step record)")
    fields: dict[str, Any] = {}
    for name, (key, parse, required) in _FIELDS.items():
        if key not in data:
            if required:
                raise RecordingError(f"{where}.{key}", "missing")
            continue
        try:
            fields[name] = parse(data[key])
        except ValueError as err:
            raise RecordingError(f"{where}.{key}", str(err)) from None
    rec = StepRecord(**fields)
    if len(rec.violations) != len(rec.level_names):
        raise RecordingError(f"{where}.violations", f"{len(rec.violations)} values for "
                             f"{len(rec.level_names)} levels")  # fmt: skip
    return rec


def _field(data: dict[str, Any], key: str, parse: Callable[[Any], Any]) -> Any:
    if key not in data:
        raise RecordingError(key, "missing")
    try:
        return parse(data[key])
    except ValueError as err:
        raise RecordingError(key, str(err)) from None


def _object(v: Any) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise ValueError(f"expected an object, got {type(v).__name__}")
    return v


def recording_from_json(data: Any) -> Recording:
    """A :class:`Recording` from its JSON document (``metrics`` is recomputed, not read).

    Raises:
        RecordingError: naming the offending field and why.
    """
    if not isinstance(data, dict):
        raise RecordingError("", "expected a JSON object (a taskstack recording)")
    if data.get("format") != FORMAT:
        raise RecordingError("format", f"expected {FORMAT!r}, got {data.get('format')!r}")
    if data.get("version") != VERSION:
        raise RecordingError("version", f"expected {VERSION}, got {data.get('version')!r}")
    ts = _field(data, "ts", _num)
    if not ts > 0:
        raise RecordingError("ts", f"the control period must be > 0, got {ts}")
    ghost = data.get("ghost")
    if ghost is not None and not isinstance(ghost, dict):
        raise RecordingError("ghost", "expected an object or null")
    stacks = _field(data, "stacks", _list)
    for i, s in enumerate(stacks):
        if not isinstance(s, dict) or not isinstance(s.get("document"), dict):
            raise RecordingError(f"stacks.{i}", "expected {version, step, document}")
    raw = _field(data, "records", _list)
    joints = tuple(_str(j) for j in _field(data, "joints", _list))
    records = tuple(record_from_json(r, f"records.{i}") for i, r in enumerate(raw))
    for i, r in enumerate(records):
        if r.q.size != len(joints):
            raise RecordingError(f"records.{i}.q", f"{r.q.size} values for {len(joints)} joints")
    return Recording(
        experiment=_field(data, "experiment", _object), ghost=ghost,
        preset=_field(data, "preset", _str), ts=ts, joints=joints,
        method=_field(data, "method", _str), regularization=_field(data, "regularization", _str),
        wall_time_s=_field(data, "wall_time_s", _num), stacks=tuple(stacks), records=records,
    )  # fmt: skip


def dumps(recording: Recording, *, compress: bool = False) -> bytes:
    """The file's bytes: JSON, gzip-compressed when ``compress``."""
    text = json.dumps(recording.to_json(), allow_nan=False, separators=(",", ":"))
    raw = text.encode("utf-8")
    return gzip.compress(raw, mtime=0) if compress else raw


def loads(raw: bytes) -> Recording:
    """A recording from a file's bytes (JSON or gzip-compressed JSON).

    Raises:
        RecordingError: not gzip/JSON, too large, or an invalid document.
    """
    if raw[:2] == GZIP_MAGIC:
        try:
            with gzip.GzipFile(fileobj=io.BytesIO(raw)) as f:
                raw = f.read(MAX_FILE_BYTES + 1)
        except (OSError, EOFError) as err:
            raise RecordingError("", f"not a readable gzip file: {err}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise RecordingError("", f"larger than {MAX_FILE_BYTES >> 20} MiB of JSON")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise RecordingError("", f"not valid JSON: {err}") from None
    return recording_from_json(data)


def load(path: str | Path) -> Recording:
    """Read a recording file (``.json`` or ``.json.gz``).

    Raises:
        RecordingError: unreadable or invalid (the message names the field).
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise RecordingError("", f"cannot read {path}: {err.strerror}") from None
    return loads(raw)


def from_records(
    records: Sequence[StepRecord],
    *,
    experiment: dict[str, Any],
    ts: float,
    joints: Sequence[str],
    method: str,
    regularization: str,
    wall_time_s: float,
    stacks: Sequence[dict[str, Any]] = (),
    ghost: dict[str, Any] | None = None,
) -> Recording:
    """A recording of ``records`` (oldest first) run from ``experiment``."""
    return Recording(experiment=experiment, ghost=ghost, preset=str(experiment.get("name", "")),
                     ts=ts, joints=tuple(joints), method=method, regularization=regularization,
                     wall_time_s=wall_time_s, stacks=tuple(stacks),
                     records=tuple(records))  # fmt: skip
