"""A soak of ``taskstack serve`` (``make soak``; ``taskstack bench soak --minutes 10``).

Starts a real ``taskstack serve`` on free loopback ports and, for ``--minutes``, runs
``--clients`` concurrent clients: a session driver (every preset, experiment round trip,
resets, pause/step/resume, speed, the ghost), editors (valid and invalid edits of tasks,
levels, γ, solver, rate bound, ts, targets), ``POST /api/solve`` clients (small documents,
large ones within the limits, one past them) and a raw-socket client (slow, short, malformed
and oversized bodies); beside them, each in a process of its own, a health prober at 10 Hz
and one WebSocket listener (:mod:`.soak_probes`). Every reply and message is checked
(:mod:`.soak_checks`); then Ctrl-C (SIGINT). Prints the targets as a met/missed table,
writes it to ``soak.csv`` and the details to ``soak.json`` in ``--out``; exit 1 on a miss.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import httpx
from taskstack.benchmarks import common, soak_solve
from taskstack.benchmarks import soak_checks as checks
from taskstack.benchmarks import soak_clients as sc
from taskstack.benchmarks import soak_probes as probes

MIN_CLIENTS = 5  # driver, editor, small solves, large solves, raw sockets
MEMORY_PERIOD = 2.0  # [s] RSS samples
MEMORY_AFTER = 60.0  # [s] the RSS reference sample (start-up and first allocations done)
MEMORY_TOLERANCE = 0.10
CHECKS = (  # every invariant gets a row in the table
    "one document per version", "versions never go back", "telemetry monotone",
    "telemetry of one session", "steps run their version's stack",
    "applied commands within the hard rows", "invalid edits refused",
    "a refused edit changes nothing", "bad bodies refused", "experiment round trip",
    "sim steps as asked", "a reset restores the timeline's start",
)  # fmt: skip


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
    p.add_argument("--clients", type=int, default=6,
                   help=f"HTTP clients (≥ {MIN_CLIENTS}; beyond, more editors)")  # fmt: skip
    p.add_argument("--preset-every", type=float, default=20.0,
                   help="seconds between two preset switches (every preset in turn)")  # fmt: skip
    p.add_argument("--memory-after", type=float, default=MEMORY_AFTER,
                   help="seconds into the run of the RSS reference sample")  # fmt: skip
    p.add_argument("--memory-tolerance", type=float, default=MEMORY_TOLERANCE,
                   help="RSS from the reference on within ± this fraction of it")  # fmt: skip
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    """Soak the server; 0 when every target held, 1 on a miss, 2 on bad arguments.

    The targets (:func:`soak_checks.target_rows`): no 5xx (503/429 with ``Retry-After`` and
    of kind busy/too-many are counted as shed); no request past its documented limit + 1 s
    (reads answered from telemetry: 0 s; edits and simulation commands: the loop's command
    timeout; step: that + its step budget; preset, experiment, ghost: the preset timeout;
    ``/api/solve``: its time limit; slow bodies: the read deadline); ``GET /api/health`` p99
    ≤ 100 ms; WebSocket ≥ 20 msg/s in every 5 s window; no gap > 100 ms between two steps of
    the running loop; RSS of the server's processes from ``--memory-after`` on within
    ``--memory-tolerance`` of its value then; Ctrl-C exits 0 within 2 s with both ports free;
    applied commands within the hard rows (the server's tally of every step, and every
    message) and the joint ranges (steps whose stack has its position limits enabled); the
    dual-arm clearance while its safety level holds; no broken invariant (``CHECKS``). The
    server runs in a temporary directory.
    """
    if args.clients < MIN_CLIENTS or args.minutes <= 0:
        print(f"soak: --clients must be ≥ {MIN_CLIENTS} and --minutes > 0", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="taskstack-soak-") as workdir:
        return _soak(args, Path(workdir))


def _start(workdir: Path) -> tuple[subprocess.Popen[str], str, str]:
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--port", "0", "--viser-port", "0"]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)  # fmt: skip
    assert proc.stdout is not None
    lines: list[str] = []
    for line in proc.stdout:
        lines.append(line.rstrip())
        if line.startswith("ready"):
            break
    text = "\n".join(lines)
    api, viser = (re.search(pattern, text) for pattern in
                  (r"Taskstack API: (http://\S+)", r"Viser scene:\s+(http://\S+)"))  # fmt: skip
    if api is None or viser is None:
        proc.kill()
        raise RuntimeError(f"taskstack serve did not start:\n{text}")
    out = proc.stdout
    threading.Thread(target=lambda: [None for _ in out], daemon=True).start()
    return proc, api.group(1), viser.group(1)


def _stop(proc: subprocess.Popen[str]) -> tuple[float, int]:
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    try:
        rc = proc.wait(30)
    except subprocess.TimeoutExpired:
        proc.kill()
        rc = -1
    return time.perf_counter() - t0, rc


def _clients(shared: sc.Shared, args: argparse.Namespace) -> list[threading.Thread]:
    seed = args.seed
    targets: list[tuple[Any, tuple[Any, ...]]] = [
        (sc.driver, (shared, seed, args.preset_every)),
        (soak_solve.small_solves, (shared, seed + 1)),
        (soak_solve.large_solves, (shared, seed + 2)),
        (soak_solve.raw_client, (shared, seed + 3)),
    ]
    targets += [(sc.editor, (shared, seed + 10 + k)) for k in range(args.clients - 4)]
    return [threading.Thread(target=fn, args=a, daemon=True) for fn, a in targets]


def _soak(args: argparse.Namespace, workdir: Path) -> int:
    out = common.out_dir(args.out)
    soak_solve.dense_body()  # built before the clock starts (it is large)
    proc, api, viser = _start(workdir)
    try:
        options = httpx.get(api + "/api/solver/options", timeout=30).json()
        presets = [p["name"] for p in httpx.get(api + "/api/presets", timeout=30).json()["presets"]]
    except (httpx.HTTPError, ValueError, KeyError):
        _stop(proc)
        raise
    t_start = time.perf_counter()
    violations = checks.Violations()
    shared = sc.Shared(api=api, end=t_start + 60.0 * args.minutes, tally=sc.Tally(),
                       violations=violations, ledger=checks.StackLedger(violations),
                       marks=checks.SessionMarks(), gate=sc.Gate(), options=options,
                       presets=presets)  # fmt: skip
    ctx = multiprocessing.get_context("spawn")
    observers = []
    for target in (probes.probe_health, probes.listen):
        receiver, sender = ctx.Pipe(duplex=False)
        process = ctx.Process(target=target, args=(api, 60.0 * args.minutes, sender), daemon=True)
        process.start()
        observers.append((process, receiver))
    threads = _clients(shared, args)
    for th in threads:
        th.start()
    memory: list[tuple[float, float]] = []
    while time.perf_counter() < shared.end:
        memory.append((time.perf_counter() - t_start, rss_mb(proc.pid)))
        time.sleep(min(MEMORY_PERIOD, max(0.0, shared.end - time.perf_counter())))
    memory.append((time.perf_counter() - t_start, rss_mb(proc.pid)))
    for th in threads:
        th.join(60)
    (prober, health), (listener, ws) = observers
    latencies = probes.judge_probes(shared, health.recv() if health.poll(60) else [])
    silent = {"messages": [], "stacks": [], "applied": {}, "error": "the listener sent nothing"}
    sent = ws.recv() if ws.poll(60) else silent
    stream = probes.judge_stream(shared, sent)
    for process in (prober, listener):
        process.join(5)
    stuck = [th.name for th in threads if th.is_alive()]
    if stuck:
        shared.tally.failed("soak", f"clients still waiting 60 s after the end: {stuck}")
    stop_s, rc = _stop(proc)
    free = all(_free(int(u.rsplit(":", 1)[1])) for u in (api, viser))
    tally = shared.tally
    figures = checks.SoakFigures(
        minutes=args.minutes, requests=sum(tally.codes.values()), codes=dict(tally.codes),
        errors_5xx=tally.errors_5xx, shed=tally.shed, over_limit=tally.over_limit,
        health_latencies=latencies, ws_times=stream.times,
        step_gap_max=max(stream.gaps, default=0.0), memory=memory,
        memory_after=args.memory_after, memory_tolerance=args.memory_tolerance,
        stop_s=stop_s, stop_rc=rc, ports_free=free, hard=stream.hard, joint=stream.joint,
        clearance=stream.clearance, safe_periods=stream.safe_periods, applied=stream.applied,
        violations=violations, checks=CHECKS, client_errors=tally.client_errors,
        actions=tally.actions, replies=tally.by_label,
    )  # fmt: skip
    return report(figures, out, args)


def report(f: checks.SoakFigures, out: Path, args: argparse.Namespace) -> int:
    """Print the table and what broke, write ``soak.csv`` and ``soak.json``; 0 when every
    target was met."""
    rows = checks.target_rows(f)
    print(common.header(f"Soak of taskstack serve: {args.minutes:g} min, {args.clients} "
                        "clients + health prober + 1 WebSocket", []))  # fmt: skip
    print(checks.format_targets(rows))
    checks.write_targets(out / "soak.csv", rows)
    details = {
        "errors_5xx": f.errors_5xx[:20],
        "over_limit": sorted(f.over_limit, key=lambda o: -o[1])[:20],
        "violations": {k: {"count": n, "examples": f.violations.examples[k]}
                       for k, n in f.violations.counts.items()},
        "client_errors": f.client_errors[:20], "codes": f.codes, "actions": dict(f.actions),
        "replies": {f"{label} → {status}": n for (label, status), n in sorted(f.replies.items())},
        "memory": f.memory, "ws_windows": checks.ws_windows(f.ws_times),
    }  # fmt: skip
    (out / "soak.json").write_text(json.dumps(details, indent=1, default=str))
    for check, examples in f.violations.examples.items():
        print(f"BROKEN {check} ×{f.violations.counts[check]}: {examples[:3]}")
    for line in f.errors_5xx[:5]:
        print(f"5xx: {line}")
    for label, dt, limit in sorted(f.over_limit, key=lambda o: -o[1])[:5]:
        print(f"over limit: {label} {dt:.2f} s (limit {limit:g} s)")
    for line in f.client_errors[:5]:
        print(f"client error: {line}")
    missed = [r.name for r in rows if not r.met]
    print("PASS" if not missed else f"FAIL: {len(missed)} missed")
    return 0 if not missed else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m taskstack.benchmarks.soak", description=__doc__
    )
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
