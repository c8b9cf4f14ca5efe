"""What every engine runs per cell: :func:`execute` (a cell function by name → a table row).

A Python exception inside a cell is the cell's result (status ``error``, the message kept),
never the worker's end: the worker keeps its imports and caches for the next cell. Crashes
(the process dies) and hard timeouts are told apart by the engine, which sees the worker go.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import lru_cache
from importlib import import_module
from typing import Any

CellFunction = Callable[[dict[str, Any]], dict[str, Any]]
DEFAULT_CELL_FUNCTION = "taskstack.server.sweep.worker:run_cell"
MESSAGE_CHARS = 500  # an error's message kept in the table


def run_cell(cell: dict[str, Any]) -> dict[str, Any]:
    """The default cell function: a scene run or a problem solve, by the cell's kind."""
    if cell["job"]["kind"] == "scenes":
        from taskstack.server.sweep.scene_cell import run_scene_cell

        return run_scene_cell(cell)
    from taskstack.server.sweep.problem_cell import run_problem_cell

    return run_problem_cell(cell)


@lru_cache(maxsize=8)
def resolve(name: str) -> CellFunction:
    """The function ``module:attribute``."""
    module, _, attr = name.partition(":")
    return getattr(import_module(module), attr)


def warm_up(name: str) -> None:
    """Import what the cells need once, before the first cell is timed."""
    resolve(name)
    import_module("taskstack.server.sweep.scene_cell")
    import_module("taskstack.server.sweep.problem_cell")


def execute(name: str, cell: dict[str, Any]) -> dict[str, Any]:
    """Run ``cell`` with the cell function ``name``; its row (``status``, ``message``, metrics).

    ``cell_wall_s`` is the whole call here, worker side [s]; the engine's own cost is what a
    sweep adds on top.
    """
    t0 = time.perf_counter()
    try:
        row = dict(resolve(name)(cell))
        row.setdefault("status", "ok")
        row.setdefault("message", "")
    except Exception as err:  # a cell's failure is data, the worker goes on
        row = {"status": "error", "message": f"{type(err).__name__}: {err}"[:MESSAGE_CHARS]}
    row["cell_wall_s"] = time.perf_counter() - t0
    return row


def execute_many(name: str, cells: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """:func:`execute` on each of ``cells`` in turn (a chunk: one engine task, many cells)."""
    return [execute(name, cell) for cell in cells]


__all__ = ["DEFAULT_CELL_FUNCTION", "execute", "execute_many", "resolve", "run_cell", "warm_up"]
