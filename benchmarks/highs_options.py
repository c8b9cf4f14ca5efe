"""Which HiGHS options for the control loop (``taskstack bench highs``).

Two sequences: the dual-arm preset's states recorded once (closed loop, as ``bench step``),
and the synthetic 1000-step hot-start sequence of ``bench hotstart`` (where one hot start
ended "Not Set" with scaling on). One kept ``Solver(Method.WLP, regularization=L1)`` per
option set and sequence solves every step, the option sets interleaved step by step. A third
sequence, the dual-arm states again, is solved by ``Solver(Method.DT)`` (a 626 × 642 LP)
with the live budget (0.4·Ts = 2 ms), its pricing options interleaved the same way. Reported per
option set: the median / p99 time of HiGHS ``run()`` (``SolveResult.solver_time_s``, the
retry included), the whole ``Solver.solve`` call, simplex iterations per call, and how many
first runs ended in an error status ("Not Set", "Unknown": the hot start failed and the cold
primal retry answered), and failed calls (with a budget: time limits).
``taskstack.hlp.backends.highs.HIGHS_OPTIONS`` holds the chosen set (``LARGE_LP_OPTIONS`` on top of
it for DT); the others are the alternatives tried. Writes ``highs_options.csv``.
"""

from __future__ import annotations

import argparse

import numpy as np
from taskstack.benchmarks import common, hotstart
from taskstack.benchmarks.step import PRESET, record_sequence
from taskstack.hlp.backends.highs import HIGHS_OPTIONS, LARGE_LP_OPTIONS, HighsLP
from taskstack.hlp.settings import Method, Regularization
from taskstack.hlp.solver import Solver
from taskstack.presets import load_preset
from taskstack.server.sim.session import SOLVE_BUDGET
from taskstack.stack import StackState, compile_stack

OPTION_SETS: dict[str, dict[str, object]] = {
    "chosen (HIGHS_OPTIONS)": {},
    "HiGHS threads default": {"threads": 0},
    "scaling on (strategy 1)": {"simplex_scale_strategy": 1},
    "scaling on (strategy 2)": {"simplex_scale_strategy": 2},
    "Devex pricing": {"simplex_dual_edge_weight_strategy": 1},
    "Dantzig pricing": {"simplex_dual_edge_weight_strategy": 0},
    "no cost perturbation": {"dual_simplex_cost_perturbation_multiplier": 0.0},
}
# DT's folded LP: the chosen set is HIGHS_OPTIONS + LARGE_LP_OPTIONS (Devex pricing).
DT_OPTION_SETS: dict[str, dict[str, object]] = {
    f"chosen for DT ({LARGE_LP_OPTIONS})": {},
    "dual steepest edge (HiGHS's choice)": {"simplex_dual_edge_weight_strategy": -1},
    "Dantzig pricing": {"simplex_dual_edge_weight_strategy": 0},
}


def _solver(options: dict[str, object], method: Method = Method.WLP) -> tuple[Solver, HighsLP]:
    """A kept ℓ1 solver of ``method`` with ``options`` set on its HiGHS LP (and that LP)."""
    solver = Solver(method, regularization=Regularization.L1)
    lp = solver.highs_lp
    assert lp is not None  # an LP method
    for name, value in options.items():
        lp.set_option(name, value)
    return solver, lp


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=2000, help="recorded states")
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    out = common.out_dir(args.out)
    preset = load_preset(PRESET)
    ts = preset.stack.solver.ts  # [s] the control period: DT gets the live budget
    print(common.header("HiGHS options on control-loop sequences (taskstack bench highs)", [
        f"chosen: {HIGHS_OPTIONS}",
        f"{args.steps} recorded states of {PRESET} and the 1000-step synthetic hot-start",
        "sequence; one kept wlp-ℓ1 Solver per option set and sequence; then the recorded",
        f"states by dt-ℓ1 with the live budget ({SOLVE_BUDGET:g}·Ts = {SOLVE_BUDGET * ts * 1e3:g}"
        " ms), its HiGHS options over HIGHS_OPTIONS.",
    ]))  # fmt: skip
    states = record_sequence(args.steps)
    synthetic = hotstart.record_sequence(1000, args.seed)
    stacks = {label: compile_stack(preset.stack, preset.make_robot())
              for label in [*OPTION_SETS, *DT_OPTION_SETS]}  # fmt: skip
    rows = []
    for seq_name in ("dual arm", "synthetic", "dual arm, dt"):
        sets = DT_OPTION_SETS if seq_name == "dual arm, dt" else OPTION_SETS
        method = Method.DT if seq_name == "dual arm, dt" else Method.WLP
        budget = SOLVE_BUDGET * ts if method == Method.DT else None
        solvers = {label: _solver(opts, method) for label, opts in sets.items()}
        samples: dict[str, dict[str, list[float]]] = {
            k: {"run": [], "call": [], "it": [], "bad": []} for k in sets
        }
        steps = synthetic if seq_name == "synthetic" else states
        for item in common.progress(steps, total=len(steps), desc=seq_name,
                                    enabled=not args.no_progress):  # fmt: skip
            for label in sets:
                problem = (item if seq_name == "synthetic"
                           else stacks[label].fill(StackState(*item)))  # fmt: skip
                res = solvers[label][0].solve(problem, time_limit_s=budget)
                d = samples[label]
                d["run"].append(res.solver_time_s)
                d["call"].append(res.wall_time_s)
                d["it"].append(res.iterations)
                d["bad"].append(0.0 if res.ok else 1.0)
        for label, d in samples.items():
            rows.append({
                "sequence": seq_name,
                "options": label,
                "run_median_us": common.median(d["run"]) * 1e6,
                "run_p99_us": common.percentile(d["run"], 99) * 1e6,
                "call_median_us": common.median(d["call"]) * 1e6,
                "iterations_mean": common.mean(d["it"]),
                "iterations_max": float(np.max(d["it"])),
                "first_run_errors": solvers[label][1].first_run_errors,
                "failures": int(sum(d["bad"])),
            })  # fmt: skip
    common.write_csv(out / "highs_options.csv", rows)
    print(common.format_table(
        ["sequence", "options", "run() med µs", "run() p99 µs", "call med µs", "iter mean",
         "iter max", "hot-start errors", "failures"],
        [[r["sequence"], r["options"], r["run_median_us"], r["run_p99_us"], r["call_median_us"],
          r["iterations_mean"], r["iterations_max"], r["first_run_errors"], r["failures"]]
         for r in rows],
    ))  # fmt: skip
    print(f"\nwrote {out / 'highs_options.csv'}")
    return 0
