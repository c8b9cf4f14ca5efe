"""The local engine: N persistent worker processes, one pipe each, cells handed out one by one.

A worker is started once (``spawn``: the same on every OS, no state inherited from the parent)
and keeps its imports, loaded robots and caches for every cell it runs; a cell costs a pickled
message each way. The parent watches each busy worker's pipe and process: a worker that dies
mid-cell is a ``crashed`` cell, one past the cell's hard deadline is killed (``timeout``); both
are replaced by a fresh worker, the others run on.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import time
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from taskstack.server.sweep.cells import Cell
from taskstack.server.sweep.worker import execute, warm_up

HARD_TIMEOUT_GRACE = 5.0  # [s] past a cell's own budget (it stops between steps) before a kill
STOP_WAIT = 5.0  # [s] for a worker to exit when told to stop


def _worker_main(conn: Connection, cell_function: str) -> None:
    warm_up(cell_function)
    conn.send("ready")
    while True:
        payload = conn.recv()
        if payload is None:
            return
        conn.send(execute(cell_function, payload))


@dataclass
class _Worker:
    process: Any  # multiprocessing.Process (spawn context)
    conn: Connection
    cell: Cell | None = None
    deadline: float = 0.0  # [s, monotonic]


class LocalPool:
    """``workers`` processes running ``cell_function`` (``module:name``) on cells.

    Args:
        workers: processes (≥ 1).
        cell_function: the function each cell runs (:data:`.worker.DEFAULT_CELL_FUNCTION`).
        timeout_s: a cell's budget [s]; the hard deadline adds ``grace_s``.
        grace_s: [s] past the budget before a busy worker is killed.
    """

    name = "local"

    def __init__(self, workers: int, cell_function: str, timeout_s: float, *,
                 grace_s: float = HARD_TIMEOUT_GRACE) -> None:  # fmt: skip
        if workers < 1:
            raise ValueError(f"workers: at least 1, got {workers}")
        self._ctx = mp.get_context("spawn")
        self._function = cell_function
        self._hard_timeout = timeout_s + grace_s
        self.workers = workers
        self._pool = [self._start() for _ in range(workers)]
        for w in self._pool:  # all start in parallel; wait for their imports once
            if w.conn.recv() != "ready":
                raise RuntimeError("a sweep worker did not start")

    def _start(self) -> _Worker:
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, args=(child, self._function), daemon=True)
        proc.start()
        child.close()
        return _Worker(proc, parent)

    def _replace(self, w: _Worker) -> None:
        if w.process.is_alive():
            w.process.kill()
        w.process.join(STOP_WAIT)
        w.conn.close()
        fresh = self._start()
        fresh.conn.recv()  # "ready" (a worker that cannot even import fails loudly here)
        self._pool[next(i for i, x in enumerate(self._pool) if x is w)] = fresh

    def map_unordered(self, cells: Iterable[Cell]) -> Iterator[tuple[Cell, dict[str, Any]]]:
        """Run ``cells``; yield ``(cell, row)`` as each finishes."""
        queue = deque(cells)
        while queue or any(w.cell is not None for w in self._pool):
            for w in self._pool:
                if w.cell is None and queue:
                    w.cell = queue.popleft()
                    w.deadline = time.monotonic() + self._hard_timeout
                    w.conn.send(w.cell.payload())
            busy = [w for w in self._pool if w.cell is not None]
            wait_s = max(0.0, min(w.deadline for w in busy) - time.monotonic())
            ready = set(wait([x for w in busy for x in (w.conn, w.process.sentinel)], wait_s))
            for w in busy:
                cell, row = w.cell, None
                assert cell is not None
                if w.conn in ready:
                    try:
                        row = w.conn.recv()
                    except (EOFError, OSError):
                        row = {"status": "crashed", "message": "the worker process died"}
                elif w.process.sentinel in ready:
                    code = w.process.exitcode
                    row = {"status": "crashed", "message": f"the worker exited ({code})"}
                elif time.monotonic() >= w.deadline:
                    row = {"status": "timeout",
                           "message": f"killed after {self._hard_timeout:g} s"}  # fmt: skip
                if row is None:
                    continue
                w.cell = None
                if row["status"] in ("crashed", "timeout") and "cell_wall_s" not in row:
                    self._replace(w)
                yield cell, row

    def close(self) -> None:
        """Stop every worker (told first, killed if it does not go)."""
        for w in self._pool:
            with contextlib.suppress(BrokenPipeError, OSError):
                w.conn.send(None)
        for w in self._pool:
            w.process.join(STOP_WAIT)
            if w.process.is_alive():
                w.process.kill()
                w.process.join(STOP_WAIT)
            w.conn.close()


__all__ = ["HARD_TIMEOUT_GRACE", "LocalPool"]
