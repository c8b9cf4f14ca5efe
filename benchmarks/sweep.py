"""``taskstack bench sweep``: what ``taskstack sweep`` adds to a headless run, and its scaling.

* **start-up**: the engine ready to take cells (local pool: worker processes spawned and their
  imports done; Ray with ``--ray``: a local instance started).
* **dispatch**: an empty cell's round trip (one worker, back to back) and the empty cells per
  second two workers take: the engine's own cost per task, which bounds a cluster's rate.
* **per-cell overhead**: ``--overhead-cells`` cells of a ``--duration`` s headless run of the
  dual-arm preset on one worker; overhead = sweep wall / cells − the runs' own loop time
  (``Metrics.wall_time_s``): session build, metrics, the row, IPC. Target ≤ 10 % of the run.
* **throughput**: the same ``--cells`` cells (perturbed seeds) with 1 and 2 workers, cells/s;
  target ≥ 1.8× with 2 workers (on a machine with 2 free cores).

Prints the table; ``--out`` gets ``sweep.csv``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from taskstack.benchmarks import common
from taskstack.server.sweep.cells import Cell, expand
from taskstack.server.sweep.local_pool import LocalPool
from taskstack.server.sweep.runner import run_sweep
from taskstack.server.sweep.spec import SweepSpec, parse_spec
from taskstack.server.sweep.table import read_table
from taskstack.server.sweep.worker import DEFAULT_CELL_FUNCTION

OVERHEAD_TARGET = 0.10  # per-cell overhead / the run's own time
SPEEDUP_TARGET = 1.8  # throughput with 2 workers / with 1
NOOP_FUNCTION = "taskstack.benchmarks.sweep:noop_cell"
DEFAULT_OUT = "benchmarks/out/sweep"


def noop_cell(cell: dict[str, Any]) -> dict[str, Any]:
    """An empty cell: the engine's cost alone."""
    return {"method": "noop"}


def bench_spec(cells: int, duration: float) -> SweepSpec:
    """``cells`` perturbed runs of the dual-arm preset, ``duration`` [s] each."""
    return parse_spec({"name": "bench", "targets": ["dual_arm_assembly"], "seeds": cells,
                       "axes": {"duration": duration},
                       "perturb": {"start_q_sigma": 0.02, "target_sigma": 0.01}})  # fmt: skip


def _engine(kind: str, workers: int, function: str) -> Any:
    if kind == "ray":
        from taskstack.server.sweep.ray_engine import RayEngine

        return RayEngine("local", workers, function, 600.0)
    return LocalPool(workers, function, 600.0)


def _timed_sweep(engine: Any, spec: SweepSpec, cells: list[Cell]) -> tuple[float, list[dict]]:
    """The cell loop's wall [s] (``SweepReport.wall_s``: the runner's own path, table written,
    summary and plots not timed) of ``cells`` on ``engine``, into a fresh folder; the rows."""
    with tempfile.TemporaryDirectory(prefix="taskstack-bench-sweep-") as tmp:
        report = run_sweep(spec, cells, engine, Path(tmp), progress=False, summary=False)
        rows = read_table(Path(tmp))
    return report.wall_s, rows


def measure(kind: str, *, cells: int, overhead_cells: int, duration: float,
            noop: int) -> list[dict[str, Any]]:  # fmt: skip
    """Every measure of one engine (``local`` or ``ray``) as table rows."""
    out: list[dict[str, Any]] = []

    def add(measure_: str, workers: int, n: int, value: float, unit: str,
            target: str = "", met: bool | None = None) -> None:  # fmt: skip
        out.append({"engine": kind, "measure": measure_, "workers": workers, "cells": n,
                    "value": value, "unit": unit, "target": target,
                    "met": {None: "—", True: "met", False: "missed"}[met]})  # fmt: skip

    spec = bench_spec(max(cells, overhead_cells) + 1, duration)
    all_cells = expand(spec)
    warm, sample, batch = all_cells[:1], all_cells[1 : 1 + overhead_cells], all_cells[1:][:cells]
    noops = [Cell(f"noop{i:06d}", {"seed": i}, {"kind": "noop"}) for i in range(noop)]
    rates: dict[int, float] = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        engine = _engine(kind, workers, DEFAULT_CELL_FUNCTION)
        add("start-up", workers, 0, time.perf_counter() - t0, "s")
        try:
            _timed_sweep(engine, spec, warm * workers)  # first-call costs, every worker
            if workers == 1:
                wall, rows = _timed_sweep(engine, spec, sample)
                own = common.mean([r["wall_time_s"] for r in rows])
                per_cell = wall / len(sample)
                add("headless run (own loop time)", 1, len(sample), own, "s")
                add("cell (sweep wall / cells)", 1, len(sample), per_cell, "s")
                ratio = (per_cell - own) / own
                add("per-cell overhead / run", 1, len(sample), 100 * ratio, "%",
                    f"≤ {100 * OVERHEAD_TARGET:.0f} %", ratio <= OVERHEAD_TARGET)  # fmt: skip
            wall, _ = _timed_sweep(engine, spec, batch)
            rates[workers] = len(batch) / wall
            add("throughput", workers, len(batch), rates[workers], "cells/s")
        finally:
            engine.close()
        engine = _engine(kind, workers, NOOP_FUNCTION)
        try:
            _timed_sweep(engine, spec, noops[:workers])
            wall, _ = _timed_sweep(engine, spec, noops)
            if workers == 1:
                add("empty cell round trip", 1, noop, 1e3 * wall / noop, "ms")
            else:
                add("empty cells dispatched", workers, noop, noop / wall, "cells/s")
        finally:
            engine.close()
    speedup = rates[2] / rates[1]
    add("throughput 2 workers / 1", 2, len(batch), speedup, "×", f"≥ {SPEEDUP_TARGET}",
        speedup >= SPEEDUP_TARGET)  # fmt: skip
    return out


def table(rows: list[dict[str, Any]]) -> str:
    """The printed table."""
    keys = ["engine", "measure", "workers", "cells", "value", "unit", "target", "met"]
    return common.format_table(keys, [[r[k] for k in keys] for r in rows])


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cells", type=int, default=12, help="cells of the throughput runs")
    p.add_argument("--overhead-cells", type=int, default=6, help="cells of the overhead run")
    p.add_argument("--duration", type=float, default=5.0, help="simulated time per cell [s]")
    p.add_argument("--noop", type=int, default=400, help="empty cells of the dispatch measure")
    p.add_argument("--ray", action="store_true", help="also measure Ray (a local instance)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")


def run(args: argparse.Namespace) -> int:
    """Measure, print the table, write ``sweep.csv``."""
    if min(args.cells, args.overhead_cells, args.noop) < 1 or not args.duration > 0:
        print(
            "taskstack bench sweep: --cells, --overhead-cells, --noop ≥ 1, --duration > 0",
            file=sys.stderr,
        )
        return 2
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    sizes = {"cells": args.cells, "overhead_cells": args.overhead_cells,
             "duration": args.duration, "noop": args.noop}  # fmt: skip
    rows = measure("local", **sizes)
    if args.ray:
        rows += measure("ray", **sizes)
    title = "taskstack bench sweep: per-cell overhead and scaling of taskstack sweep"
    print(f"{title}\n{'=' * len(title)}")
    print(f"dual_arm_assembly, {args.duration:g} s runs; Python {platform.python_version()}, "
          f"{os.cpu_count()} CPUs, load average {load:.2f} at the start.\n")  # fmt: skip
    print(table(rows))
    path = common.write_csv(common.out_dir(args.out) / "sweep.csv", rows)
    print(f"\nwrote {path}")
    return 0
