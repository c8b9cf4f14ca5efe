"""``taskstack bench NAME``: every benchmark as a sub-command (also ``python -m benchmarks``).

``taskstack`` finds this command through the entry point ``taskstack.commands`` (see
pyproject.toml): the application (``server``) never imports the benchmarks, which depend on
it and not the other way round.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from types import ModuleType

from taskstack.benchmarks import (
    accuracy,
    dt_vs_slp,
    highs_options,
    hotstart,
    mink_levels,
    qp_backends,
    soak,
    step,
)

BENCHMARKS: dict[str, tuple[ModuleType, str]] = {
    "accuracy": (accuracy, "letter Table I: accuracy of WLP variants vs SLP, random family"),
    "dt": (dt_vs_slp, "letter Fig. 3: duality-trick LP vs SLP, time and LP size"),
    "hotstart": (hotstart, "hot-started control loop on a dual-arm-sized stack"),
    "step": (step, "one control step of every method on the same dual-arm sequence"),
    "highs": (highs_options, "HiGHS options for the control loop: run() time, hot-start errors"),
    "qp": (qp_backends, "QP backends: hqp on DAQP vs ProxSuite, the exact ℓ2 step"),
    "soak": (soak, "a soak of taskstack serve: concurrent clients, limits held (exit 1 on a miss)"),
    "mink": (mink_levels, "mink.solve_ik (weighted) vs the strict mink adapter, dual iiwa"),
}


def add_bench_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``bench`` (with ``accuracy``, ``dt``, ``hotstart``) to ``subparsers``."""
    bench = subparsers.add_parser("bench", help="run a benchmark (tables, CSV, PNG)")
    sub = bench.add_subparsers(dest="bench", required=True)
    for name, (module, help_text) in BENCHMARKS.items():
        p = sub.add_parser(name, help=help_text, description=module.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
        module.add_arguments(p)
        p.set_defaults(bench_run=module.run)
    bench.set_defaults(func=run_bench)
    return bench


def run_bench(args: argparse.Namespace) -> int:
    """Run the benchmark selected by ``add_bench_parser``'s arguments; its exit code."""
    runner: Callable[[argparse.Namespace], int] | None = getattr(args, "bench_run", None)
    if runner is None:
        runner = BENCHMARKS[args.bench][0].run
    return runner(args)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry: ``python -m benchmarks accuracy|dt|hotstart …``."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks")
    sub = parser.add_subparsers(dest="command", required=True)
    add_bench_parser(sub)
    return run_bench(parser.parse_args(["bench", *(argv if argv is not None else [])]))
