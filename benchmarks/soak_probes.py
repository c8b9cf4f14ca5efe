"""The soak's two observers, each in a process of its own: the health prober and the WebSocket
listener (the clients' threads would otherwise delay what they measure).

Both only record while the soak runs and send their samples back at its end; the main process
then judges them (:func:`judge_stream`) with the stack ledger complete: every message's
version, session, levels, applied command and — while the dual-arm safety level holds — the
tool clearance.
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

import httpx
from taskstack.benchmarks import soak_checks as checks
from taskstack.benchmarks import soak_clients as sc

PROBE_PERIOD = 0.1  # [s] GET /api/health
SAFETY_TASKS = {"left_tool_vertical", "right_tool_vertical", "tool_clearance"}
KEPT = ("generation", "epoch", "version", "stack_version", "step", "t", "levels", "paused",
        "step_gap_s", "ok", "status", "hard_violation", "joint_limit_violation",
        "hard_satisfiable", "fallback", "distances")  # fmt: skip


def probe_health(api: str, seconds: float, conn: Connection) -> None:
    """``GET /api/health`` every ``PROBE_PERIOD`` for ``seconds``; sends back (latency [s] or
    None, status, Retry-After present, error kind, version) per probe."""
    samples: list[tuple[float | None, int, bool, str, int | None]] = []
    with httpx.Client(base_url=api, timeout=10.0) as http:
        start = time.perf_counter()
        next_t = start
        while time.perf_counter() < start + seconds:
            t0 = time.perf_counter()
            try:
                r = http.get("/api/health")
            except httpx.HTTPError as err:
                samples.append((None, 0, False, f"{type(err).__name__}: {err}", None))
            else:
                dt = time.perf_counter() - t0
                ok = r.status_code == 200
                samples.append((dt, r.status_code, "retry-after" in r.headers,
                                "" if ok else sc.error_kind(r),
                                r.json().get("version") if ok else None))  # fmt: skip
            next_t += PROBE_PERIOD
            time.sleep(max(0.0, next_t - time.perf_counter()))
    conn.send(samples)
    conn.close()


def judge_probes(shared: sc.Shared, samples: list[tuple[Any, ...]]) -> list[float]:
    """The prober's samples into the tally and a version watch; their latencies [s]."""
    versions = checks.VersionWatch("prober", shared.violations)
    latencies = []
    for dt, status, retry, kind, version in samples:
        if dt is None:
            shared.tally.failed("prober GET health", kind)
            continue
        latencies.append(dt)
        shared.tally.add("GET health", status, dt, sc.READ, kind, retry)
        versions.see(version, "GET health")
    return latencies


def listen(api: str, seconds: float, conn: Connection) -> None:
    """Read ``/ws/telemetry`` for ``seconds``: each message's receive time and ``KEPT`` fields,
    the last ``applied`` tally, and (fetched on a thread, never holding up the reads) the
    stack of every version the messages show. Sends back one dict."""
    from websockets.sync.client import connect

    messages: list[tuple[float, dict[str, Any]]] = []
    stacks: list[tuple[float, int, dict[str, Any]]] = []  # (latency, status, reply)
    wanted = threading.Event()
    done = threading.Event()

    def fetch() -> None:
        with httpx.Client(base_url=api, timeout=30.0) as http:
            while not done.is_set():
                if wanted.wait(0.2):
                    wanted.clear()
                    t0 = time.perf_counter()
                    try:
                        r = http.get("/api/stack")
                    except httpx.HTTPError:
                        continue
                    reply = r.json() if r.status_code == 200 else {}
                    stacks.append((time.perf_counter() - t0, r.status_code, reply))

    fetcher = threading.Thread(target=fetch, daemon=True)
    fetcher.start()
    applied: dict[str, Any] = {}
    error = ""
    known: set[int] = set()
    end = time.perf_counter() + seconds
    try:
        with connect(api.replace("http://", "ws://") + "/ws/telemetry", open_timeout=10) as ws:
            while time.perf_counter() < end:
                msg = json.loads(ws.recv(timeout=10))
                messages.append((time.perf_counter(), {k: msg[k] for k in KEPT if k in msg}))
                applied = msg.get("applied") or applied
                if msg.get("version") not in known:
                    known.add(msg.get("version"))
                    wanted.set()
    except Exception as err:  # the stream broke off: reported as a client error
        error = f"{type(err).__name__}: {err}"
    done.set()
    fetcher.join(30)
    conn.send({"messages": messages, "stacks": stacks, "applied": applied, "error": error})
    conn.close()


@dataclass
class Stream:
    """What the WebSocket listener measured."""

    times: list[float] = field(default_factory=list)
    gaps: list[float] = field(default_factory=list)
    hard: float = 0.0
    joint: float = 0.0
    clearance: float = float("inf")
    safe_periods: int = 0  # stretches with the safety level in force and the tools apart
    applied: dict[str, dict[str, Any]] = field(default_factory=dict)


def safety_level(doc: dict[str, Any]) -> bool:
    """The dual-arm presets' safety level in force: level 1 holds the tools vertical and apart
    (the clearance enabled), nothing else."""
    if len(doc["levels"]) < 2:
        return False
    tasks = doc["levels"][1]["tasks"]
    return {t["name"] for t in tasks} <= SAFETY_TASKS and any(
        t["name"] == "tool_clearance" and t.get("enabled", True) for t in tasks
    )


def judge_stream(shared: sc.Shared, sent: dict[str, Any]) -> Stream:
    """Check every message the listener kept (versions, monotone telemetry, the levels of its
    version, applied commands) and measure the stream. The clearance counts only while the
    safety level is in force *and* has held the tools apart since it came into force:
    re-enabling it with the tools closer than d_min starts a recovery, not a breach."""
    out = shared.violations
    for dt, status, reply in sent["stacks"]:
        shared.tally.add("GET stack", status, dt, sc.READ, "", False)
        if status == 200:
            shared.ledger.observe(reply["version"], reply["document"], "websocket GET stack")
    if sent["error"]:
        shared.tally.failed("websocket", sent["error"])
    versions = checks.VersionWatch("websocket", out)
    monotone = checks.TelemetryWatch(shared.marks, out)
    levels = checks.LevelsWatch(shared.ledger, out)
    joints = checks.JointRangeWatch(shared.ledger)
    stream = Stream(applied=sent["applied"])
    armed = False  # safe, and the clearance reached d_min since it became safe
    for received, msg in sent["messages"]:
        stream.times.append(received)
        versions.see(msg.get("version"), "websocket")
        monotone.see(msg, received)
        levels.see(msg)
        checks.check_applied(msg, out)
        joints.see(msg)
        if not msg.get("paused"):
            stream.gaps.append(msg.get("step_gap_s") or 0.0)
        if not msg.get("ok"):
            continue
        stream.hard = max(stream.hard, msg.get("hard_violation") or 0.0)
        version = msg.get("stack_version", msg.get("version"))  # the stack the step ran
        doc = shared.ledger.document(version) if version is not None else None
        distances = msg.get("distances")
        if doc is None or not safety_level(doc) or not distances:
            armed = False
            continue
        d = min(distances.values())
        if armed:
            stream.clearance = min(stream.clearance, d)
        elif d >= checks.CLEARANCE:
            armed = True
            stream.safe_periods += 1
    levels.settle()
    stream.joint = joints.worst
    return stream
