"""``taskstack run PRESET_OR_FILE --headless``: simulate as fast as possible and report.

PRESET_OR_FILE is a preset name, a preset file (scene, start state, stack, timeline — what
``GET /api/experiment`` exports) or a stack document (it runs from the start state it names,
else from the neutral configuration, and says so). The run is deterministic: no wall-time
budget limits a solve (the live server's loop has one).

Exit codes: 0 when the run completed (solve failures are counted in the metrics, not fatal),
2 with a message on stderr for bad input (unknown preset, unreadable/invalid file, a scene
without MuJoCo model, a non-positive duration) or without ``--headless`` (to watch a run
live, use ``taskstack serve --preset NAME``).
"""

from __future__ import annotations

import argparse
import sys

from taskstack.hlp.settings import Method, Regularization
from taskstack.server.cli_args import EXIT_OK, EXIT_USAGE, positive_float, write_metrics


def add_run_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``run`` to ``subparsers`` and return its parser."""
    p = subparsers.add_parser("run")
    add_run_arguments(p)
    return p


def add_run_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``run``'s arguments (and this module's docstring as description) to ``p``."""
    p.description = __doc__
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("target", metavar="PRESET_OR_FILE",
                   help="preset (dual_arm_assembly, didactical) or .yaml/.json file")  # fmt: skip
    p.add_argument("--headless", action="store_true", help="no server: run and report")
    p.add_argument("--duration", type=positive_float, default=None,
                   help="simulated time [s] (default: the preset's, else 5)")  # fmt: skip
    p.add_argument("--method", choices=[m.value for m in Method], default=None,
                   help="override the stack's solver method")  # fmt: skip
    p.add_argument("--regularization", choices=[r.value for r in Regularization], default=None,
                   help="override the stack's regularisation")  # fmt: skip
    p.add_argument("--gamma", type=positive_float, default=None,
                   help="γ for levels without one (adaptive: the starting γ)")  # fmt: skip
    p.add_argument("--metrics", metavar="OUT.json", default=None,
                   help="write the metrics JSON here ('-' = stdout)")  # fmt: skip
    p.add_argument("--plots", metavar="DIR", default=None, help="write PNG plots into DIR")
    p.set_defaults(func=run_headless)


def _summary(m: dict) -> str:
    dist = m["min_distance"]
    return (
        f"{m['preset']}: {m['steps']} steps of {m['ts']} s with {m['method']}+"
        f"{m['regularization']} in {m['wall_time_s']:.2f} s wall "
        f"(real-time factor {m['real_time_factor']:.2f}); step "
        f"{m['step_time_us']['median']:.0f} µs median, solver "
        f"{m['solve_time_us']['median']:.0f} µs; joints actuated "
        f"{m['joints_actuated_mean']:.2f}; failures {m['failures']}; "
        f"min distance {'-' if dist is None else f'{dist:.4f} m'}; progress "
        + (", ".join(f"{k}={v:.3f}" for k, v in m["progress_final"].items()) or "-")
    )


def run_headless(args: argparse.Namespace) -> int:
    """Run ``taskstack run`` from parsed arguments; the exit code."""
    if not getattr(args, "headless", False):
        print("taskstack run: use --headless (to watch a run live: taskstack serve --preset "
              "NAME)", file=sys.stderr)  # fmt: skip
        return EXIT_USAGE
    from taskstack.server.sim.headless import (
        SessionError,
        TargetError,
        clearance_of,
        load_target,
        run_preset,
        start_note,
    )
    from taskstack.server.sim.session import stack_settings

    try:
        preset = load_target(args.target)
        note = start_note(preset)
        if note:
            print(note, file=sys.stderr)
        run = run_preset(
            preset,
            duration=args.duration,
            solver=stack_settings(preset.stack, method=args.method,
                                  regularization=args.regularization, gamma=args.gamma),
        )  # fmt: skip
    except (TargetError, SessionError) as err:
        print(f"taskstack run: {err}", file=sys.stderr)
        return EXIT_USAGE
    metrics = run.metrics.to_json()
    if not write_metrics(metrics, args.metrics, "taskstack run"):
        return EXIT_USAGE
    if args.plots:
        from taskstack.server.sim.plots import write_plots

        try:
            write_plots(run.records, run.joint_names, args.plots,
                        clearance=clearance_of(preset.stack))  # fmt: skip
        except OSError as err:
            print(f"taskstack run: cannot write plots to {args.plots}: {err}", file=sys.stderr)
            return EXIT_USAGE
    print(_summary(metrics), file=sys.stderr if args.metrics == "-" else sys.stdout)
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry: ``python -m taskstack.server.sim.cli run PRESET --headless …``."""
    parser = argparse.ArgumentParser(prog="taskstack")
    sub = parser.add_subparsers(dest="command", required=True)
    add_run_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
