"""CPU and memory of one visitor's session of ``taskstack serve --sessions N``.

Starts the front with ``--sessions K``, opens K sessions as browsers do (``GET /`` with a cookie
each, then the telemetry WebSocket and Viser's WebSocket held open, as a page with its 3D scene),
lets them run ``--warmup`` seconds, then samples every session's process tree (the child
``serve``, its loop process, its solve pool, the resource tracker) over ``--window`` seconds:
CPU [% of one core] from /proc/PID/stat (user + system time), memory as PSS [MB] (pages shared
between processes split among them; /proc/PID/smaps_rollup) and RSS [MB]. The front itself is a
row of its own. Linux only. Prints the table; ``--out`` gets ``session_cost.csv``.

Size ``--sessions`` from it: cores / (CPU % of a session / 100), and RAM / PSS of a session.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import re
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

from taskstack.benchmarks import common

DEFAULT_OUT = common.DEFAULT_OUT
TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100  # [ticks/s]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sessions", type=int, default=2, help="sessions opened (default 2)")
    p.add_argument("--preset", default="dual_arm_assembly", help="the sessions' preset")
    p.add_argument("--no-scene", action="store_true", help="children without Viser")
    p.add_argument("--warmup", type=float, default=10.0, help="[s] before sampling (default 10)")
    p.add_argument("--window", type=float, default=20.0, help="[s] sampled (default 20)")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")


def _stat(pid: int) -> tuple[int, int, float] | None:
    """(ppid, state is zombie, CPU seconds) of ``pid``, or None if it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[1]), fields[0] == "Z", (int(fields[11]) + int(fields[12])) / TICKS


def _tree(root: int) -> list[int]:
    """``root`` and every live process below it."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        s = _stat(int(stat.parent.name))
        if s is not None and not s[1]:
            parents[int(stat.parent.name)] = s[0]
    found, frontier = [root], {root}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - set(found)
        found += sorted(frontier)
    return found


def _memory(pids: list[int]) -> tuple[float, float]:
    """Summed PSS and RSS [MB] of ``pids``."""
    pss = rss = 0.0
    for pid in pids:
        try:
            text = Path(f"/proc/{pid}/smaps_rollup").read_text()
        except OSError:
            continue
        pss += int(re.search(r"^Pss:\s+(\d+)", text, re.M).group(1)) / 1024
        rss += int(re.search(r"^Rss:\s+(\d+)", text, re.M).group(1)) / 1024
    return pss, rss


def _cpu(pids: list[int]) -> float:
    return sum(s[2] for p in pids if (s := _stat(p)) is not None)


def _hold(url: str, stop: threading.Event, subprotocols: list[str] | None = None) -> None:
    """A page's WebSocket: read everything until ``stop``."""
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    page = connect(url, subprotocols=subprotocols, max_size=None, open_timeout=60)
    with contextlib.suppress(ConnectionClosed), page as ws:  # closed: the front stopping
        while not stop.is_set():
            try:
                ws.recv(timeout=1.0)
            except TimeoutError:
                continue


def run(args: argparse.Namespace) -> int:
    """Open the sessions, sample them, print the table, write ``session_cost.csv``."""
    import httpx
    import viser

    if args.sessions < 2:
        print("taskstack bench sessions: --sessions must be ≥ 2 (the front)", file=sys.stderr)
        return 2
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--sessions", str(args.sessions),
           "--port", "0", "--preset", args.preset]  # fmt: skip
    cmd += ["--no-scene"] if args.no_scene else []
    front = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    stop = threading.Event()
    try:
        assert front.stdout is not None
        url = ""
        for line in front.stdout:
            if m := re.match(r"Taskstack sessions: (http://\S+)", line):
                url = m.group(1)
            if line.startswith("ready"):
                break
        threading.Thread(target=lambda: [None for _ in front.stdout], daemon=True).start()
        bases = []
        for _ in range(args.sessions):
            with httpx.Client(base_url=url, timeout=120) as http:  # a browser: its own cookies
                base = "/" + http.get("/").headers["location"]
                http.get(base + "api/health")  # waits for the child to be ready
            bases.append(base)
        ws = url.replace("http://", "ws://")
        for base in bases:
            threading.Thread(target=_hold, args=(f"{ws}{base}ws/telemetry", stop),
                             daemon=True).start()  # fmt: skip
            if not args.no_scene:
                proto = [f"viser-v{viser.__version__}"]
                threading.Thread(target=_hold, args=(f"{ws}{base}viser", stop, proto),
                                 daemon=True).start()  # fmt: skip
        time.sleep(args.warmup)
        children = [p for p in _tree(front.pid)[1:] if (s := _stat(p)) and s[0] == front.pid]
        trees = {"front": [front.pid]} | {f"session {i + 1}": _tree(c)
                                          for i, c in enumerate(children)}  # fmt: skip
        http = httpx.Client(base_url=url, timeout=30)

        def sim_t() -> list[float]:
            return [http.get(b + "api/health").json()["t"] for b in bases]

        cpu0, t0, sim0 = {k: _cpu(v) for k, v in trees.items()}, time.monotonic(), sim_t()
        time.sleep(args.window)
        elapsed = time.monotonic() - t0
        rate = {f"session {i + 1}": (t1 - t) / elapsed
                for i, (t, t1) in enumerate(zip(sim0, sim_t(), strict=True))}  # fmt: skip
        http.close()
        rows: list[dict[str, Any]] = []
        for name, pids in trees.items():
            pss, rss = _memory(pids)
            cpu = 100 * (_cpu(pids) - cpu0[name]) / elapsed
            rows.append({"process": name, "processes": len(pids), "cpu_percent_of_core": cpu,
                         "pss_mb": pss, "rss_mb": rss, "sim_rate": rate.get(name)})  # fmt: skip
    finally:
        stop.set()
        front.terminate()
        front.wait(20)
    load = os.getloadavg()[0]
    title = "taskstack bench sessions: CPU and memory per visitor's session"
    print(f"{title}\n{'=' * len(title)}")
    print(f"{' '.join(cmd[1:])}; preset {args.preset}, scene {'off' if args.no_scene else 'on'}"
          f" (a telemetry{'' if args.no_scene else ' and a Viser'} WebSocket open per session); "
          f"{args.window:g} s sampled after {args.warmup:g} s; Python "
          f"{platform.python_version()}, {os.cpu_count()} CPUs, load average {load:.2f}; "
          "sim rate: simulated time per wall-clock time over the window.\n")  # fmt: skip
    table = [(r["process"], r["processes"], f"{r['cpu_percent_of_core']:.0f}",
              f"{r['pss_mb']:.0f}", f"{r['rss_mb']:.0f}",
              "" if r["sim_rate"] is None else f"{r['sim_rate']:.2f}") for r in rows]  # fmt: skip
    print(common.format_table(["process", "processes", "CPU [% of a core]", "PSS [MB]",
                               "RSS [MB]", "sim rate"], table))  # fmt: skip
    path = common.write_csv(common.out_dir(args.out) / "session_cost.csv", rows)
    print(f"\nwrote {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m taskstack.benchmarks.session_cost`` (the same options)."""
    parser = argparse.ArgumentParser(prog="taskstack bench sessions")
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
