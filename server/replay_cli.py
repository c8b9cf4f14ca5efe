"""``taskstack replay FILE``: the figures of a recorded run, without simulating it again.

FILE is a recording (``.json`` or ``.json.gz``, format ``taskstack-recording``: the page's
Record, or ``POST /api/recording/stop`` then ``GET /api/recording``). The metrics are those of
``taskstack run --headless --metrics``, computed from the recorded step records — a replay's
figures are the run's own.

Exit codes: 0 when read and written; 2 with a message naming the problem on stderr (an
unreadable file, not JSON, a field of the wrong type: ``records.12.q: missing``).
"""

from __future__ import annotations

import argparse
import sys

from taskstack.server.cli_args import EXIT_OK, EXIT_USAGE, write_metrics


def add_replay_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``replay``'s arguments (and this module's docstring as description) to ``p``."""
    p.description = __doc__
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("file", metavar="FILE", help="a recording (.json or .json.gz)")
    p.add_argument("--metrics", metavar="OUT.json", default=None,
                   help="write the metrics JSON here ('-' = stdout)")  # fmt: skip
    p.add_argument("--plots", metavar="DIR", default=None, help="write PNG plots into DIR")
    p.set_defaults(func=replay)


def replay(args: argparse.Namespace) -> int:
    """Run ``taskstack replay`` from parsed arguments; the exit code."""
    from taskstack.server.sim.recording import RecordingError, load

    try:
        recording = load(args.file)
    except RecordingError as err:
        print(f"taskstack replay: {args.file}: {err}", file=sys.stderr)
        return EXIT_USAGE
    metrics = recording.metrics().to_json()
    if not write_metrics(metrics, args.metrics, "taskstack replay"):
        return EXIT_USAGE
    if args.plots:
        from taskstack.server.sim.plots import write_plots

        try:
            write_plots(list(recording.records), recording.joints, args.plots)
        except OSError as err:
            print(f"taskstack replay: cannot write plots to {args.plots}: {err}",
                  file=sys.stderr)  # fmt: skip
            return EXIT_USAGE
    progress = ", ".join(f"{k}={v:.3f}" for k, v in metrics["progress_final"].items()) or "-"
    print(f"{recording.preset}: {metrics['steps']} recorded steps of {recording.ts} s "
          f"({metrics['duration_s']:.2f} s) with {recording.method}+{recording.regularization};"
          f" failures {metrics['failures']}; progress {progress}",
          file=sys.stderr if args.metrics == "-" else sys.stdout)  # fmt: skip
    return EXIT_OK
