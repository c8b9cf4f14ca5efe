"""``taskstack sweep SPEC.yaml --out DIR``: run a spec's cells, a row each, and summarise them.

Each scene cell is the headless run of ``taskstack run --headless`` with the cell's method,
regularisation, QP backend, γ, rate bound, period, robot, duration and its seed's perturbed
start state and targets; each problem cell solves one raw problem (the letter's random family
or a problem document) with the cell's method and with SLP. Writes DIR/cells.parquet (CSV
without pyarrow), DIR/summary.md (median and p95 per method) and DIR/plots/*.png. A rerun
skips the cells already in the table. The spec's format: docs/SWEEPS.md.

Engines: local worker processes (--workers N, default: the CPUs here) or Ray (--ray auto |
ADDRESS | local; pip install 'taskstack[ray]').

Exit codes: 0 when the sweep ran (failed cells are rows, not errors), 2 with the field named on
stderr for a bad spec or arguments.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from taskstack.server.cli_args import EXIT_OK, EXIT_USAGE

if TYPE_CHECKING:
    from taskstack.server.sweep.runner import Engine


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be ≥ 1")
    return value


def add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``sweep``'s arguments (and this module's docstring as description) to ``p``."""
    p.description = __doc__
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("spec", metavar="SPEC.yaml", help="the sweep specification")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (resumed)")
    p.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="local worker processes (default: the CPUs); --ray local: its CPUs",
    )
    p.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run on Ray: auto (this node's cluster), HEAD:6379, ray://HEAD:10001, "
                   "or local (a Ray instance here)")  # fmt: skip
    p.add_argument("--chunk", type=_positive_int, default=1,
                   help="cells per Ray task (spreads its cost on large clusters)")  # fmt: skip
    p.add_argument("--retry-failed", action="store_true",
                   help="rerun the cells of the table whose status is not ok")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_sweep_cli)


def make_engine(ray: str | None, workers: int | None, cell_function: str, timeout_s: float,
                chunk: int = 1) -> Engine:  # fmt: skip
    """The local pool, or Ray when ``ray`` names an address."""
    if ray is not None:
        from taskstack.server.sweep.ray_engine import RayEngine

        return RayEngine(ray, workers, cell_function, timeout_s, chunk=chunk)
    from taskstack.server.sweep.local_pool import LocalPool

    return LocalPool(workers or os.cpu_count() or 1, cell_function, timeout_s)


def run_sweep_cli(args: argparse.Namespace) -> int:
    """Run ``taskstack sweep`` from parsed arguments; the exit code."""
    from taskstack.server.sweep.cells import expand
    from taskstack.server.sweep.runner import run_sweep
    from taskstack.server.sweep.spec import SpecError, load_spec
    from taskstack.server.sweep.worker import DEFAULT_CELL_FUNCTION

    try:
        spec = load_spec(args.spec)
        cells = expand(spec)
    except SpecError as err:
        print(f"taskstack sweep: {args.spec}: invalid spec:", file=sys.stderr)
        for line in err.lines:
            print(f"  {line}", file=sys.stderr)
        return EXIT_USAGE
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f"taskstack sweep: cannot create {out}: {err.strerror}", file=sys.stderr)
        return EXIT_USAGE
    try:
        engine = make_engine(args.ray, args.workers, DEFAULT_CELL_FUNCTION, spec.timeout_s,
                             args.chunk)  # fmt: skip
    except (RuntimeError, ConnectionError, ValueError) as err:
        print(f"taskstack sweep: {err}", file=sys.stderr)
        return EXIT_USAGE
    try:
        report = run_sweep(spec, cells, engine, out, retry_failed=args.retry_failed,
                           progress=not args.no_progress)  # fmt: skip
    finally:
        engine.close()
    rate = report.ran / report.wall_s if report.wall_s > 0 else 0.0
    print(f"{spec.name}: {report.cells} cells, {report.skipped} already done, {report.ran} run "
          f"on {engine.name} ({engine.workers} workers) in {report.wall_s:.1f} s "
          f"({rate:.2f} cells/s), {report.failed} failed, {report.retried} retried; "
          f"table {report.table}, summary {report.summary}")  # fmt: skip
    return EXIT_OK


__all__ = ["add_sweep_arguments", "make_engine", "run_sweep_cli"]
