"""``taskstack bench cli``: how long the ``taskstack`` command takes to answer, as a user runs it.

Every case is a fresh process of the ``taskstack`` console script (interpreter start-up,
imports, the work, exit), timed from spawn to exit; min / median / max over ``--runs`` runs.
Cases and targets (met: median ≤ target): ``taskstack --help`` 0.3 s; ``taskstack solve
PROBLEM`` 0.8 s; ``taskstack verify PROBLEM RESULT`` of one certified result 0.8 s; and a batch
verify of ``--batch`` documents (the ``--problems`` in turn) in one process, without target.
The certified results are made once beforehand (untimed), in a temporary folder (``TMP`` in
the CSV). Prints the table; ``--out`` gets ``cli_startup.csv``. Exit 1 when a command fails.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from taskstack.benchmarks import common

HELP_TARGET_S = 0.3
SOLVE_TARGET_S = 0.8
VERIFY_TARGET_S = 0.8
DEFAULT_RUNS = 5
DEFAULT_BATCH = 80
DEFAULT_PROBLEMS = ("examples/two_variables.json", "examples/random_4_levels.json")
DEFAULT_OUT = "benchmarks/out/cli"


@dataclass(frozen=True)
class Case:
    """One command line to time; ``target_s`` None: reported, not judged."""

    label: str
    argv: tuple[str, ...]
    target_s: float | None


@dataclass(frozen=True)
class Timing:
    """Wall times [s] of a case's process runs, and the exit code of the last one."""

    case: Case
    times_s: tuple[float, ...]
    returncode: int

    @property
    def median_s(self) -> float:
        return common.median(list(self.times_s))

    @property
    def met(self) -> bool | None:
        if self.case.target_s is None:
            return None
        return self.returncode == 0 and self.median_s <= self.case.target_s

    def row(self) -> dict[str, Any]:
        """The CSV row (also the table's cells)."""
        return {
            "case": self.case.label,
            "runs": len(self.times_s),
            "min_s": min(self.times_s),
            "median_s": self.median_s,
            "max_s": max(self.times_s),
            "target_s": self.case.target_s,
            "met": {None: "—", True: "met", False: "missed"}[self.met],
            "exit": self.returncode,
            "command": " ".join(self.case.argv),
        }


def taskstack_command() -> list[str]:
    """The ``taskstack`` console script of this interpreter's environment (else ``python -m``)."""
    script = Path(sys.executable).with_name("taskstack")
    if script.is_file():
        return [str(script)]
    found = shutil.which("taskstack")
    return [found] if found else [sys.executable, "-m", "taskstack.server.cli"]


def time_case(case: Case, runs: int) -> Timing:
    """Run ``case.argv`` ``runs`` times, output discarded; the wall time of each process."""
    times, code = [], 0
    for _ in range(runs):
        t0 = time.perf_counter()
        code = subprocess.run(case.argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              check=False).returncode  # fmt: skip
        times.append(time.perf_counter() - t0)
    return Timing(case, tuple(times), code)


def table(timings: list[Timing]) -> str:
    """The printed table: one line per case with its target and met/missed."""
    headers = ["case", "runs", "min [s]", "median [s]", "max [s]", "target [s]", "met", "exit"]
    keys = ["case", "runs", "min_s", "median_s", "max_s", "target_s", "met", "exit"]
    return common.format_table(headers, [[t.row()[k] for k in keys] for t in timings])


def _certified(taskstack: list[str], problem: Path, out: Path) -> str | None:
    """Write ``taskstack solve PROBLEM --certificate`` to ``out``; why not, if it fails."""
    done = subprocess.run([*taskstack, "solve", str(problem), "--certificate"],
                          capture_output=True, text=True, check=False)  # fmt: skip
    if done.returncode != 0:
        return f"taskstack solve {problem} --certificate: exit {done.returncode}: {done.stderr}"
    out.write_text(done.stdout, encoding="utf-8")
    return None


def make_cases(taskstack: list[str], problems: list[Path], batch: int, work: Path) -> list[Case]:
    """The four cases over ``problems`` (the first is the one-document case), files in ``work``."""
    docs = [json.loads(p.read_text(encoding="utf-8")) for p in problems]
    batch_file = work / "batch_problems.json"
    batch_file.write_text(json.dumps([docs[i % len(docs)] for i in range(batch)]), "utf-8")
    one, many = work / "result.json", work / "batch_results.json"
    for src, dst in ((problems[0], one), (batch_file, many)):
        why = _certified(taskstack, src, dst)
        if why:
            raise RuntimeError(why)
    name = problems[0].name
    return [
        Case("taskstack --help", (*taskstack, "--help"), HELP_TARGET_S),
        Case(f"taskstack solve {name}", (*taskstack, "solve", str(problems[0])), SOLVE_TARGET_S),
        Case(f"taskstack verify {name} (one result)",
             (*taskstack, "verify", str(problems[0]), str(one)), VERIFY_TARGET_S),
        Case(f"taskstack verify (batch of {batch})",
             (*taskstack, "verify", str(batch_file), str(many)), None),
    ]  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=DEFAULT_RUNS,
                   help=f"process runs per case (default {DEFAULT_RUNS})")  # fmt: skip
    p.add_argument("--batch", type=int, default=DEFAULT_BATCH,
                   help=f"documents of the batch verify (default {DEFAULT_BATCH})")  # fmt: skip
    p.add_argument("--problems", nargs="+", default=list(DEFAULT_PROBLEMS),
                   help="problem documents (the first: solve and one-result verify)")  # fmt: skip
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")


def run(args: argparse.Namespace) -> int:
    """Time every case, print the table, write ``cli_startup.csv``; 1 if a command failed."""
    if args.runs < 1 or args.batch < 1:
        print("taskstack bench cli: --runs and --batch must be ≥ 1", file=sys.stderr)
        return 2
    problems = [Path(p) for p in args.problems]
    if absent := [str(p) for p in problems if not p.is_file()]:
        print(f"taskstack bench cli: --problems: no such file: {', '.join(absent)}",
              file=sys.stderr)  # fmt: skip
        return 2
    taskstack = taskstack_command()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    with tempfile.TemporaryDirectory(prefix="taskstack-bench-cli-") as tmp:
        try:
            cases = make_cases(taskstack, problems, args.batch, Path(tmp))
        except RuntimeError as err:
            print(f"taskstack bench cli: {err}", file=sys.stderr)
            return 1
        timings = [time_case(case, args.runs) for case in cases]
    rows = [{**t.row(), "command": t.row()["command"].replace(tmp, "TMP")} for t in timings]
    title = "taskstack bench cli: start-up of the command (process runs)"
    print(f"{title}\n{'=' * len(title)}")
    print(f"{' '.join(taskstack)}; Python {platform.python_version()}, {os.cpu_count()} CPUs, "
          f"load average {load:.2f} at the start; met: median ≤ target.\n")  # fmt: skip
    print(table(timings))
    path = common.write_csv(common.out_dir(args.out) / "cli_startup.csv", rows)
    print(f"\nwrote {path}")
    return 0 if all(t.returncode == 0 for t in timings) else 1
