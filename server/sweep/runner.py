"""Run a spec's cells on an engine into ``OUT/``: the table, the summary and the plots.

Cells already in the table are skipped (a rerun resumes; ``retry_failed`` reruns those not
``ok``). A cell that crashed or timed out is retried once, after the first pass; its row keeps
the last status and ``attempts``. The table is rewritten every few seconds while cells finish,
so an interrupted sweep loses at most those seconds (longer apart for a table that takes over
0.5 s to write).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from taskstack.server.sweep.cells import Cell
from taskstack.server.sweep.spec import SweepSpec
from taskstack.server.sweep.summary import summary_markdown, write_plots
from taskstack.server.sweep.table import read_table, write_table

RETRIED = ("crashed", "timeout")  # statuses retried once (an ``error`` is deterministic)
CHECKPOINT_S = 5.0  # [s] between rewrites of the table while cells finish (at least)
CHECKPOINT_SHARE = 0.1  # most of the sweep's wall time spent rewriting a large table
SUMMARY = "summary.md"


class Engine(Protocol):
    """Runs cells: the local pool (:mod:`.local_pool`) or Ray (:mod:`.ray_engine`)."""

    name: str
    workers: int

    def map_unordered(self, cells: Iterable[Cell]) -> Iterable[tuple[Cell, dict[str, Any]]]: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class SweepReport:
    """What a sweep did."""

    table: Path
    summary: Path
    cells: int  # in the spec
    skipped: int  # already in the table
    ran: int  # cells run now (retries not counted twice)
    failed: int  # rows of this run whose status is not ok
    retried: int
    wall_s: float  # [s] running the cells (engine start-up excluded)


def _row(cell: Cell, result: dict[str, Any], attempts: int) -> dict[str, Any]:
    return {"cell_id": cell.id, "attempts": attempts, **cell.axes, **result}


class _Progress:
    """A tqdm bar with cells done, failed and the rate (cells/s)."""

    def __init__(self, total: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.failed = 0
        self.bar = tqdm(total=total, unit="cell", desc="sweep", disable=not enabled,
                        dynamic_ncols=True)  # fmt: skip

    def update(self, row: dict[str, Any], *, counts: bool = True) -> None:
        self.failed += row.get("status") != "ok"
        self.bar.set_postfix(failed=self.failed, refresh=False)
        self.bar.update(1 if counts else 0)

    def close(self) -> None:
        self.bar.close()


def run_sweep(spec: SweepSpec, cells: list[Cell], engine: Engine, out: Path, *,
              retry_failed: bool = False, progress: bool = True,
              summary: bool = True) -> SweepReport:  # fmt: skip
    """Run the ``cells`` of ``spec`` not yet in ``out``'s table; write the table, and with
    ``summary`` the summary and plots of the spec's cells."""
    out.mkdir(parents=True, exist_ok=True)
    wanted = {c.id for c in cells}
    old = {r["cell_id"]: r for r in read_table(out)}
    keep = {k: r for k, r in old.items() if not (retry_failed and r.get("status") != "ok")}
    todo = [c for c in cells if c.id not in keep]
    rows = dict(keep)
    bar = _Progress(len(todo), progress)
    t0 = last = time.perf_counter()
    interval = CHECKPOINT_S
    retry: list[Cell] = []
    try:
        for attempt, batch in ((1, todo), (2, retry)):
            for cell, result in engine.map_unordered(batch):
                row = _row(cell, result, attempt)
                rows[cell.id] = row
                if attempt == 1 and row["status"] in RETRIED:
                    retry.append(cell)
                    bar.failed += 1
                    bar.bar.set_postfix(failed=bar.failed, retrying=len(retry), refresh=True)
                else:
                    if attempt == 2:
                        bar.failed -= 1  # counted on its first attempt
                    bar.update(row)
                if time.perf_counter() - last > interval:
                    began = time.perf_counter()
                    write_table(rows.values(), out)
                    last = time.perf_counter()
                    interval = max(CHECKPOINT_S, (last - began) / CHECKPOINT_SHARE)
    finally:
        bar.close()
        table = write_table(rows.values(), out)
    wall = time.perf_counter() - t0
    mine = [rows[k] for k in sorted(wanted) if k in rows]
    path = out / SUMMARY
    if summary:
        path.write_text(summary_markdown(mine, title=spec.name), encoding="utf-8")
        write_plots(mine, out)
    failed = sum(1 for c in todo if rows[c.id].get("status") != "ok")
    return SweepReport(table, path, len(cells), len(cells) - len(todo), len(todo), failed,
                       len(retry), wall)  # fmt: skip


__all__ = ["Engine", "SweepReport", "run_sweep"]
