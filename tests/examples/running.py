"""Run an example script as a user does (a fresh process, a scratch working directory), and
the server one of them talks to."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from queue import Queue

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NUMBER = r"[-+]?\d+(?:\.\d*)?(?:e[-+]?\d+)?"
TIMEOUT = 600.0  # [s] generous: a loaded CI machine


def run_example(name: str, *args: str, cwd: Path) -> str:
    """The stdout of ``examples/<name>`` run with ``args`` in ``cwd``; fails on a non-zero exit."""
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        cwd=cwd,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def numbers(text: str) -> list[float]:
    """Every number in ``text``, in order."""
    return [float(x) for x in re.findall(NUMBER, text)]


def after(text: str, label: str) -> list[list[float]]:
    """The numbers after ``label`` on every line that starts with it (leading spaces ignored,
    ``label`` followed by a space, ``|`` or ``:``), in order."""
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith(label) and line[len(label) : len(label) + 1] in (" ", "|", ":"):
            out.append(numbers(line[len(label) :]))
    return out


@contextmanager
def served(timeout: float = 60.0) -> Iterator[str]:
    """A real ``taskstack serve`` on free ports: yields its API URL; stopped with Ctrl-C
    (SIGINT) afterwards, which must end it cleanly (exit 0, ``stopped`` printed)."""
    cmd = [sys.executable, "-m", "taskstack.server.serve", "--port", "0", "--viser-port", "0"]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)  # fmt: skip
    lines: Queue[str | None] = Queue()
    threading.Thread(target=lambda: [*map(lines.put, proc.stdout), lines.put(None)],
                     daemon=True).start()  # fmt: skip
    try:
        seen, url, end = [], None, time.monotonic() + timeout
        while url is None or not seen[-1].startswith("ready"):
            line = lines.get(timeout=max(0.1, end - time.monotonic()))
            assert line is not None, "serve exited before it was ready:\n" + "".join(seen)
            seen.append(line)
            found = re.search(r"Taskstack API: (http://\S+)", line)
            url = found.group(1) if found else url
        yield url
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0
        rest = []
        while (line := lines.get(timeout=5)) is not None:
            rest.append(line)
        assert "stopped" in "".join(rest)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
