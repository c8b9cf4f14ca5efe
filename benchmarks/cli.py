"""``taskstack bench NAME`` (or ``python -m taskstack.benchmarks NAME``): the benchmarks.

``taskstack`` finds this command through the entry point ``taskstack.commands`` (see
pyproject.toml): the application never imports the benchmarks, which depend on it and not the
other way round. A benchmark's module is imported only when that benchmark runs; one whose
optional packages are missing says which extra installs them and exits 2.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from functools import partial
from importlib import import_module
from importlib.util import find_spec

from taskstack.server.cli_args import EXIT_USAGE, LazyParser


@dataclass(frozen=True)
class Benchmark:
    """A benchmark module (``add_arguments(parser)``, ``run(args) -> int``) and what it needs."""

    module: str
    help: str
    requires: tuple[str, ...] = ()  # importable names beyond the runtime dependencies
    extra: str = ""  # the pyproject extra that installs them


BENCHMARKS: dict[str, Benchmark] = {
    "accuracy": Benchmark(
        "accuracy", "letter Table I: accuracy of WLP variants vs SLP, random family"
    ),
    "dt": Benchmark("dt_vs_slp", "letter Fig. 3: duality-trick LP vs SLP, time and LP size"),
    "hotstart": Benchmark("hotstart", "hot-started control loop on a dual-arm-sized stack"),
    "step": Benchmark("step", "one control step of every method on the same dual-arm sequence"),
    "pivots": Benchmark("kept_pivots", "dual simplex pivots from a refused kept basis, on and off"),
    "highs": Benchmark(
        "highs_options", "HiGHS options for the control loop: run() time, hot-start errors"
    ),
    "qp": Benchmark("qp_backends", "QP backends: hqp on DAQP vs ProxSuite, the exact ℓ2 step"),
    "hqp-accuracy": Benchmark(
        "hqp_accuracy", "hqp vs an exact lexicographic least-squares reference, per level"
    ),
    "hqp-check-cost": Benchmark(
        "hqp_check_cost", "hqp's level check in the control loop: Solver.solve with and without"
    ),
    "soak": Benchmark(
        "soak",
        "a soak of taskstack serve: concurrent clients, limits held (exit 1: a miss)",
        requires=("httpx", "websockets"),
        extra="test",
    ),
    "mink": Benchmark(
        "mink_levels",
        "mink.solve_ik (weighted) vs the strict mink adapter, dual iiwa",
        requires=("mink", "qpsolvers"),
        extra="mink",
    ),
    "mink-rows": Benchmark(
        "mink_rows",
        "the strict mink adapter's rows: compiled vs mink's own calls, in turns",
        requires=("mink", "qpsolvers"),
        extra="mink",
    ),
    "solve-cost": Benchmark(
        "solve_cost", "the /api/solve cost model against measured solve times, dense documents"
    ),
    "cli": Benchmark(
        "cli_startup", "start-up of the taskstack command: --help, solve, verify (process runs)"
    ),
    "sessions": Benchmark(
        "session_cost",
        "CPU and memory per visitor's session of serve --sessions N",
        requires=("httpx", "websockets"),
        extra="test",
    ),
    "sweep": Benchmark(
        "sweep", "taskstack sweep: per-cell overhead, dispatch cost, 1 vs 2 worker throughput"
    ),
}


def missing_packages(bench: Benchmark) -> list[str]:
    """The packages of ``bench.requires`` that cannot be imported here."""
    return [name for name in bench.requires if find_spec(name) is None]


def _missing_message(name: str, bench: Benchmark, missing: list[str]) -> str:
    return (
        f"taskstack bench {name}: needs {', '.join(missing)} "
        f"(pip install 'taskstack[{bench.extra}]')\n"
    )


def _add_benchmark_arguments(name: str, parser: argparse.ArgumentParser) -> None:
    bench = BENCHMARKS[name]
    missing = missing_packages(bench)
    if missing:
        parser.exit(EXIT_USAGE, _missing_message(name, bench, missing))
    try:
        module = import_module(f"taskstack.benchmarks.{bench.module}")
    except ModuleNotFoundError as err:  # a requirement that find_spec saw but cannot load
        top = (err.name or "").partition(".")[0]
        if top not in bench.requires:
            raise
        parser.exit(EXIT_USAGE, _missing_message(name, bench, [top]))
    parser.description = module.__doc__
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    module.add_arguments(parser)
    parser.set_defaults(bench_run=module.run)


def add_bench_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``bench`` (one subcommand per entry of ``BENCHMARKS``) to ``subparsers``."""
    bench = subparsers.add_parser("bench", help="run a benchmark (tables, CSV, PNG)")
    sub = bench.add_subparsers(dest="bench", required=True, parser_class=LazyParser)
    for name, entry in BENCHMARKS.items():
        sub.add_parser(name, help=entry.help, populate=partial(_add_benchmark_arguments, name))
    bench.set_defaults(func=run_bench)
    return bench


def run_bench(args: argparse.Namespace) -> int:
    """Run the benchmark selected by ``add_bench_parser``'s arguments; its exit code."""
    return int(args.bench_run(args))


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry: ``python -m taskstack.benchmarks accuracy|dt|hotstart …``."""
    parser = argparse.ArgumentParser(prog="python -m taskstack.benchmarks")
    sub = parser.add_subparsers(dest="command", required=True)
    add_bench_parser(sub)
    argv = sys.argv[1:] if argv is None else argv
    return run_bench(parser.parse_args(["bench", *argv]))
