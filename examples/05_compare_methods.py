"""Example 5: every method on one stack — violations per level, sparsity, solve time, a plot.

A random stack (seeded) over 30 variables in [−1, 1]: hard rows |h·x| ≤ 0.5, then four levels of
three equality rows each. L3 asks row 1 of L1 for a value 1 higher (it keeps a violation of 1);
L4 asks one fresh direction v·x for 0, 0 and 3: its ℓ1 optimum is the median (violation 3), a
least-squares level takes the mean (ℓ1 violation 4). Methods: ``slp`` (one LP per level, the
reference), ``wlp`` (one weighted LP, fixed γ), ``wlp-adaptive`` (one LP, verified per level),
``dt`` (the duality-trick LP), ``hqp`` (lexicographic least squares); ``l1`` regularisation
(‖x‖₁ last: sparse x) or ``l2`` (½‖x‖² last: dense, unique). Time: median of 20 calls of a
kept Solver (hot start) [ms]; timings vary between runs, compare them side by side.

Run: ``.venv/bin/python examples/05_compare_methods.py [--out compare_methods.png]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt
import numpy as np
from taskstack import HierarchicalProblem, Level, Rows, Solver, SolveResult

CONFIGS = [("slp", "l1"), ("wlp", "l1"), ("wlp-adaptive", "l1"), ("wlp-adaptive", "l2"),
           ("dt", "l1"), ("hqp", "l2")]  # fmt: skip
NONZERO = 1e-9  # |x_i| above this counts as used
CALLS = 20


def stack(seed: int = 0, n: int = 30) -> HierarchicalProblem:
    """The stack described above."""
    rng = np.random.default_rng(seed)
    A = [rng.standard_normal((3, n)) for _ in range(4)]
    b = [rng.uniform(-2.0, 2.0, 3) for _ in range(4)]
    A[2][0], b[2][0] = A[0][0], b[0][0] + 1.0  # L3 row 1 contradicts L1 row 1 by 1
    A[3][:], b[3] = rng.standard_normal(n), np.array([0.0, 0.0, 3.0])  # v·x = 0, 0, 3
    levels = [Level(f"L{k + 1}", Rows(a, t, t)) for k, (a, t) in enumerate(zip(A, b, strict=True))]
    hard = Rows(rng.standard_normal((4, n)), np.full(4, -0.5), np.full(4, 0.5))
    return HierarchicalProblem.build(n, levels, hard=hard, x_lb=-np.ones(n), x_ub=np.ones(n))


def timed(solver: Solver, problem: HierarchicalProblem) -> tuple[SolveResult, float]:
    """The first result and the median time of ``CALLS`` more calls [ms]."""
    result, times = solver.solve(problem), []
    for _ in range(CALLS):
        t0 = time.perf_counter()
        solver.solve(problem)
        times.append(time.perf_counter() - t0)
    return result, 1e3 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("compare_methods.png"), help="PNG")
    out = parser.parse_args().out
    problem = stack()
    names = problem.level_names
    rows = {}
    for method, reg in CONFIGS:
        result, ms = timed(Solver(method, regularization=reg), problem)
        if not result.ok:
            raise SystemExit(f"{method}-{reg}: {result.status} {result.message}")
        nonzero = int(np.count_nonzero(np.abs(result.x) > NONZERO))
        rows[f"{method}-{reg}"] = (np.array(result.violations[: len(names)]), nonzero, ms)

    reference = rows["slp-l1"][0]
    print(f"{problem.n} variables, {len(names)} levels; ℓ1 violation per level (the rows' units)")
    print(f"{'method':<17}" + "".join(f"{n:>8}" for n in names)
          + f"{'= slp':>7}{'nonzero x':>11}{'time [ms]':>11}")  # fmt: skip
    for label, (viol, nonzero, ms) in rows.items():
        same = "yes" if np.allclose(viol, reference, atol=1e-6) else "no"
        print(f"{label:<17}" + "".join(f"{v:8.4f}" for v in viol)
              + f"{same:>7}{nonzero:>11d}{ms:>11.3f}")  # fmt: skip

    fig, (ax_v, ax_t) = plt.subplots(1, 2, figsize=(11, 4), width_ratios=[2, 1])
    width = 0.8 / len(rows)
    for i, (label, (viol, _, ms)) in enumerate(rows.items()):
        ax_v.bar(np.arange(len(names)) + i * width, viol, width, label=label)
        ax_t.bar(i, ms, color=f"C{i}")
    ax_v.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names)
    ax_v.set_ylabel("ℓ1 violation")
    ax_v.legend(fontsize=8)
    ax_t.set_xticks(range(len(rows)), list(rows), rotation=45, ha="right", fontsize=8)
    ax_t.set_ylabel(f"median of {CALLS} hot calls [ms]")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    print(f"plot: {out}")


if __name__ == "__main__":
    main()
