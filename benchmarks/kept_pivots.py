"""Dual simplex pivots from a refused kept basis, on and off, on one dual-arm sequence.

``taskstack bench step``'s recorded closed loop of ``dual_arm_assembly`` is replayed twice per
method by two sessions with the same solver, one with the pivots
(:mod:`taskstack.hlp.backends.kept_pivots`) and one without (HiGHS answers every refused
basis), in turns of ``--block`` steps so both see the same caches and machine noise. Reported
per method and side: the control step's and ``Solver.solve``'s median and p99, the LP solves
HiGHS ran and those the pivots answered (per 1000 steps), and how the pivots ended. Writes
``kept_pivots.csv`` to ``--out``. Timings are never asserted in tests.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

from taskstack.benchmarks import common
from taskstack.benchmarks.step import PRESET, Config, record_sequence
from taskstack.hlp.backends import kept_pivots
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Method, Regularization
from taskstack.presets import load_preset
from taskstack.server.sim.heap import settle_heap
from taskstack.server.sim.session import SOLVE_BUDGET, Session

DEFAULT_STEPS = 2000
DEFAULT_BLOCK = 50
METHODS = (Method.WLP, Method.WLP_ADAPTIVE, Method.SLP)
SIDES = (True, False)  # pivots on, off


def compare(states: list, method: Method, block: int) -> list[dict[str, Any]]:
    """One row per side: ``method`` (ℓ1) replayed over ``states`` with and without pivots."""
    preset = load_preset(PRESET)
    settings = Config(method, Regularization.L1).settings
    sessions = []
    for pivots in SIDES:  # each primed (its first solve) with its own side of the switch
        kept_pivots.set_enabled(pivots)
        sessions.append(Session(preset, solver=settings, capacity=1, measure_every_step=False,
                                solve_budget=SOLVE_BUDGET))  # fmt: skip
    control: list[list[float]] = [[] for _ in SIDES]
    solve: list[list[float]] = [[] for _ in SIDES]
    highs = [0 for _ in SIDES]  # LP solves HiGHS ran
    last: list[SolveResult] = []
    for session in sessions:  # each step's result (did HiGHS run?)
        session.solver.solve = _recording(session.solver.solve, last)  # type: ignore[method-assign]
    settle_heap()
    try:
        for k in range(0, len(states), block):
            for i, (pivots, session) in enumerate(zip(SIDES, sessions, strict=True)):
                kept_pivots.set_enabled(pivots)
                for q, qdot, s, t in states[k : k + block]:
                    session.set_state(q, qdot, s, t)
                    rec = session.step()
                    control[i].append(rec.control_time_s)
                    solve[i].append(rec.solve_wall_time_s)
                    highs[i] += sum(r.solves - r.kept_basis_solves for r in last)
                    last.clear()
    finally:
        kept_pivots.set_enabled(True)
    rows = []
    per = 1000 / max(len(states), 1)
    for i, pivots in enumerate(SIDES):
        lp = sessions[i].solver.highs_lp
        outcomes = lp.pivot_outcomes if lp is not None else [0] * kept_pivots.PIVOT_OUTCOMES
        rows.append({
            "method": str(method),
            "pivots": "on" if pivots else "off",
            "control_median_us": common.median(control[i]) * 1e6,
            "control_p99_us": common.percentile(control[i], 99) * 1e6,
            "solve_median_us": common.median(solve[i]) * 1e6,
            "solve_p99_us": common.percentile(solve[i], 99) * 1e6,
            "highs_runs_per_1000_steps": highs[i] * per,
            "pivoted_per_1000_steps": outcomes[kept_pivots.PIVOTS_ACCEPTED] * per,
            **{f"pivots_{name.replace(' ', '_')}": n
               for name, n in zip(kept_pivots.PIVOT_OUTCOME_NAMES, outcomes, strict=True)},
        })  # fmt: skip
    return rows


def _recording(solve: Callable[..., SolveResult], out: list[SolveResult]) -> Callable[..., Any]:
    """``solve`` appending each result to ``out``."""

    def recorded(*args: Any, **kwargs: Any) -> SolveResult:
        res = solve(*args, **kwargs)
        out.append(res)
        return res

    return recorded


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="length of the sequence")
    p.add_argument("--block", type=int, default=DEFAULT_BLOCK,
                   help="steps a side runs in a row before the other's turn")  # fmt: skip
    p.add_argument("--methods", nargs="+", default=[str(m) for m in METHODS],
                   choices=[str(m) for m in METHODS], help="ℓ1 methods compared")  # fmt: skip
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    out = common.out_dir(args.out)
    print(common.header("Pivots from a refused kept basis, on and off (taskstack bench pivots)", [
        f"{args.steps} recorded states of {PRESET}; per method two sessions, pivots on and off,",
        f"{args.block} steps in a row each, in turn; µs; HiGHS runs and pivoted answers per",
        "1000 steps; how the pivots ended (the rest: HiGHS ran from the refused basis).",
    ]))  # fmt: skip
    t0 = time.perf_counter()
    states = record_sequence(args.steps)
    rows = [row for m in args.methods for row in compare(states, Method(m), args.block)]
    heads = ("method", "pivots", "control med", "control p99", "solve med", "solve p99",
             "HiGHS /1000", "pivoted /1000", *kept_pivots.PIVOT_OUTCOME_NAMES[1:])  # fmt: skip
    keys = list(rows[0])
    table = [[r[k] for k in keys if k != "pivots_accepted"] for r in rows]
    print(common.format_table(heads, table))
    path = common.write_csv(out / "kept_pivots.csv", rows)
    print(f"\nwrote {path} ({time.perf_counter() - t0:.0f} s)")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
