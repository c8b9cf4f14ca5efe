"""The strict mink adapter's row building alone: its compiled rows against mink's path.

``taskstack bench mink-rows``: on each ``bench mink`` scene, one closed loop of
``mink.solve_ik`` recorded, then three calls timed on it in turns (blocks of ``BLOCK``
consecutive steps each, in one process): **compiled** = ``StrictIK``'s limit check and
``_fill`` with :class:`taskstack.integrations._mink_rows.FastRows` (the default from the second
call on); **mink path** = the same with every row from mink's ``compute_error``,
``compute_jacobian`` and ``compute_qp_inequalities`` (the code before the compiled rows);
**mink.solve_ik** = the whole weighted call, for scale. Neither strict call solves anything.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from typing import Any

from taskstack.benchmarks import common

SCENES = ("free", "clearance", "tracking")
STEPS = 1000
WARMUP = 5
BLOCK = 50


def time_rows(scene: str, steps: int = STEPS) -> dict[str, Any]:
    """Median µs per call of the three calls (module docstring) on ``scene``."""
    import mink
    from taskstack.benchmarks.mink_baseline import TS, make_scene
    from taskstack.benchmarks.mink_levels import split_tasks, strict_stack
    from taskstack.benchmarks.mink_tracking import make_tracking_scene

    clearance = scene == "clearance"
    sc = make_tracking_scene() if scene == "tracking" else make_scene(collision=clearance)
    cfg, tasks = sc.configuration, split_tasks(sc)
    qs = []
    for k in range(steps + WARMUP):
        sc.set_targets(k * TS)
        qs.append(cfg.q.copy())
        cfg.integrate_inplace(mink.solve_ik(cfg, tasks, TS, solver="daqp", limits=sc.limits), TS)
    compiled, reference = strict_stack(sc), strict_stack(sc)
    reference._fast = (cfg.data, None)  # mink's path on every call

    def rows(stack: Any) -> Callable[[], Any]:
        def call() -> Any:
            stack._check_limits(cfg, False)
            return stack._fill(cfg, TS)

        return call

    calls = {
        "compiled": rows(compiled),
        "mink path": rows(reference),
        "mink.solve_ik": lambda: mink.solve_ik(cfg, tasks, TS, solver="daqp", limits=sc.limits),
    }
    times: dict[str, list[float]] = {m: [] for m in calls}
    for b0 in range(0, len(qs), BLOCK):
        for m, call in calls.items():
            for k in range(b0, min(b0 + BLOCK, len(qs))):
                sc.set_targets(k * TS)
                cfg.update(qs[k])
                t0 = time.perf_counter()
                call()
                if k >= WARMUP:
                    times[m].append((time.perf_counter() - t0) * 1e6)
    med = {m: common.median(t) for m, t in times.items()}
    return {
        "scene": scene,
        "compiled_us": med["compiled"],
        "mink_path_us": med["mink path"],
        "mink_solve_ik_us": med["mink.solve_ik"],
        "compiled_vs_mink_path": med["compiled"] / med["mink path"],
    }


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=int, default=STEPS, help=f"timed steps per scene ({STEPS})")
    common.add_common_arguments(p)


def run(args: argparse.Namespace) -> int:
    if args.steps < 1:
        print("mink-rows: --steps must be ≥ 1")
        return 2
    rows = [time_rows(s, args.steps) for s in SCENES]
    cols = ["scene", "compiled_us", "mink_path_us", "mink_solve_ik_us", "compiled_vs_mink_path"]
    print(__doc__.splitlines()[0])
    print(common.format_table(["scene", "compiled µs", "mink path µs", "mink.solve_ik µs",
                               "compiled / mink path"],
                              [[r[c] for c in cols] for r in rows]))  # fmt: skip
    common.write_csv(common.out_dir(args.out) / "mink_rows.csv", rows)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="taskstack bench mink-rows", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
