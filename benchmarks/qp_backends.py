"""QP backends: hqp with DAQP's hierarchy against the ProxSuite cascade, and the ℓ2 step.

Three measurements, one persistent method object per backend (as a ``Solver`` keeps one):
hqp on the letter's random family (:func:`run_random_family`), hqp and the exact ℓ2 step on
the recorded dual-arm sequence of :mod:`taskstack.benchmarks.hotstart` (:func:`run_dual_arm`).
Timed is the method call alone (:class:`Series` says what it includes), each within a
``--budget``: a call that runs out is a failure (its status), not a hang. Compare the
backends within one run, not across runs. Writes ``qp_backends.csv`` and ``qp_backends.md``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from taskstack.benchmarks import common
from taskstack.benchmarks.hotstart import record_sequence
from taskstack.hlp.backends.qp import QP_BACKENDS, make_qp
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods.common import Tally
from taskstack.hlp.methods.hqp import LexLeastSquares
from taskstack.hlp.methods.l2 import l2_step
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.settings import Method, Regularization
from taskstack.hlp.solver import Solver

LEVELS = tuple(range(2, 11))
DEFAULT_PROBLEMS = 100
DEFAULT_STEPS = 1000
DEFAULT_BUDGET = 0.25  # [s] per call


@dataclass
class Series:
    """Per-call samples of one (experiment, group, backend).

    **call** [µs] = the method call alone (``LexLeastSquares.solve`` / ``l2_step``: building the
    QPs or hierarchy from the compiled elastic LP, every QP solve, the acceptance checks); the
    elastic LP's compilation, SLP and the ``Solver`` wrapper are *not* in it. **inside** [µs] =
    ``Tally.solver_time_s``: inside ``daqp.solve`` / ProxSuite ``solve`` only. A failure is
    any non-optimal status.
    """

    experiment: str
    group: str
    backend: str
    call_us: list[float] = field(default_factory=list)
    inside_us: list[float] = field(default_factory=list)
    solves: list[int] = field(default_factory=list)
    failures: dict[str, int] = field(default_factory=dict)

    def add(self, t: float, tally: Tally, status: BackendStatus) -> None:
        self.call_us.append(t * 1e6)
        self.inside_us.append(tally.solver_time_s * 1e6)
        self.solves.append(tally.solves)
        if status != BackendStatus.OPTIMAL:
            self.failures[status.value] = self.failures.get(status.value, 0) + 1

    def row(self, **extra: Any) -> dict[str, Any]:
        return {
            "experiment": self.experiment, "group": self.group, "backend": self.backend,
            "calls": len(self.call_us),
            "median_call_us": common.median(self.call_us),
            "p99_call_us": common.percentile(self.call_us, 99),
            "median_inside_us": common.median(self.inside_us),
            "mean_solves": common.mean(self.solves),
            "failures": sum(self.failures.values()),
            "failure_kinds": " ".join(f"{k}:{v}" for k, v in sorted(self.failures.items())),
            **extra,
        }  # fmt: skip


def _hqp_call(hqp: LexLeastSquares, el: ElasticLP, budget: float, s: Series) -> np.ndarray | None:
    tally = Tally()
    t0 = time.perf_counter()
    out = hqp.solve(el, tally, time_limit_s=budget)
    s.add(time.perf_counter() - t0, tally, out.status)
    return out.x


def run_random_family(problems: int, seed: int, budget: float, show: bool) -> list[dict]:
    """hqp per call on the letter's Table I family (n = 25, each of ``LEVELS``, ``problems``
    each, ℓ2 regularisation = HQP's Tikhonov step), one ``LexLeastSquares`` per backend."""
    rows = []
    for levels in common.progress(LEVELS, desc="hqp random family", enabled=show):
        series = {b: Series(Method.HQP, f"random {levels} levels", b) for b in QP_BACKENDS}
        methods = {b: LexLeastSquares(b) for b in QP_BACKENDS}
        for k in range(problems):
            el = ElasticLP(random_problem(levels, seed=seed + k), regularization=Regularization.L2)
            for b in QP_BACKENDS:
                _hqp_call(methods[b], el, budget, series[b])
        rows += [series[b].row() for b in QP_BACKENDS]
    return rows


def run_dual_arm(steps: int, seed: int, budget: float, show: bool) -> list[dict]:
    """On the recorded ``steps``-step dual-arm sequence (17 variables), per backend: hqp per
    call (the same objects across steps), and ``l2_step`` with the step's SLP optima and SLP's
    x as the seed; ``max_dx_backends`` is the largest difference of the backends' ℓ2 answers."""
    seq = record_sequence(steps, seed)
    hqp = {b: Series(Method.HQP, "dual-arm sequence", b) for b in QP_BACKENDS}
    l2 = {b: Series("l2 step", "dual-arm sequence", b) for b in QP_BACKENDS}
    methods = {b: LexLeastSquares(b) for b in QP_BACKENDS}
    qps = {b: make_qp(b) for b in QP_BACKENDS}
    slp = Solver(Method.SLP)
    dx: list[float] = []
    for prob in common.progress(seq, total=len(seq), desc="dual-arm", enabled=show):
        el = ElasticLP(prob, regularization=Regularization.L2)
        for b in QP_BACKENDS:
            _hqp_call(methods[b], el, budget, hqp[b])
        ref = slp.solve(prob)
        if not ref.ok:
            continue
        optima = el.level_values_at(ref.x)
        xs = {}
        for b in QP_BACKENDS:
            tally = Tally()
            t0 = time.perf_counter()
            out = l2_step(el, optima, qps[b], tally, time_limit_s=budget, x0=ref.x)
            l2[b].add(time.perf_counter() - t0, tally, out.status)
            xs[b] = out.x
        if all(x is not None for x in xs.values()):
            dx.append(float(np.abs(xs["daqp"] - xs["proxsuite"]).max()))
    big = sum(d > 1e-6 for d in dx)
    extra = {"max_dx_backends": max(dx, default=float("nan")), "steps_dx_over_1e-6": big}
    return [hqp[b].row() for b in QP_BACKENDS] + [l2[b].row(**extra) for b in QP_BACKENDS]


COLUMNS = (
    ("experiment", "experiment"), ("group", "group"), ("backend", "backend"),
    ("calls", "calls"), ("median µs", "median_call_us"), ("p99 µs", "p99_call_us"),
    ("inside µs", "median_inside_us"), ("solves", "mean_solves"), ("failures", "failures"),
)  # fmt: skip


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problems", type=int, default=DEFAULT_PROBLEMS,
                   help="random-family problems per level count")  # fmt: skip
    p.add_argument("--steps", type=int, default=DEFAULT_STEPS, help="dual-arm sequence steps")
    p.add_argument("--budget", type=float, default=DEFAULT_BUDGET, help="[s] budget per call")
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    out = common.out_dir(args.out)
    report = out / "qp_backends.md"
    report.write_text("", encoding="utf-8")
    common.emit(common.header("QP backends: hqp (DAQP hierarchy vs ProxSuite cascade), ℓ2 step", [
        f"random family: n=25, levels {LEVELS[0]}–{LEVELS[-1]}, {args.problems} problems each; "
        f"dual-arm: {args.steps} recorded steps; budget {args.budget:g} s per call.",
        "Here 'call' is the method call (not SolveResult.wall): LexLeastSquares.solve or "
        "l2_step, elastic-LP compilation excluded; 'inside' = time inside daqp.solve / "
        "ProxSuite solve. solves = QP (or hierarchy) solves per call.",
    ]), report)  # fmt: skip
    show = not args.no_progress
    rows = run_random_family(args.problems, args.seed, args.budget, show)
    rows += run_dual_arm(args.steps, args.seed, args.budget, show)
    cells = [[r[k] for _, k in COLUMNS] for r in rows]
    common.emit(common.format_table([h for h, _ in COLUMNS], cells), report)
    l2 = [r for r in rows if r["experiment"] == "l2 step"]
    if l2:
        common.emit(f"\nℓ2 step, dual-arm: max |x_daqp − x_proxsuite| = "
                    f"{l2[0]['max_dx_backends']:.1e} ({l2[0]['steps_dx_over_1e-6']} steps "
                    "over 1e-6)", report)  # fmt: skip
    kinds = [f"  {r['experiment']} {r['group']} {r['backend']}: {r['failure_kinds']}"
             for r in rows if r["failures"]]  # fmt: skip
    if kinds:
        common.emit("\nfailures by status:\n" + "\n".join(kinds), report)
    common.write_csv(out / "qp_backends.csv", rows)
    common.emit(f"\nwrote {out}/qp_backends.csv, qp_backends.md")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m taskstack.benchmarks.qp_backends", description=__doc__
    )
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
