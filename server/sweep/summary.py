"""The sweep's summary: a markdown table by method (median and p95 of each metric) and box plots.

Medians and p95 are over the cells that ran (status ``ok``; cells cut by their budget are
counted apart). A problems sweep adds the letter's Table I view: the share of problems each
method solved level for level like SLP, per level count.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from taskstack.server.sweep.table import FIRST

SKIP = {*FIRST, "truncated", "matched", "first_mismatch", "failures_total"}
PLOTS = "plots"


def _method(row: dict[str, Any]) -> str:
    return str(row.get("method") or "?")


def metric_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The numeric metric columns (not an axis, not a flag), by name."""

    def numeric(v: Any) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool)

    return sorted({k for r in rows for k, v in r.items() if k not in SKIP and numeric(v)})


def _values(rows: Sequence[dict[str, Any]], column: str) -> np.ndarray:
    vals = [r.get(column) for r in rows]
    return np.array([float(v) for v in vals if isinstance(v, int | float)], dtype=float)


def _fmt(x: float) -> str:
    if not np.isfinite(x):
        return "-"
    return f"{x:.4g}"


def _counts(rows: Sequence[dict[str, Any]], methods: list[str]) -> list[str]:
    statuses = sorted({str(r.get("status")) for r in rows})
    lines = []
    for status in statuses:
        n = [sum(1 for r in rows if _method(r) == m and r.get("status") == status)
             for m in methods]  # fmt: skip
        lines.append(f"| cells {status} | " + " | ".join(str(k) for k in n) + " |")
    return lines


def _accuracy(rows: Sequence[dict[str, Any]], methods: list[str]) -> list[str]:
    levels = sorted({int(r["levels"]) for r in rows if r.get("levels") is not None})
    if not levels:
        return []
    out = ["", "Matched SLP level by level (share of problems with an SLP answer; letter "
           "Table I):", "", "| levels | " + " | ".join(methods) + " |",
           "|---|" + "---|" * len(methods)]  # fmt: skip
    for lv in levels:
        cells = []
        for m in methods:
            got = [r["matched"] for r in rows if r.get("levels") == lv and _method(r) == m
                   and r.get("matched") is not None]  # fmt: skip
            cells.append(f"{np.mean(got):.4f} ({len(got)})" if got else "-")
        out.append(f"| {lv} | " + " | ".join(cells) + " |")
    return out


def summary_markdown(rows: Sequence[dict[str, Any]], *, title: str) -> str:
    """The summary of ``rows``: one column per method, ``median / p95`` per metric."""
    methods = sorted({_method(r) for r in rows})
    ok = [r for r in rows if r.get("status") == "ok"]
    lines = [f"# Sweep {title}", "", f"{len(rows)} cells; per metric: median / p95 over the "
             "cells that ran (status ok).", "", "| metric | " + " | ".join(methods) + " |",
             "|---|" + "---|" * len(methods)]  # fmt: skip
    lines += _counts(rows, methods)
    for column in metric_columns(ok):
        cells = []
        for m in methods:
            v = _values([r for r in ok if _method(r) == m], column)
            cells.append(f"{_fmt(np.median(v))} / {_fmt(np.percentile(v, 95))}" if v.size
                         else "-")  # fmt: skip
        lines.append(f"| {column} | " + " | ".join(cells) + " |")
    lines += _accuracy(rows, methods)
    return "\n".join(lines) + "\n"


def write_plots(rows: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """One PNG per metric: a box per method over the cells that ran; the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("status") == "ok"]
    methods = sorted({_method(r) for r in ok})
    folder = out / PLOTS
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for column in metric_columns(ok):
        data = [_values([r for r in ok if _method(r) == m], column) for m in methods]
        if not any(d.size for d in data):
            continue
        fig, ax = plt.subplots(figsize=(1.2 + 1.1 * len(methods), 3.2))
        ax.boxplot([d if d.size else [np.nan] for d in data], tick_labels=methods)
        ax.set_title(column, fontsize=9)
        ax.tick_params(labelsize=8)
        fig.tight_layout()
        path = folder / f"{column.replace('/', '_')}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


__all__ = ["metric_columns", "summary_markdown", "write_plots"]
