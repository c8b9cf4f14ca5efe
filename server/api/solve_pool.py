"""Worker processes for ``POST /api/solve``: stateless solves off the API and off the loop.

A solve — and parsing a large body — holds the GIL, so neither runs in the API process: a
:class:`SolvePool` keeps ``workers`` processes (started on first use, at a lower CPU priority
than the simulation loop), each fed one request at a time through a pipe. At most ``workers +
queue`` requests are admitted; more are refused at once (HTTP 429 with ``Retry-After``). A
request has ``time_limit`` seconds from its admission, queueing included: every solver gets what
is left, and a worker still busy past it is killed and replaced (HTTP 504 within the limit +
``KILL_GRACE``). A worker is replaced after ``recycle_after`` requests (memory stays flat).
:class:`SolveLanes` keeps two pools, so that small requests never wait behind a large one.
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing as mp
import os
import threading
import time
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from taskstack.hlp.settings import SolverSettings

SOLVE_WORKERS = 1  # processes per lane (the loop process needs a core of its own)
SOLVE_QUEUE = 4  # requests waiting for a worker beyond the busy ones (small lane)
LARGE_QUEUE = 1  # the same, large lane
KILL_GRACE = 0.8  # [s] past its limit a request's worker is killed (504 within limit + 1 s)
SOLVE_TIME_LIMIT = 10.0  # [s] one request, all its documents
RECYCLE_AFTER = 200  # requests a worker serves before it is replaced
WORKER_NICE = 10  # solves yield the CPU to the simulation loop
WORKER_START_LIMIT = 60.0  # [s] a new worker's imports, with room for a busy host


@dataclass(frozen=True)
class SolveJob:
    """One request: its documents (validated JSON, or the raw body the worker parses and
    checks: :func:`taskstack.server.api.solve_cost.prepare`) and the solver settings."""

    documents: list[dict[str, Any]] | bytes
    settings: SolverSettings
    certificate: bool
    time_limit: float
    stall_s: float = 0.0  # test hook: the worker first sleeps this long (a solver past its limit)


class PoolBusy(Exception):
    """Too many requests at once."""


class PoolTimeout(Exception):
    """The request ran past its time limit."""


class PoolRefused(Exception):
    """The worker refused the request before solving (:class:`~.solve_cost.Refusal`)."""

    def __init__(self, refusal: Any) -> None:
        super().__init__(refusal.items)
        self.refusal = refusal


def solve_job(job: SolveJob, deadline: float) -> list[dict[str, Any]] | dict[str, Any]:
    """The results of ``job`` (what ``taskstack solve`` prints), within ``deadline``: a list
    for a batch or a body of documents, one result for a body of one document.

    Raises:
        RefusedRequest: the body was refused before solving.
    """
    from taskstack.hlp.certificate import certify_result
    from taskstack.hlp.document import ProblemDocument
    from taskstack.hlp.solver import Solver
    from taskstack.server.api.solve_cost import prepare
    from taskstack.server.jsonable import finite_json

    if job.stall_s > 0.0:
        time.sleep(job.stall_s)
    if isinstance(job.documents, bytes):
        docs, batch = prepare(job.documents, job.settings, max(deadline - time.perf_counter(), 0))
    else:
        docs, batch = [ProblemDocument.model_validate(d) for d in job.documents], True
    solver = Solver.from_settings(job.settings)
    out = []
    for doc in docs:
        problem, rb = doc.to_problem(), doc.to_rate_bounds()
        left = max(deadline - time.perf_counter(), 0.0)
        res = solver.solve(problem, rate_bounds=rb, time_limit_s=left)
        if job.certificate:
            out.append(certify_result(problem, res, rate_bounds=rb))
        else:
            out.append(res.to_json())
    return finite_json(out if batch else out[0])


def _worker(conn: Connection) -> None:
    """A worker process: answer jobs until the pipe closes."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the API process stops its workers
    import taskstack.hlp.certificate  # imported before the first job's clock starts
    import taskstack.hlp.solver  # noqa: F401
    from taskstack.server.api.solve_cost import RefusedRequest

    with contextlib.suppress(OSError):
        os.nice(WORKER_NICE)
    try:
        conn.send(("ready", None))  # a request's clock starts after the imports, not before
    except (BrokenPipeError, OSError):
        return
    while True:
        try:
            job: SolveJob = conn.recv()
        except (EOFError, OSError):
            return
        try:
            result: Any = ("ok", solve_job(job, time.perf_counter() + job.time_limit))
        except RefusedRequest as err:
            result = ("refused", err.refusal)
        except Exception as err:  # reported to the request, the worker goes on
            result = ("error", f"{type(err).__name__}: {err}")
        try:
            conn.send(result)
        except (BrokenPipeError, OSError):
            return


class _Worker:
    def __init__(self) -> None:
        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child,), name="taskstack-solve",
                                daemon=True)  # fmt: skip
        self.proc.start()
        child.close()
        self.served = 0
        self.ready = False
        self.started = time.perf_counter()

    def wait_ready(self, within: float = WORKER_START_LIMIT) -> bool:
        """Wait up to ``within`` [s] for the worker's imports (its first message): ready?

        Raises:
            RuntimeError: it did not start within ``WORKER_START_LIMIT`` of its start.
        """
        if self.ready:
            return True
        limit = min(within, WORKER_START_LIMIT - (time.perf_counter() - self.started))
        if not self.conn.poll(max(limit, 0.0)):
            if time.perf_counter() - self.started >= WORKER_START_LIMIT:
                raise RuntimeError("the solve worker did not start")
            return False
        self.conn.recv()
        self.ready = True
        return True

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            self.conn.close()
        if self.proc.is_alive():
            self.proc.terminate()
            self.proc.join(1.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(1.0)


class SolvePool:
    """The bounded worker pool (see the module docstring)."""

    def __init__(
        self,
        *,
        workers: int = SOLVE_WORKERS,
        queue: int = SOLVE_QUEUE,
        time_limit: float = SOLVE_TIME_LIMIT,
        recycle_after: int = RECYCLE_AFTER,
    ) -> None:
        self.workers, self.queue = workers, queue
        self.time_limit, self.recycle_after = time_limit, recycle_after
        self._idle: list[_Worker] = []
        self._count = 0  # workers alive (idle or busy)
        self._admitted = 0
        self._lock = threading.Lock()
        self._free: asyncio.Semaphore | None = None
        self.killed = 0  # workers replaced after a time-out

    def _admit(self) -> None:
        with self._lock:
            if self._admitted >= self.workers + self.queue:
                raise PoolBusy
            self._admitted += 1

    def _release(self) -> None:
        with self._lock:
            self._admitted -= 1

    def _take(self) -> _Worker:
        with self._lock:
            if self._idle:
                return self._idle.pop()
            self._count += 1
        return _Worker()

    def _give_back(self, w: _Worker) -> None:
        if w.served >= self.recycle_after:
            w.stop()
            with self._lock:
                self._count -= 1
            return
        with self._lock:
            self._idle.append(w)

    def pick(self, body_bytes: int) -> SolvePool:
        """The pool for a body of ``body_bytes`` (one lane: itself)."""
        return self

    async def run(self, job: SolveJob) -> Any:
        """The results of ``job`` (see :func:`solve_job`).

        Raises:
            PoolBusy: too many requests are admitted already.
            PoolTimeout: the job ran past ``time_limit`` from its admission (waiting for a
                worker included; a worker still busy was replaced).
            PoolRefused: the worker refused the body before solving.
            RuntimeError: the worker failed (its message).
        """
        self._admit()
        admitted = time.perf_counter()
        try:
            if self._free is None:
                self._free = asyncio.Semaphore(self.workers)
            try:
                await asyncio.wait_for(self._free.acquire(), job.time_limit)
            except TimeoutError:
                raise PoolTimeout from None
            try:
                deadline = admitted + job.time_limit
                if deadline <= time.perf_counter():
                    raise PoolTimeout
                return await asyncio.to_thread(self._run_blocking, job, deadline)
            finally:
                self._free.release()
        finally:
            self._release()

    def _run_blocking(self, job: SolveJob, deadline: float) -> Any:
        """``job`` on a worker, answered or abandoned by ``deadline`` (+ ``KILL_GRACE``)."""
        w = self._take()
        try:
            if not w.wait_ready(deadline - time.perf_counter()):
                self._give_back(w)  # still starting: the next request gets it
                raise PoolTimeout
            w.conn.send(replace(job, time_limit=max(deadline - time.perf_counter(), 0.0)))
            if not w.conn.poll(max(deadline - time.perf_counter(), 0.0) + KILL_GRACE):
                raise PoolTimeout  # solvers stop themselves before that: this one did not
            kind, value = w.conn.recv()
        except PoolTimeout:
            if w.ready:
                self._kill(w)
            raise
        except (EOFError, OSError, RuntimeError) as err:
            self._kill(w)
            raise RuntimeError("the solve worker stopped") from err
        w.served += 1
        self._give_back(w)
        if kind == "refused":
            raise PoolRefused(value)
        if kind != "ok":
            raise RuntimeError(value)
        return value

    def _kill(self, w: _Worker) -> None:
        """Replace ``w``: it is stopped in the background (up to ~2 s: terminate, then kill),
        so the request's 504 goes out now, and a fresh worker starts importing."""
        self.killed += 1
        with self._lock:
            self._count -= 1
        threading.Thread(target=w.stop, name="taskstack-solve-stop", daemon=True).start()
        self.warm()

    def start(self) -> None:
        """Start one worker and wait for its imports (a request's clock then starts warm)."""
        w = self._take()
        try:
            w.wait_ready()
        finally:
            self._give_back(w)

    def warm(self) -> None:
        """Start one worker now (its imports take ~1 s), in the background."""

        def start() -> None:
            w = self._take()
            self._give_back(w)

        threading.Thread(target=start, name="taskstack-solve-warm", daemon=True).start()

    def close(self) -> None:
        with self._lock:
            idle, self._idle = self._idle, []
        for w in idle:
            w.stop()


class SolveLanes:
    """Two pools: bodies under ``LARGE_BODY_BYTES`` in the small lane, the rest in the large
    one, each with its own worker and queue — a large request never delays a small one."""

    def __init__(self, *, time_limit: float = SOLVE_TIME_LIMIT) -> None:
        self.small = SolvePool(queue=SOLVE_QUEUE, time_limit=time_limit)
        self.large = SolvePool(queue=LARGE_QUEUE, time_limit=time_limit)
        self.time_limit = time_limit

    def pick(self, body_bytes: int) -> SolvePool:
        """The lane of a body of ``body_bytes``."""
        from taskstack.server.api.solve_cost import LARGE_BODY_BYTES

        return self.large if body_bytes >= LARGE_BODY_BYTES else self.small

    def warm(self) -> None:
        """Start the small lane's worker now; the large lane starts on first use."""
        self.small.warm()

    def close(self) -> None:
        self.small.close()
        self.large.close()
