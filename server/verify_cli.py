"""``taskstack verify FILE RESULT``: check the certificates of ``taskstack solve --certificate``.

Exit codes: 0 when every result verifies, 1 when one does not (a failed check, or a result
that is not optimal), 2 on bad input (unreadable or invalid files, a result without a
certificate, shapes that do not fit the problem), with a message naming the field.
"""

from __future__ import annotations

import argparse
import json
import sys

from taskstack.hlp.certificate import CertificateError, VerifyReport, verify_result
from taskstack.server.cli_args import EXIT_OK, EXIT_USAGE, documents_or_report, read_json

EXIT_NOT_VERIFIED = 1


def add_verify_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``verify``'s arguments to ``p``; ``func`` runs it."""
    p.description = (
        "Check, from the numbers alone, that each result's certificate proves its x "
        "lexicographically optimal for the problem (exit 0: all verified, 1: one is not, "
        "2: bad input). A batch, both files JSON arrays of the same length, is checked in one "
        "process with one report per item."
    )
    p.add_argument("file", help="problem document JSON, or a JSON array of them ('-': stdin)")
    p.add_argument("result", help="output of `taskstack solve FILE --certificate` (one or a batch)")
    p.add_argument("--json", action="store_true", help="print the reports as JSON")
    p.set_defaults(func=run_verify)


def run_verify(args: argparse.Namespace) -> int:
    """Verify every result of ``args.result`` against the problems of ``args.file``."""
    data, err = read_json(args.file, "FILE")
    results, err2 = (None, None) if err else read_json(args.result, "RESULT")
    if err or err2:
        print(f"taskstack verify: {err or err2}", file=sys.stderr)
        return EXIT_USAGE
    parsed = documents_or_report("taskstack verify", args.file, data)
    if parsed is None:
        return EXIT_USAGE
    docs, batch = parsed
    if batch != isinstance(results, list) or (batch and len(results) != len(docs)):
        got = f"a batch of {len(results)} results" if isinstance(results, list) else "one result"
        want = f"a batch of {len(docs)} problems" if batch else "one problem"
        print(f"taskstack verify: {args.result}: {got} for {want}", file=sys.stderr)
        return EXIT_USAGE
    pairs = list(zip(docs, results if batch else [results], strict=True))
    reports: list[VerifyReport] = []
    errors: list[str] = []
    for i, (doc, res) in enumerate(pairs):
        prefix = f"[{i}]." if batch else ""
        try:
            reports.append(verify_result(doc.to_problem(), res, rate_bounds=doc.to_rate_bounds()))
        except CertificateError as e:
            errors += [f"{prefix}{line}" for line in e.errors]
    if errors:
        print(f"taskstack verify: {args.result}: cannot check:", file=sys.stderr)
        for line in errors:
            print(f"  {line}", file=sys.stderr)
        return EXIT_USAGE
    if args.json:
        out = [r.to_json() for r in reports]
        json.dump(out if batch else out[0], sys.stdout)
        sys.stdout.write("\n")
    else:
        for i, (rep, (_, res)) in enumerate(zip(reports, pairs, strict=True)):
            head = f"problem {i}" if batch else "problem"
            how = f"{res.get('method', '?')}, regularization {res.get('regularization', '?')}"
            print(f"{head} ({how}): {'verified' if rep.ok else 'NOT VERIFIED'}")
            print(rep.format() if rep.levels else "\n".join(f"  {m}" for m in rep.messages))
    return EXIT_OK if all(r.ok for r in reports) else EXIT_NOT_VERIFIED
