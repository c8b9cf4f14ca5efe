"""A soak of ``taskstack serve`` (``make soak``; ``taskstack bench soak --minutes 10``).

Starts a real ``taskstack serve`` on free ports (127.0.0.1) and, for ``--minutes``, runs
``--clients`` concurrent clients — random valid and invalid live edits, solver switches, now
and then a preset switch or the ghost robot, ``POST /api/solve`` with small random problems —
plus one WebSocket subscriber; then Ctrl-C (SIGINT). It holds the server to targets on errors,
latency, message rate, step gaps, memory, shutdown and the safety figures of applied answers
(:func:`run` lists them; exit 1 on a miss). Prints the table; ``--out`` gets ``soak.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
from taskstack.benchmarks import common
from taskstack.hlp.settings import Method, Regularization

PRESETS = ("dual_arm_assembly", "interactive")
LATENCY_LIMIT = 1.0  # [s] every request but /api/solve
SOLVE_LIMIT = 12.0  # [s] /api/solve: its 10 s time limit and the reply
WS_MIN_RATE = 20.0  # [msg/s] in every 5 s window
GAP_LIMIT = 0.1  # [s] between two steps of the running loop
MEMORY_GROWTH = 0.10  # end vs after the first minute
STOP_LIMIT = 2.0  # [s] SIGINT to exit
HARD_LIMIT, JOINT_LIMIT, CLEARANCE = 1e-6, 1e-4, 0.299


@dataclass
class Tally:
    lock: threading.Lock = field(default_factory=threading.Lock)
    codes: Counter[int] = field(default_factory=Counter)
    slow: list[tuple[str, float]] = field(default_factory=list)
    longest: dict[str, float] = field(default_factory=dict)
    accepted_edits: int = 0
    server_errors: list[str] = field(default_factory=list)
    client_errors: list[str] = field(default_factory=list)

    def add(self, label: str, r: httpx.Response | None, dt: float, error: str = "") -> None:
        with self.lock:
            if r is None:
                self.client_errors.append(f"{label}: {error}")
                return
            self.codes[r.status_code] += 1
            limit = SOLVE_LIMIT if label.startswith("solve") else LATENCY_LIMIT
            if dt > limit:
                self.slow.append((label, dt))
            self.longest[label] = max(self.longest.get(label, 0.0), dt)
            if r.status_code >= 500:
                self.server_errors.append(f"{label} → {r.status_code}: {r.text[:200]}")


def _problem(rng: random.Random) -> dict[str, Any]:
    n = rng.randint(1, 6)
    levels = []
    for _ in range(rng.randint(1, 4)):
        m = rng.randint(1, 3)
        A = [[rng.uniform(-2, 2) for _ in range(n)] for _ in range(m)]
        c = [rng.uniform(-1, 1) for _ in range(m)]
        levels.append({"A": A, "lb": c, "ub": [x + rng.choice([0.0, 0.5]) for x in c]})
    doc: dict[str, Any] = {"n": n, "bounds": {"lb": [-2.0] * n, "ub": [2.0] * n},
                           "levels": levels}  # fmt: skip
    if rng.random() < 0.2:  # invalid on purpose
        doc["levels"][0]["A"][0] = [*doc["levels"][0]["A"][0][:-1], 1e30]
    return doc


def _edit(http: httpx.Client, rng: random.Random, doc: dict[str, Any]) -> tuple[str, Any]:
    """One random request; returns (label, response)."""
    tasks = [t["name"] for lv in doc["levels"][1:] for t in lv["tasks"]]
    n = len(doc["levels"])
    k = rng.random()
    if k < 0.2 and tasks:
        return "move", http.post("/api/stack/move", json={"task": rng.choice(tasks),
                                                          "level": rng.randint(1, n)})  # fmt: skip
    if k < 0.3 and n > 2:
        a, b = rng.sample(range(1, n), 2)
        return "levels/move", http.post("/api/stack/levels/move", json={"from": a, "to": b})
    if k < 0.42:
        gamma = rng.choice([None, 10 ** rng.uniform(0, 3)])
        return "gamma", http.patch(f"/api/stack/levels/{rng.randint(1, n - 1)}",
                                   json={"gamma": gamma})  # fmt: skip
    if k < 0.52 and tasks:
        return "enable", http.patch(f"/api/stack/tasks/{rng.choice(tasks)}",
                                    json={"enabled": rng.random() < 0.7})  # fmt: skip
    if k < 0.6:
        regs = [Regularization.L1, Regularization.L1, Regularization.L2]
        body = {"method": rng.choice([Method.WLP, Method.WLP_ADAPTIVE, Method.SLP]),
                "regularization": rng.choice(regs)}  # fmt: skip
        return "solver", http.put("/api/solver", json=body)
    if k < 0.7:
        return "solve", http.post("/api/solve", params={"method": rng.choice(
            [Method.WLP_ADAPTIVE, Method.SLP, Method.HQP])}, json=_problem(rng))  # fmt: skip
    if k < 0.78:
        name = rng.choice(["left_path", "right_path", "left_reach", "right_reach", "nope"])
        point = [rng.uniform(0.2, 0.6), rng.uniform(-0.3, 0.6), rng.uniform(0.2, 0.5)]
        if name.endswith("reach"):
            return "target", http.put(f"/api/targets/{name}", json={"target": point})
        return "path", http.patch(f"/api/stack/tasks/{name}", json={"parameters": {"end": point}})
    bad = rng.choice([
        ("patch", "/api/stack/levels/1", {"gamma": -1}),
        ("patch", "/api/stack/tasks/nope", {"enabled": True}),
        ("post", "/api/stack/move", {"task": "x", "level": 99}),
        ("put", "/api/solver", {"ts": 0.0033}),
        ("patch", "/api/stack/tasks/left_path", {"parameters": {"gain": 1e308}}),
        ("put", "/api/stack", {"levels": []}),
    ])  # fmt: skip
    return "invalid", getattr(http, bad[0])(bad[1], json=bad[2])


def client(api: str, seed: int, end: float, tally: Tally, doc_lock: threading.Lock,
           state: dict[str, Any]) -> None:  # fmt: skip
    rng = random.Random(seed)
    with httpx.Client(base_url=api, timeout=30) as http:
        while time.perf_counter() < end:
            doc = state["doc"]
            t0 = time.perf_counter()
            try:
                if seed == 0 and rng.random() < 0.01:  # one client switches presets now and then
                    label, r = "preset", http.post("/api/session/preset",
                                                   json={"name": rng.choice(PRESETS)})  # fmt: skip
                elif seed == 1 and rng.random() < 0.01:
                    on = rng.random() < 0.5
                    label = "ghost"
                    ghost = {"method": Method.SLP, "regularization": Regularization.L1}
                    r = (http.put("/api/ghost", json=ghost)
                         if on else http.delete("/api/ghost"))  # fmt: skip
                elif rng.random() < 0.03:
                    label = "malformed"
                    r = http.put("/api/stack", content=b'{"levels": [',
                                 headers={"content-type": "application/json"})  # fmt: skip
                else:
                    label, r = _edit(http, rng, doc)
            except httpx.HTTPError as err:
                tally.add("request", None, 0.0, f"{type(err).__name__}: {err}")
                continue
            tally.add(label, r, time.perf_counter() - t0)
            if r.status_code == 200 and label not in ("solve", "ghost"):
                with tally.lock:
                    tally.accepted_edits += 1
                with doc_lock:
                    state["doc"] = http.get("/api/stack").json()["document"]
            time.sleep(rng.uniform(0.0, 0.05))


@dataclass
class Telemetry:
    times: list[float] = field(default_factory=list)
    gaps: list[float] = field(default_factory=list)
    hard: float = 0.0
    joint: float = 0.0
    clearance: float = float("inf")
    safe_periods: int = 0  # stretches with the safety level in force and the tools apart
    late: int = 0


def subscriber(api: str, end: float, tel: Telemetry) -> None:
    """Reads the stream; the clearance counts only while the safety level is in force *and*
    has held the tools apart since it came into force: an edit that re-enables it with the
    tools already closer than d_min starts a recovery, not a violation of the invariant."""
    from websockets.sync.client import connect

    safe: dict[int, bool] = {}  # stack version → the preset's safety level in force
    armed = False  # safe, and the clearance reached d_min since it became safe
    url = api.replace("http://", "ws://") + "/ws/telemetry"
    with connect(url, open_timeout=10) as ws, httpx.Client(base_url=api, timeout=30) as http:
        while time.perf_counter() < end:
            msg = json.loads(ws.recv(timeout=10))
            tel.times.append(time.perf_counter())
            if msg.get("loop_late"):
                tel.late += 1
            if not msg.get("paused"):
                tel.gaps.append(msg.get("step_gap_s") or 0.0)
            version = msg.get("version")
            if version is not None and version not in safe:
                view = http.get("/api/stack").json()  # the version in force now
                safe[view["version"]] = _safe(view["document"])
            if not msg.get("ok"):
                continue
            tel.hard = max(tel.hard, msg.get("hard_violation") or 0.0)
            tel.joint = max(tel.joint, msg.get("joint_limit_violation") or 0.0)
            distances = msg.get("distances")
            if not safe.get(version, False) or not distances:
                armed = False
                continue
            d = min(distances.values())
            if armed:
                tel.clearance = min(tel.clearance, d)
            elif d >= CLEARANCE:
                armed = True
                tel.safe_periods += 1


SAFETY_TASKS = {"left_tool_vertical", "right_tool_vertical", "tool_clearance"}


def _safe(doc: dict[str, Any]) -> bool:
    """The preset's safety level in force: level 1 is the presets' own (tools vertical, tool
    clearance), the clearance enabled, no other task beside them."""
    if len(doc["levels"]) < 2:
        return False
    tasks = doc["levels"][1]["tasks"]
    return {t["name"] for t in tasks} <= SAFETY_TASKS and any(
        t["name"] == "tool_clearance" and t.get("enabled", True) for t in tasks
    )


def rss_mb(pid: int) -> float:
    """Resident memory of ``pid`` and its descendants [MB] (from /proc)."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/status") as fh:
                total += next(int(line.split()[1]) for line in fh if line.startswith("VmRSS"))
            with open(f"/proc/{p}/task/{p}/children") as fh:
                todo += [int(c) for c in fh.read().split()]
        except (OSError, StopIteration):
            continue
    return total / 1024.0


def _free(port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--minutes", type=float, default=10.0, help="duration of the soak")
    p.add_argument("--clients", type=int, default=6, help="concurrent HTTP clients")
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    """Soak the server; 0 when every target held, 1 on a miss.

    The targets: no response ≥ 500; no request over ``LATENCY_LIMIT`` except ``/api/solve``
    (within ``SOLVE_LIMIT``: its 10 s limit and the reply); WebSocket ≥ ``WS_MIN_RATE`` in
    every 5 s window; no gap > ``GAP_LIMIT`` between two steps of the running loop
    (``step_gap_s`` of the telemetry; pauses and preset switches excluded); memory (RSS of the
    server and its child processes) at the end within ``MEMORY_GROWTH`` of its value after the
    first minute; Ctrl-C exits 0 within ``STOP_LIMIT`` with both ports free; applied answers
    with hard rows ≤ ``HARD_LIMIT``, joint limits ≤ ``JOINT_LIMIT`` [rad] and tool clearance
    ≥ ``CLEARANCE`` [m] while the preset's safety level holds (:func:`_safe`, read per stack
    version of the telemetry, counted from the first step of such a stretch that finds the
    tools ``CLEARANCE`` apart: re-enabling the clearance with the tools closer starts a
    recovery, not a breach). The server runs in a temporary directory: nothing it might
    write lands in the caller's.
    """
    with tempfile.TemporaryDirectory(prefix="taskstack-soak-") as workdir:
        return _soak(args, Path(workdir))


def _soak(args: argparse.Namespace, workdir: Path) -> int:
    out = common.out_dir(args.out)
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--port", "0", "--viser-port", "0"]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    lines: list[str] = []
    assert proc.stdout is not None
    for line in proc.stdout:
        lines.append(line.rstrip())
        if line.startswith("ready"):
            break
    text = "\n".join(lines)
    api = re.search(r"Taskstack API: (http://\S+)", text).group(1)  # type: ignore[union-attr]
    viser = re.search(r"Viser scene:\s+(http://\S+)", text).group(1)  # type: ignore[union-attr]
    threading.Thread(target=lambda: [None for _ in proc.stdout], daemon=True).start()  # type: ignore[union-attr]
    t_start = time.perf_counter()
    end = t_start + 60.0 * args.minutes
    tally, tel = Tally(), Telemetry()
    state: dict[str, Any] = {"doc": httpx.get(api + "/api/stack").json()["document"]}
    doc_lock = threading.Lock()
    threads = [threading.Thread(target=client, args=(api, s, end, tally, doc_lock, state))
               for s in range(args.clients)]  # fmt: skip
    threads.append(threading.Thread(target=subscriber, args=(api, end, tel)))
    for th in threads:
        th.start()
    memory: list[tuple[float, float]] = []
    while time.perf_counter() < end:
        memory.append((time.perf_counter() - t_start, rss_mb(proc.pid)))
        time.sleep(5.0)
    for th in threads:
        th.join(60)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    try:
        rc = proc.wait(30)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = -1
    stop_s = time.perf_counter() - t0
    ports = [int(u.rsplit(":", 1)[1]) for u in (api, viser)]
    free = all(_free(p) for p in ports)
    # WebSocket windows of 5 s
    windows = []
    if tel.times:
        t, k = tel.times[0], 0
        while t + 5.0 <= tel.times[-1]:
            n = sum(1 for x in tel.times if t <= x < t + 5.0)
            windows.append(n / 5.0)
            t += 5.0
            k += 1
    after_1 = next((m for s, m in memory if s >= 60.0), memory[0][1] if memory else 0.0)
    final = memory[-1][1] if memory else 0.0
    total = sum(tally.codes.values())
    rows = [
        ("requests (200 / 4xx / ≥500)", f"{total} ({tally.codes[200]} / "
         f"{sum(v for c, v in tally.codes.items() if 400 <= c < 500)} / "
         f"{sum(v for c, v in tally.codes.items() if c >= 500)})", "0 ≥ 500"),
        ("accepted edits", tally.accepted_edits, ""),
        ("requests over their limit (longest)", f"{len(tally.slow)} "
         f"({max(tally.longest.values(), default=0):.2f} s)", "0"),
        ("WebSocket msg/s, mean / worst 5 s window",
         f"{len(tel.times) / max(tel.times[-1] - tel.times[0], 1e-9):.1f} / "
         f"{min(windows, default=0):.1f}" if tel.times else "—", f"≥ {WS_MIN_RATE:g}"),
        ("longest gap between steps", f"{max(tel.gaps, default=0) * 1e3:.1f} ms",
         f"≤ {GAP_LIMIT * 1e3:.0f} ms"),
        ("memory after 1 min → end (peak)", f"{after_1:.0f} → {final:.0f} "
         f"({max((m for _, m in memory), default=0):.0f}) MB", f"≤ +{MEMORY_GROWTH:.0%}"),
        ("Ctrl-C → exit", f"{stop_s:.2f} s, rc {rc}, ports free {free}", f"≤ {STOP_LIMIT} s"),
        ("hard rows / joint limits (applied)", f"{tel.hard:.1e} / {tel.joint:.1e}",
         f"≤ {HARD_LIMIT:g} / {JOINT_LIMIT:g}"),
        ("clearance while the safety level holds (stretches)",
         f"{tel.clearance:.4f} m ({tel.safe_periods})", f"≥ {CLEARANCE}"),
    ]  # fmt: skip
    print(common.header(f"Soak of taskstack serve: {args.minutes:g} min, {args.clients} "
                        "clients + 1 WebSocket", []))  # fmt: skip
    print(common.format_table(["", "measured", "target"], [list(r) for r in rows]))
    misses = []
    if any(c >= 500 for c in tally.codes):
        misses.append("server errors: " + "; ".join(tally.server_errors[:5]))
    if tally.slow:
        misses.append(f"slow requests: {sorted(tally.slow, key=lambda s: -s[1])[:5]}")
    if windows and min(windows) < WS_MIN_RATE:
        misses.append(f"WebSocket window at {min(windows):.1f} msg/s")
    if max(tel.gaps, default=0) > GAP_LIMIT:
        misses.append(f"step gap {max(tel.gaps):.3f} s")
    if after_1 and final > (1 + MEMORY_GROWTH) * after_1:
        misses.append(f"memory {after_1:.0f} → {final:.0f} MB")
    if rc != 0 or stop_s > STOP_LIMIT or not free:
        misses.append(f"stop: rc {rc}, {stop_s:.2f} s, ports free {free}")
    if tel.hard > HARD_LIMIT or tel.joint > JOINT_LIMIT or tel.clearance < CLEARANCE:
        misses.append("safety figures")
    if tally.client_errors:
        misses.append(f"client errors: {tally.client_errors[:3]}")
    (out / "soak.json").write_text(json.dumps({
        "rows": rows, "misses": misses, "codes": dict(tally.codes), "memory": memory,
        "longest": tally.longest, "ws_windows": windows,
    }, indent=1, default=str))  # fmt: skip
    for m in misses:
        print(f"MISS: {m}")
    print("PASS" if not misses else "FAIL")
    return 0 if not misses else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m taskstack.benchmarks.soak", description=__doc__
    )
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
