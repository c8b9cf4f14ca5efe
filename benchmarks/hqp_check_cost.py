"""What hqp's level check costs in the control loop (``bench hqp-check-cost``).

The dual-arm preset's recorded states (:func:`taskstack.benchmarks.step.record_sequence`),
each step's problem solved by two kept hqp solvers (ℓ2, DAQP) in one process: one as shipped,
one with the level check bypassed for the duration of its turns
(:func:`taskstack.hlp.methods.hqp_check.check_or_repair` and ``kkt_holds``; the gradient test
inside the kernel that measures the answer stays), in alternating blocks of ``--block`` steps
so both see the same machine load. Prints the median, p90 and max of ``Solver.solve`` and the
ratio of the medians; the checked answers' verification counts.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np
from taskstack.benchmarks import common
from taskstack.benchmarks import step as step_bench
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods import hqp, hqp_check
from taskstack.hlp.methods.common import Outcome
from taskstack.hlp.settings import SolverSettings
from taskstack.hlp.solver import Solver
from taskstack.presets import load_preset
from taskstack.server.sim.session import Session


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=1000, help="recorded control steps")
    p.add_argument("--block", type=int, default=25, help="steps per turn")
    common.add_common_arguments(p)


def _unchecked(el: ElasticLP, out: Outcome, **options: object) -> Outcome:
    return out


def _holds(*args: object, **options: object) -> bool:
    return True


def run(args: argparse.Namespace) -> int:
    states = step_bench.record_sequence(args.steps)
    session = Session(load_preset(step_bench.PRESET), capacity=1)
    stack = session.compiled
    solvers = {name: Solver(settings=SolverSettings("hqp", "l2")) for name in ("checked", "off")}
    times: dict[str, list[float]] = {name: [] for name in solvers}
    verdicts: Counter[str] = Counter()
    shipped, holds = hqp.check_or_repair, hqp_check.kkt_holds
    try:
        for k0 in range(0, len(states), max(1, args.block)):
            for name, solver in solvers.items():
                hqp.check_or_repair = shipped if name == "checked" else _unchecked
                hqp_check.kkt_holds = holds if name == "checked" else _holds
                for q, qdot, s, t in states[k0 : k0 + args.block]:
                    session.set_state(q, qdot, s, t)
                    problem = stack.fill(session.stack_state())
                    t0 = time.perf_counter()
                    r = solver.solve(problem)
                    times[name].append(time.perf_counter() - t0)
                    if name == "checked":
                        verdicts[r.verification.value if r.verification else r.status.value] += 1
    finally:
        hqp.check_or_repair, hqp_check.kkt_holds = shipped, holds
    rows = []
    for name, ts in times.items():
        us = 1e6 * np.asarray(ts)
        stats = (np.median(us), np.percentile(us, 90), us.max())
        rows.append([name, len(ts), *(round(float(v), 1) for v in stats)])
    common.emit(common.format_table(("check", "steps", "median_us", "p90_us", "max_us"), rows))
    ratio = float(np.median(times["checked"]) / np.median(times["off"]))
    common.emit(f"\nmedian ratio checked/off: {ratio:.2f}; checked answers: {dict(verdicts)}")
    return 0
