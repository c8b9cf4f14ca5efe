"""``taskstack solve FILE``: solve a problem document (or a JSON array of them), JSON out.

Exit codes: 0 when the input was valid (each result carries its own status), 2 with a
one-line-per-field message on stderr when it was not.
"""

from __future__ import annotations

import argparse
import json
import sys

from taskstack.hlp.settings import Method, QPBackend, Regularization
from taskstack.server.cli_args import (
    EXIT_OK,
    EXIT_USAGE,
    documents_or_report,
    positive_float,
    read_json,
)


def add_solve_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``solve``'s arguments to ``p``; ``func`` runs it."""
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
    p.set_defaults(func=run_solve)


def run_solve(args: argparse.Namespace) -> int:
    """Solve every document of ``args.file``; print the results (one, or a batch) as JSON."""
    from taskstack.hlp.methods.dt_plan import first_dt_refusal
    from taskstack.hlp.solver import Solver

    data, err = read_json(args.file, "FILE")
    if err:
        print(f"taskstack solve: {err}", file=sys.stderr)
        return EXIT_USAGE
    parsed = documents_or_report("taskstack solve", args.file, data)
    if parsed is None:
        return EXIT_USAGE
    docs, batch = parsed
    refused = first_dt_refusal(docs, args.regularization) if args.method == Method.DT else None
    if refused is not None:
        i, why = refused
        where = f"document {i}" if batch else "the document"
        print(f"taskstack solve: {args.file}: {where}: --method dt: {why}", file=sys.stderr)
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
