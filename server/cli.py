"""``taskstack`` command line.

Exit codes: 0 when the input was valid (each result carries its own status),
2 with a one-line-per-field message on stderr when it was not.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from importlib.metadata import entry_points

from taskstack.hlp.methods.dt import dt_refusal
from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.hlp.solver import Solver
from taskstack.server.cli_args import (
    EXIT_OK,
    EXIT_USAGE,
    documents_or_report,
    positive_float,
    read_json,
)

COMMANDS_GROUP = "taskstack.commands"  # entry points adding sub-commands (parsers → func)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="taskstack",
        description="Strictly hierarchical task specifications solved as one weighted LP.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", help="solve a problem document (or a JSON array of them)")
    p.add_argument("file", help="problem document JSON ('-' for stdin)")
    p.add_argument("--method", choices=[m.value for m in Method], default=Method.WLP.value)
    p.add_argument("--gamma", type=positive_float, default=None,
                   help="γ for levels without one (adaptive: the starting γ)")  # fmt: skip
    p.add_argument("--regularization", choices=[r.value for r in Regularization],
                   default=Regularization.NONE.value)  # fmt: skip
    p.add_argument("--qp-backend", choices=[b.value for b in QPBackend],
                   default=QPBackend.DAQP.value, help="QP solver of ℓ2 steps and hqp")  # fmt: skip
    p.add_argument("--indent", type=int, default=None, help="pretty-print the JSON output")
    p.add_argument("--certificate", action="store_true",
                   help="add a checkable optimality certificate to each result")  # fmt: skip
    from taskstack.server.serve import add_serve_parser
    from taskstack.server.sim.cli import add_run_parser

    add_run_parser(sub)
    add_serve_parser(sub)
    from taskstack.server.verify_cli import add_verify_parser

    add_verify_parser(sub)
    for ep in entry_points(group=COMMANDS_GROUP):  # e.g. `bench` (benchmarks/cli.py)
        ep.load()(sub)
    return parser


def cmd_solve(args: argparse.Namespace) -> int:
    data, err = read_json(args.file, "FILE")
    if err:
        print(f"taskstack solve: {err}", file=sys.stderr)
        return EXIT_USAGE
    parsed = documents_or_report("taskstack solve", args.file, data)
    if parsed is None:
        return EXIT_USAGE
    docs, batch = parsed
    if args.method == Method.DT:
        for i, d in enumerate(docs):
            why = dt_refusal(d.to_problem(), regularization=args.regularization,
                             rate_bounds=d.to_rate_bounds())  # fmt: skip
            if why is not None:
                where = f"document {i}" if batch else "the document"
                print(f"taskstack solve: {args.file}: {where}: --method dt: {why}",
                      file=sys.stderr)  # fmt: skip
                return EXIT_USAGE
    solver = Solver(args.method, regularization=args.regularization, gamma=args.gamma,
                    qp_backend=args.qp_backend)  # fmt: skip
    results = []
    for d in docs:
        prob, rb = d.to_problem(), d.to_rate_bounds()
        res = solver.solve(prob, rate_bounds=rb)
        if args.certificate:
            from taskstack.hlp.certificate import certify_result

            results.append(certify_result(prob, res, rate_bounds=rb))
        else:
            results.append(res.to_json())
    json.dump(results if batch else results[0], sys.stdout, indent=args.indent)
    sys.stdout.write("\n")
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)  # argparse exits with 2 on bad usage
    if args.command == "solve":
        return cmd_solve(args)
    if args.command == "verify":
        from taskstack.server.verify_cli import run_verify

        return run_verify(args)
    if args.command == "serve":
        from taskstack.server.serve import run_serve

        return run_serve(args)
    if args.command == "run":
        from taskstack.server.sim.cli import run_headless

        return run_headless(args)
    if hasattr(args, "func"):  # a command of another package (an entry point)
        return int(args.func(args))
    parser.error(f"unknown command {args.command}")
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
