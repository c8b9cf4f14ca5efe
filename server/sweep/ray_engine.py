"""The distributed engine: Ray tasks (``--ray auto|ADDRESS|local``), imported only when asked.

A Ray task runs ``chunk`` cells (:func:`.worker.execute_many`) on one CPU, without Ray's retry:
the runner retries a crashed or timed-out cell once, as on every engine. Chunks spread Ray's
per-task cost at the driver (docs/ARCHITECTURE.md, Sweeps) for clusters that finish more
cells per second than one driver dispatches. Ray reuses its worker processes: imports and
caches persist between cells. At most one task per cluster CPU is in flight, so a task's clock
starts about when it runs; one past its hard deadline (``chunk`` cells' worth) is cancelled
with ``force`` (Ray kills the worker) and each of its cells recorded as timed out.

``local`` starts a Ray instance here with ``workers`` CPUs; ``auto`` joins the cluster of this
node (``ray start`` ran here); anything else is a ``ray.init`` address (``HEAD:6379``,
``ray://HEAD:10001``).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator
from typing import Any

from taskstack.server.sweep.cells import Cell
from taskstack.server.sweep.local_pool import HARD_TIMEOUT_GRACE
from taskstack.server.sweep.worker import execute_many

EXTRA = "ray"  # pip install 'taskstack[ray]'


class RayEngine:
    """Cells as Ray tasks on the cluster at ``address`` (see the module docstring)."""

    name = "ray"

    def __init__(self, address: str, workers: int | None, cell_function: str,
                 timeout_s: float, *, chunk: int = 1) -> None:  # fmt: skip
        try:
            import ray
        except ModuleNotFoundError:
            raise RuntimeError(f"--ray needs Ray: pip install 'taskstack[{EXTRA}]'") from None
        self._ray = ray
        self._owns = not ray.is_initialized()
        if self._owns and address == "local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                     configure_logging=False)  # fmt: skip
        elif self._owns:  # a cluster (or Ray Client) accepts its own options only
            ray.init(address=address)
        if chunk < 1:
            raise ValueError(f"chunk: at least 1, got {chunk}")
        self._task = ray.remote(num_cpus=1, max_retries=0)(execute_many)
        self._function = cell_function
        self._chunk = chunk
        self._hard_timeout = chunk * timeout_s + HARD_TIMEOUT_GRACE
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))

    def map_unordered(self, cells: Iterable[Cell]) -> Iterator[tuple[Cell, dict[str, Any]]]:
        """Run ``cells``; yield ``(cell, row)`` as each finishes."""
        ray = self._ray
        pending = list(cells)
        chunks = [pending[i : i + self._chunk] for i in range(0, len(pending), self._chunk)]
        chunks.reverse()
        running: dict[Any, tuple[list[Cell], float]] = {}
        while chunks or running:
            while chunks and len(running) < self.workers:
                batch = chunks.pop()
                ref = self._task.remote(self._function, [c.payload() for c in batch])
                running[ref] = (batch, time.monotonic() + self._hard_timeout)
            first = min(d for _, d in running.values())
            ready, _ = ray.wait(list(running), num_returns=1,
                                timeout=max(0.0, first - time.monotonic()))  # fmt: skip
            for ref in ready:
                batch, _ = running.pop(ref)
                yield from zip(batch, self._rows(ref, len(batch)), strict=True)
            now = time.monotonic()
            for ref, (batch, deadline) in list(running.items()):
                if now >= deadline:
                    ray.cancel(ref, force=True)
                    running.pop(ref)
                    msg = f"cancelled after {self._hard_timeout:g} s"
                    yield from ((c, {"status": "timeout", "message": msg}) for c in batch)

    def _rows(self, ref: Any, n: int) -> list[dict[str, Any]]:
        """The chunk's ``n`` rows, or its failure once per cell."""
        ray = self._ray
        try:
            return ray.get(ref)
        except ray.exceptions.TaskCancelledError:
            failure = {"status": "timeout", "message": "cancelled"}
        except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as err:
            failure = {"status": "crashed", "message": f"{type(err).__name__}"}
        except ray.exceptions.RayError as err:
            failure = {"status": "crashed", "message": f"{type(err).__name__}: {err}"[:500]}
        return [dict(failure) for _ in range(n)]

    def close(self) -> None:
        """Leave the cluster (and stop the local instance this engine started)."""
        if self._owns:
            self._ray.shutdown()


__all__ = ["RayEngine"]
