"""``taskstack bench solve-cost``: the ``/api/solve`` cost model against measured solve times.

Dense random documents of growing size (the simplex's worst case) are solved by each method the
way a worker solves a request (:func:`taskstack.server.api.solve_pool.solve_job`, the body parsed
and priced first); the table gives the estimate of
:func:`taskstack.server.api.solve_cost.estimate_seconds`, the measured wall time and their
ratio. A ratio above 1 is a safe estimate; the model refuses a request only past
``REFUSE_FACTOR`` × its limit, so a ratio down to 1 / ``REFUSE_FACTOR`` never refuses a request
that would have finished.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.server.api.solve_cost import REFUSE_FACTOR, RefusedRequest, estimate_seconds, prepare
from taskstack.server.api.solve_pool import SolveJob, solve_job

SIZES = [(50, 10, 3), (200, 50, 3), (500, 100, 3), (2000, 1, 1), (2000, 100, 2), (1000, 300, 2)]
CONFIGS = [
    (Method.WLP_ADAPTIVE, Regularization.L1),
    (Method.WLP_ADAPTIVE, Regularization.L2),
    (Method.SLP, Regularization.L1),
    (Method.HQP, Regularization.NONE),
    (Method.HQP, Regularization.L2),
]
TIME_LIMIT = 30.0  # [s] per document: the measurement, not the API's limit
SLOW_S = 0.5  # [s] solves shorter than this are never refused by a 10 s limit


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="benchmarks/out/solve_cost", help="output directory")
    p.add_argument("--seed", type=int, default=0)


def document(n: int, rows: int, levels: int, rng: np.random.Generator) -> bytes:
    """A dense random document: ``levels`` levels of ``rows`` two-sided rows over ``n``."""
    lv = []
    for _ in range(levels):
        a = np.round(rng.normal(size=(rows, n)), 4)
        b = np.round(rng.normal(size=rows), 4)
        lv.append({"A": a.tolist(), "lb": (b - 0.1).tolist(), "ub": (b + 0.1).tolist()})
    return json.dumps({"n": n, "bounds": {"lb": [-1] * n, "ub": [1] * n}, "levels": lv}).encode()


def run(args: argparse.Namespace) -> int:
    rng = np.random.default_rng(args.seed)
    rows_out = []
    print("taskstack bench solve-cost: estimate vs measured (one worker solve, wall time)")
    print("| n | rows | levels | method | reg | estimate [s] | measured [s] | ratio | status |")
    print("|---:|---:|---:|---|---|---:|---:|---:|---|")
    for n, rows, levels in SIZES:
        body = document(n, rows, levels, rng)
        for method, reg in CONFIGS:
            settings = SolverSettings(method, reg)
            try:
                docs, _ = prepare(body, settings, 1e9)
            except RefusedRequest as err:  # pragma: no cover - the sizes stay within limits
                print(f"| {n} | {rows * levels} | {levels} | {method.value} | {reg.value} | "
                      f"refused: {err} |")  # fmt: skip
                continue
            est = estimate_seconds(docs, settings)
            t0 = time.perf_counter()
            res = solve_job(SolveJob(body, settings, False, TIME_LIMIT), t0 + TIME_LIMIT)
            took = time.perf_counter() - t0
            status = res["status"] if isinstance(res, dict) else res[0]["status"]
            row = dict(n=n, rows=rows * levels, levels=levels, method=method.value,
                       regularization=reg.value, estimate_s=est, measured_s=took,
                       ratio=est / took, status=status)  # fmt: skip
            rows_out.append(row)
            print(f"| {n} | {rows * levels} | {levels} | {method.value} | {reg.value} | "
                  f"{est:.3g} | {took:.3g} | {est / took:.2f} | {status} |")  # fmt: skip
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "solve_cost.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows_out[0]))
        w.writeheader()
        w.writerows(rows_out)
    slow = [r["ratio"] for r in rows_out if r["measured_s"] >= SLOW_S]
    low = min(slow, default=float("nan"))
    verdict = "no" if low >= 1 / REFUSE_FACTOR else "some"
    print(
        f"\nlowest ratio of the solves over {SLOW_S:g} s: {low:.2f} (refused past "
        f"{REFUSE_FACTOR:g}× the limit: {verdict} request that finishes would be refused)"
    )
    print(f"wrote {out / 'solve_cost.csv'}")
    return 0
