"""The results table: a row per cell, Parquet when pyarrow is installed, else CSV.

Rows are sorted by cell id and columns come in a fixed order (id and status, the axes, then the
metrics by name), so the same cells give the same file on every engine. Measured times differ
from run to run; :func:`without_timings` drops them to compare two tables.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable, Sequence
from importlib.util import find_spec
from pathlib import Path
from typing import Any

PARQUET = "cells.parquet"
CSV = "cells.csv"
FIRST = ("cell_id", "status", "attempts", "message", "kind", "target", "seed", "levels",
         "problem", "method", "regularization", "qp_backend", "gamma", "rate_bound", "ts",
         "robot", "duration")  # fmt: skip
TIMING_NAMES = ("wall_time_s", "real_time_factor", "cell_wall_s")  # besides *_time_us_* / *_ms


def is_timing(column: str) -> bool:
    """A measured time (differs between runs of the same cell)."""
    return column in TIMING_NAMES or "_time_us" in column or column.endswith("_time_ms")


def columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The table's columns: :data:`FIRST` that occur, then every other by name."""
    seen = {k for r in rows for k in r}
    return [c for c in FIRST if c in seen] + sorted(seen - set(FIRST))


def has_parquet() -> bool:
    return find_spec("pyarrow") is not None


def table_path(out: Path) -> Path:
    """Where the table of ``out`` is (or will be written)."""
    if (out / PARQUET).exists() or ((not (out / CSV).exists()) and has_parquet()):
        return out / PARQUET
    return out / CSV


def write_table(rows: Iterable[dict[str, Any]], out: Path) -> Path:
    """Write ``rows`` sorted by id (atomically: a crash leaves the last table); the path."""
    ordered = sorted(rows, key=lambda r: r["cell_id"])
    path = table_path(out)
    tmp = path.with_suffix(path.suffix + ".tmp")
    cols = columns(ordered)
    if path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrays = {}
        for c in cols:
            values = [r.get(c) for r in ordered]
            try:
                arrays[c] = pa.array(values)
            except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed kinds: keep them as text
                arrays[c] = pa.array([None if v is None else str(v) for v in values])
        pq.write_table(pa.table(arrays), tmp)
    else:
        with tmp.open("w", newline="", encoding="utf-8") as fh:
            writer = csv.DictWriter(fh, fieldnames=cols)
            writer.writeheader()
            for r in ordered:
                writer.writerow({c: "" if r.get(c) is None else r[c] for c in cols})
    os.replace(tmp, path)
    return path


def _parse(text: str) -> Any:
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_table(out: Path) -> list[dict[str, Any]]:
    """The rows of ``out``'s table (none when there is no table yet)."""
    path = table_path(out)
    if not path.exists():
        return []
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        rows = pq.read_table(path).to_pylist()
        return [{k: v for k, v in r.items() if v is not None} for r in rows]
    with path.open(newline="", encoding="utf-8") as fh:
        return [{k: _parse(v) for k, v in r.items() if v != ""} for r in csv.DictReader(fh)]


def without_timings(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` without measured times (NaN as None): what equal runs must agree on."""

    def clean(v: Any) -> Any:
        return None if isinstance(v, float) and math.isnan(v) else v

    return [{k: clean(v) for k, v in r.items() if not is_timing(k) and clean(v) is not None}
            for r in sorted(rows, key=lambda r: r["cell_id"])]  # fmt: skip


__all__ = ["columns", "is_timing", "read_table", "table_path", "without_timings", "write_table"]
