"""A real ``taskstack serve --sessions 2``: a visitor's child through the front, Ctrl-C."""

from __future__ import annotations

import argparse
import json
import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
import viser
from taskstack.server.sessions import child_command
from websockets.sync.client import connect

from tests.server.api.test_serve_subprocess import (
    STARTUP_TIMEOUT,
    drain,
    port_is_free,
    read_until_ready,
)
from tests.server.sessions.conftest import wait_until

ROOT = Path(__file__).resolve().parents[3]


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (zombies excluded)."""
    parents: dict[int, int] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def alive(pid: int) -> bool:
    """``pid`` runs (a zombie does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def listening_ports(pids: set[int]) -> set[int]:
    """The TCP ports the processes ``pids`` listen on (from /proc/net/tcp and their fds)."""
    inodes: set[str] = set()
    for pid in pids:
        for fd in Path(f"/proc/{pid}/fd").glob("*"):
            try:
                link = str(fd.readlink())
            except OSError:
                continue
            if link.startswith("socket:["):
                inodes.add(link[8:-1])
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            cols = line.split()
            if cols[3] == "0A" and cols[9] in inodes:  # 0A: LISTEN
                ports.add(int(cols[1].rsplit(":", 1)[1], 16))
    return ports


@pytest.fixture
def front() -> Iterator[tuple[subprocess.Popen, str]]:
    """``taskstack serve --sessions 2`` on a free port; its process and URL."""
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--sessions", "2", "--port", "0"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)  # fmt: skip
    try:
        text = "\n".join(read_until_ready(proc, STARTUP_TIMEOUT))
        yield proc, re.search(r"Taskstack sessions: (http://\S+)", text).group(1)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_a_visitor_session_end_to_end_and_ctrl_c_leaves_nothing(front) -> None:
    """Through the front: the page, REST, telemetry, the Viser page and socket of a visitor's
    own child; SIGINT then stops the front and every child, and frees every port."""
    proc, url = front
    with httpx.Client(base_url=url, timeout=STARTUP_TIMEOUT) as http:
        r = http.get("/")
        assert r.status_code == 303
        base = "/" + r.headers["location"]
        health = http.get(base + "api/health").json()  # waits for the child to start
        assert health["status"] == "ok" and health["viser_url"] == "viser/"
        assert http.patch(base + "api/stack/levels/2", json={"gamma": 33.0}).status_code == 200
        assert http.get(base + "api/stack").json()["document"]["levels"][2]["gamma"] == 33.0
        page = http.get(base)
        assert page.status_code == 200 and "./assets/" in page.text  # relative: any base path
        assert http.get(base + "viser/").status_code == 200
    ws_base = url.replace("http://", "ws://") + base
    with connect(ws_base + "ws/telemetry", open_timeout=10) as ws:
        assert json.loads(ws.recv(timeout=10))["type"] == "telemetry"
    protocol = f"viser-v{viser.__version__}"  # what Viser's own client offers
    with connect(ws_base + "viser", subprotocols=[protocol], open_timeout=10) as ws:
        assert ws.subprotocol == protocol
        assert isinstance(ws.recv(timeout=10), bytes)
    children = descendants(proc.pid)
    ports = listening_ports({proc.pid, *children})
    assert len(children) >= 2 and len(ports) >= 3  # the front's, the child's API and Viser
    proc.send_signal(signal.SIGINT)
    proc.wait(20)
    out = drain(proc)
    assert proc.returncode == 0 and "stopped" in out, out
    assert wait_until(lambda: not [p for p in children if alive(p)])
    assert all(port_is_free(p) for p in ports)


def test_the_childs_command_carries_the_fronts_flags() -> None:
    """A child runs ``serve`` on free local ports, the front's preset and flags, the scene's
    URL relative to the session's path, and never a front of its own."""
    args = argparse.Namespace(preset="didactical", paused=True, no_scene=False, test_hooks=True)
    cmd = child_command(args)
    assert cmd[:3] == [sys.executable, "-m", "taskstack.server.serve"]
    text = " ".join(cmd)
    for part in ("--host 127.0.0.1", "--port 0", "--viser-port 0", "--preset didactical",
                 "--public-viser-url viser/", "--paused", "--test-hooks"):  # fmt: skip
        assert part in text
    assert "--no-scene" not in cmd and "--sessions" not in cmd


@pytest.mark.parametrize("bad", ["0", "-3", "two"])
def test_a_bad_sessions_count_is_a_usage_error(bad: str, capsys) -> None:
    """``--sessions`` below 1 or not a number: exit 2 naming the option."""
    from taskstack.server.serve import main

    with pytest.raises(SystemExit) as exited:
        main(["--sessions", bad])
    assert exited.value.code == 2
    assert "--sessions" in capsys.readouterr().err
