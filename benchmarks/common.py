"""Shared helpers of the benchmarks: output dir, CSV, tables, statistics, correctness.

Timing vocabulary used by every benchmark header:

* **wall** — ``SolveResult.wall_time_s``: the whole ``Solver.solve`` call (elastic
  model build, every LP/QP solve of the call including verification and
  fallback solves, result extraction). Constructing the ``Solver`` is not in it.
* **solver** — ``SolveResult.solver_time_s``: time inside the HiGHS ``run`` /
  QP ``solve`` calls, or in the kept-basis check that answered an LP solve instead of a
  run, summed over the call's solves.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from taskstack.hlp.compare import levels_match
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Method
from taskstack.tolerances import LEVEL_MATCH_ABS, LEVEL_MATCH_REL

T = TypeVar("T")
M = TypeVar("M")

DEFAULT_OUT = Path("benchmarks/out")

TIMING_NOTE = (
    "wall = SolveResult.wall_time_s: the whole Solver.solve call (elastic-model build, every "
    "LP/QP solve incl. verification/fallback solves, extraction; Solver construction excluded). "
    "solver = SolveResult.solver_time_s: time inside HiGHS run / QP solve calls, or in the "
    "kept-basis check that answered an LP solve instead of a run."
)


def out_dir(path: str | Path | None) -> Path:
    """Create (if needed) and return the output directory (default ``benchmarks/out``)."""
    p = Path(path) if path is not None else DEFAULT_OUT
    p.mkdir(parents=True, exist_ok=True)
    return p


def write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> Path:
    """Write ``rows`` (dicts with the same keys, first row's order) as CSV."""
    fields: list[str] = []
    for row in rows:
        fields.extend(k for k in row if k not in fields)
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _csv_value(row.get(k)) for k in fields})
    return path


def _csv_value(v: Any) -> Any:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    if isinstance(v, tuple | list):
        return " ".join(str(_csv_value(x)) for x in v)
    return "" if v is None else v


def format_table(headers: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A markdown table with right-aligned numbers and left-aligned text."""
    body = [[_cell(c) for c in r] for r in rows]
    widths = [max([len(h)] + [len(r[i]) for r in body]) for i, h in enumerate(headers)]
    numeric = [all(_is_num(r[i]) for r in body) if body else False for i in range(len(headers))]

    def line(cells: Sequence[str]) -> str:
        parts = [c.rjust(w) if num else c.ljust(w)
                 for c, w, num in zip(cells, widths, numeric, strict=True)]  # fmt: skip
        return "| " + " | ".join(parts) + " |"

    sep = "|" + "|".join(("-" * (w + 1) + ":") if num else ("-" * (w + 2))
                         for w, num in zip(widths, numeric, strict=True)) + "|"  # fmt: skip
    return "\n".join([line(headers), sep, *(line(r) for r in body)])


def _cell(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "—"
        if v == 0.0 or 1e-3 <= abs(v) < 1e5:
            return f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"
        return f"{v:.3g}"
    return str(v)


def _is_num(s: str) -> bool:
    if s == "—":
        return True
    try:
        float(s.rstrip("×%"))
    except ValueError:
        return False
    return True


def header(title: str, lines: Sequence[str]) -> str:
    """A benchmark's printed header: title, what was measured, timing note."""
    bar = "=" * len(title)
    return "\n".join([title, bar, *lines, TIMING_NOTE, ""])


def progress(items: Iterable[T], *, total: int | None = None, desc: str = "",
             enabled: bool = True) -> Iterator[T]:  # fmt: skip
    """A tqdm progress bar on stderr (plain iteration when disabled)."""
    if not enabled:
        yield from items
        return
    from tqdm import tqdm

    yield from tqdm(items, total=total, desc=desc, leave=False, dynamic_ncols=True)


def level_errors(res: SolveResult, ref: SolveResult) -> np.ndarray:
    """``|v_k − v_k^ref|`` per level (NaN when either has no x)."""
    v = np.asarray(res.violations, dtype=float)
    r = np.asarray(ref.violations, dtype=float)
    if v.shape != r.shape or not (res.ok and ref.ok):
        return np.full(max(v.size, r.size), np.nan)
    return np.abs(v - r)


def matches(res: SolveResult, ref: SolveResult, *, abs_tol: float = LEVEL_MATCH_ABS,
            rel_tol: float = LEVEL_MATCH_REL) -> bool:  # fmt: skip
    """Level-wise match (``taskstack.hlp.compare``); a non-optimal ``res`` never matches."""
    if not (res.ok and ref.ok) or len(res.violations) != len(ref.violations):
        return False
    return levels_match(res.violations, ref.violations, abs_tol=abs_tol, rel_tol=rel_tol)


def select_methods(labels: Sequence[str] | None, methods: Sequence[M]) -> tuple[M, ...]:
    """The labelled methods, the reference ``slp`` always first (all when ``labels`` is empty)."""
    if not labels:
        return tuple(methods)
    known = {m.label: m for m in methods}  # type: ignore[attr-defined]
    unknown = [lab for lab in labels if lab not in known]
    if unknown:
        raise ValueError(f"unknown method label(s) {unknown}; known: {list(known)}")
    return (known[Method.SLP], *(known[lab] for lab in labels if lab != Method.SLP))


def add_common_arguments(p: Any, *, seed_help: str = "base seed of the problem streams") -> None:
    """``--seed``, ``--out`` and ``--no-progress``, shared by every benchmark."""
    p.add_argument("--seed", type=int, default=0, help=seed_help)
    p.add_argument("--out", default=str(DEFAULT_OUT), help="output directory")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def save_figure(fig: Any, axes: Sequence[Any], path: Path) -> Path:
    """Grid + legend on every axis, tight layout, write PNG, close."""
    import matplotlib.pyplot as plt

    for ax in axes:
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def mean(xs: Sequence[float]) -> float:
    a = np.asarray(xs, dtype=float)
    return float(a.mean()) if a.size else float("nan")


def median(xs: Sequence[float]) -> float:
    a = np.asarray(xs, dtype=float)
    return float(np.median(a)) if a.size else float("nan")


def percentile(xs: Sequence[float], q: float) -> float:
    a = np.asarray(xs, dtype=float)
    return float(np.percentile(a, q)) if a.size else float("nan")


def pyplot():  # type: ignore[no-untyped-def]
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def emit(text: str, path: Path | None = None) -> None:
    """Print ``text``; also append it to ``path`` when given."""
    print(text, flush=True)
    if path is not None:
        with path.open("a", encoding="utf-8") as fh:
            fh.write(text + "\n")
