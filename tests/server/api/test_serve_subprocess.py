"""A real ``taskstack serve`` on free ports: HTTP, WS, SIGINT."""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from queue import Empty, Queue

import httpx
import pytest
from websockets.sync.client import connect

ROOT = Path(__file__).resolve().parents[3]
STARTUP_TIMEOUT = 60.0  # [s] generous: a loaded CI machine


def read_until_ready(proc: subprocess.Popen, timeout: float) -> list[str]:
    """Lines of ``proc``'s stdout up to ``ready…`` (a reader thread: no partial buffering)."""
    queue: Queue[str | None] = Queue()

    def pump() -> None:
        for line in proc.stdout:
            queue.put(line)
        queue.put(None)

    threading.Thread(target=pump, daemon=True).start()
    proc.lines = queue  # type: ignore[attr-defined]  # the rest, for drain()
    lines = _take(queue, timeout, until="ready")
    if lines and lines[-1].startswith("ready"):
        return lines
    raise AssertionError("serve did not get ready:\n" + "\n".join(lines))


def port_is_free(port: int) -> bool:
    """Nobody listens on ``port`` and a new server can bind it (SO_REUSEADDR, as servers do;
    closed client connections may linger in TIME_WAIT)."""
    with socket.socket() as c:
        c.settimeout(2)
        if c.connect_ex(("127.0.0.1", port)) == 0:
            return False
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def drain(proc: subprocess.Popen) -> str:
    """What ``proc`` printed after ``ready`` (it has exited)."""
    return "\n".join(_take(proc.lines, 5.0))  # type: ignore[attr-defined]


def _take(queue: Queue[str | None], timeout: float, until: str | None = None) -> list[str]:
    """Lines from the reader thread's queue until EOF, a line starting with ``until``, or
    ``timeout`` [s]."""
    out: list[str] = []
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            line = queue.get(timeout=0.2)
        except Empty:
            continue
        if line is None:
            break
        out.append(line.rstrip())
        if until is not None and line.startswith(until):
            break
    return out


@pytest.fixture
def served():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--port", "0", "--viser-port", "0",
           "--test-hooks"]  # fmt: skip
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    try:
        lines = read_until_ready(proc, STARTUP_TIMEOUT)
        startup = time.perf_counter() - t0
        text = "\n".join(lines)
        api = re.search(r"Taskstack API: (http://\S+)", text).group(1)
        viser = re.search(r"Viser scene:\s+(http://\S+)", text).group(1)
        yield proc, api, viser, startup
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_serve_http_ws_and_clean_stop(served):
    proc, api, viser, startup = served
    api_port, viser_port = int(api.rsplit(":", 1)[1]), int(viser.rsplit(":", 1)[1])
    with httpx.Client(base_url=api, timeout=10) as http:
        health = http.get("/api/health").json()
        assert health["status"] == "ok" and health["viser_url"] == viser
        r = http.patch("/api/stack/levels/2", json={"gamma": 33.0})
        assert r.status_code == 200
        assert http.get("/api/stack").json()["document"]["levels"][2]["gamma"] == 33.0
        assert http.put("/api/stack", content=b"{", headers={"content-type": "application/json"}
                        ).status_code == 400  # fmt: skip
        assert http.get("/").status_code == 200
        assert httpx.get(viser, timeout=10).status_code == 200  # the Viser client page
        ws_url = api.replace("http://", "ws://") + "/ws/telemetry"
        with connect(ws_url, open_timeout=10) as ws:
            first = json.loads(ws.recv(timeout=5))
            t0, n = time.perf_counter(), 0
            while time.perf_counter() - t0 < 1.5:
                json.loads(ws.recv(timeout=5))
                n += 1
            rate = n / (time.perf_counter() - t0)
        assert first["type"] == "telemetry"
        # a client that vanishes without a close handshake is dropped
        raw = connect(ws_url, open_timeout=10)
        raw.recv(timeout=5)
        raw.socket.close()
        t_before = http.get("/api/health").json()["t"]
        time.sleep(0.5)
        health = http.get("/api/health").json()
        assert health["t"] > t_before  # still simulating
        deadline = time.monotonic() + 10
        while http.get("/api/health").json()["telemetry_clients"] and time.monotonic() < deadline:
            time.sleep(0.1)
        assert http.get("/api/health").json()["telemetry_clients"] == 0
    print(f"\nserve: ready in {startup:.2f} s, WS {rate:.1f} msg/s")  # measured, not asserted
    assert n > 0
    proc.send_signal(signal.SIGINT)
    proc.wait(20)
    out = drain(proc)
    assert proc.returncode == 0, out
    assert "stopped" in out
    assert port_is_free(api_port) and port_is_free(viser_port)


def test_serve_sigterm(served):
    proc, api, _, _ = served
    api_port = int(api.rsplit(":", 1)[1])
    proc.send_signal(signal.SIGTERM)
    proc.wait(20)
    assert proc.returncode == 0, drain(proc)
    assert port_is_free(api_port)


def test_busy_port_is_an_error_not_a_silent_move(capsys):
    from taskstack.server.serve import add_serve_parser, run_serve

    parser = argparse.ArgumentParser()
    add_serve_parser(parser.add_subparsers(dest="command"))
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        args = parser.parse_args(["serve", "--port", str(port), "--no-scene"])
        assert run_serve(args) == 1
    assert "cannot bind" in capsys.readouterr().err


STALL = 6.0  # [s] the injected slow step
BLOCKED = 1.0  # [s] a request this slow would have waited for the stalled loop


def test_a_stuck_loop_freezes_nothing_else(served):
    """One control step is made to take 6 s (the loop process busy, as a solver at its
    iteration cap would be). Meanwhile the API answers, the WebSocket keeps sending and says
    the loop is late, the scene keeps drawing; then Ctrl-C stops it all.

    Latencies and rates are printed; the assertions only separate "answered" from "waited
    for the stalled loop" (seconds apart), so a loaded machine cannot fail them.
    """
    proc, api, _, _ = served
    with httpx.Client(base_url=api, timeout=10) as http:
        assert http.post("/api/debug/stall", json={"seconds": STALL}).status_code == 200
        time.sleep(0.5)  # the stall is under way
        frames0 = http.get("/api/health").json()["scene_frames"]
        latency = []
        for path in ("/api/health", "/api/stack", "/api/solver", "/api/telemetry",
                     "/api/presets", "/openapi.json"):  # fmt: skip
            t0 = time.perf_counter()
            assert http.get(path).status_code == 200, path
            latency.append(time.perf_counter() - t0)
        r = http.put("/api/solver", json={"gamma": 5.0})  # an edit must wait: it says so
        assert r.status_code == 503 and r.headers["retry-after"]
        ws_url = api.replace("http://", "ws://") + "/ws/telemetry"
        with connect(ws_url, open_timeout=5) as ws:
            t0, msgs = time.perf_counter(), []
            while time.perf_counter() - t0 < 2.0:
                msgs.append(json.loads(ws.recv(timeout=5)))
            rate = len(msgs) / (time.perf_counter() - t0)
        health = http.get("/api/health").json()
        assert health["loop_late_s"] > 1.0
        frames = health["scene_frames"] - frames0
    print(f"\nstuck loop: GET latencies {[round(v * 1e3, 1) for v in latency]} ms, "
          f"WS {rate:.1f} msg/s (loop_late {msgs[-1]['loop_late']}), scene {frames} frames "
          "in ~3 s")  # fmt: skip
    assert max(latency) < BLOCKED
    assert len(msgs) >= 20 and all(m["loop_late"] for m in msgs[-5:])
    assert frames > 0
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)  # the loop is still stalled
    proc.wait(20)
    stop_s = time.perf_counter() - t0
    print(f"Ctrl-C to exit during the stall: {stop_s:.2f} s")
    assert proc.returncode == 0, drain(proc)
    assert stop_s < STALL - 2.5  # it did not wait for the stalled step to end
