"""The control step's targets of ``taskstack bench step``, judged on a run's own figures.

Printed and written as CSV on every run, never asserted (timings depend on the machine). The
time targets are multiples of ``mink.solve_ik``'s median call in the same run
(:func:`relative_rows`), which takes the machine's Python speed out: a strict step cheaper
than mink's weighted one. The absolute µs targets they replaced are judged beside them
(:func:`target_rows`, with the targets that are not times).
"""

from __future__ import annotations

from typing import Any

from taskstack.benchmarks import common

# Multiples of mink.solve_ik's median call in the same run, at most
TARGET_CONTROL_MEDIAN_X = 0.75  # wlp-ℓ1 control step (read q → command) median
TARGET_CONTROL_P99_X = 2.0  # ... its p99
TARGET_SOLVE_MEDIAN_X = 0.35  # wlp-ℓ1 Solver.solve median
TARGET_HQP_MEDIAN_X = 0.35  # hqp (daqp) Solver.solve median
# The absolute targets, judged beside them [µs, at most]
TARGET_CONTROL_MEDIAN_US = 300.0  # wlp-ℓ1 control step
TARGET_CONTROL_P99_US = 1000.0
TARGET_SOLVE_MEDIAN_US = 150.0  # wlp-ℓ1 Solver.solve
TARGET_RUN_MEDIAN_US = 60.0  # HiGHS run() of a step (wlp-ℓ1, HiGHS every solve)
TARGET_HQP_MEDIAN_US = 100.0  # hqp (daqp) Solver.solve (and 0 failures)
TARGET_HEADLESS_RTF = 25.0  # headless 5 s run, real-time factor, at least
TARGET_ADAPTIVE_RATIO = 1.2  # wlp-adaptive / wlp per call, at most
RUN_PHASE = "HighsLP.solve, HiGHS ran (check failed)"  # the phase timer's label


def _verdict(met: bool | None) -> str:
    return "—" if met is None else "yes" if met else "NO"


def print_targets(rows: list[dict[str, Any]]) -> None:
    print(common.format_table(["target", "measured", "met"],
                              [[t["target"], t["measured"], _verdict(t["met"])]
                               for t in rows]))  # fmt: skip


def relative_rows(by: dict[str, dict[str, Any]], mink_us: float) -> list[dict[str, Any]]:
    """The time targets of the control step, multiples of ``mink.solve_ik``'s median call in
    this run (``mink_us`` [µs]), against this run's figures divided by it."""
    wlp, hqp = "wlp-l1", "hqp-l2 (daqp)"
    figures = [(wlp, "control_median_us", "wlp-ℓ1 control step median", TARGET_CONTROL_MEDIAN_X),
               (wlp, "control_p99_us", "wlp-ℓ1 control step p99", TARGET_CONTROL_P99_X),
               (wlp, "control_p99_in_turn_us", "... p99 of the steps after each turn's first",
                TARGET_CONTROL_P99_X),
               (wlp, "solve_median_us", "wlp-ℓ1 Solver.solve median", TARGET_SOLVE_MEDIAN_X),
               (hqp, "solve_median_us", "hqp (daqp) Solver.solve median",
                TARGET_HQP_MEDIAN_X)]  # fmt: skip
    rows: list[dict[str, Any]] = []
    for config, key, name, bound in figures:
        r = by.get(config)
        if r is None:
            continue
        ratio = r[key] / mink_us
        target = f"{name} ≤ {bound:g}× mink.solve_ik"
        measured = f"{ratio:.2f}× ({r[key]:.0f} µs)"
        rows.append({"target": target, "measured": measured, "met": ratio <= bound})
    return rows


def target_rows(
    by: dict[str, dict[str, Any]], ph: dict[str, tuple[float, int]], rtf: float
) -> list[dict[str, Any]]:
    """Each target of the control step against this run's figures (a row per target, ``met``
    None for a figure shown beside one; a configuration missing from ``by`` is left out)."""
    rows: list[dict[str, Any]] = []

    def add(target: str, measured: float, met: bool | None, unit: str = " µs") -> None:
        digits = 2 if unit == "×" else 0
        rows.append({"target": target, "measured": f"{measured:.{digits}f}{unit}", "met": met})

    wlp, ad, hqp = by.get("wlp-l1"), by.get("wlp-adaptive-l1"), by.get("hqp-l2 (daqp)")
    if wlp:
        c_med, c_p99 = wlp["control_median_us"], wlp["control_p99_us"]
        s_med = wlp["solve_median_us"]
        add(f"wlp-ℓ1 control step median ≤ {TARGET_CONTROL_MEDIAN_US:g} µs", c_med,
            c_med <= TARGET_CONTROL_MEDIAN_US)  # fmt: skip
        add(f"wlp-ℓ1 control step p99 ≤ {TARGET_CONTROL_P99_US:g} µs", c_p99,
            c_p99 <= TARGET_CONTROL_P99_US)  # fmt: skip
        add(f"wlp-ℓ1 Solver.solve median ≤ {TARGET_SOLVE_MEDIAN_US:g} µs", s_med,
            s_med <= TARGET_SOLVE_MEDIAN_US)  # fmt: skip
    # run() as the target was set, with HiGHS run every step: its time inside run() per step
    # (the kept-basis check, when on, answers most steps without a run; where it cannot, the
    # LP moved and HiGHS pivots: that median is shown beside it, not judged).
    every = by.get("wlp-l1 (HiGHS every solve)")
    if every:
        run_us = every["solver_median_us"]
        add(f"HiGHS run() median ≤ {TARGET_RUN_MEDIAN_US:g} µs (wlp-ℓ1, HiGHS every solve)",
            run_us, run_us <= TARGET_RUN_MEDIAN_US)  # fmt: skip
    if RUN_PHASE in ph:
        run_us, n = ph[RUN_PHASE]
        add(f"(HiGHS run() + solution on the {n} of the phase run's steps the kept-basis check "
            "did not answer)", run_us, None)  # fmt: skip
    add(f"headless 5 s run ≥ {TARGET_HEADLESS_RTF:g}× real time", rtf, rtf >= TARGET_HEADLESS_RTF,
        "×")  # fmt: skip
    if wlp and ad:
        ratio = ad["solve_median_us"] / wlp["solve_median_us"]
        add(f"wlp-adaptive / wlp per call ≤ {TARGET_ADAPTIVE_RATIO:g}×", ratio,
            ratio <= TARGET_ADAPTIVE_RATIO, "×")  # fmt: skip
    if hqp:
        h_med = hqp["solve_median_us"]
        add(f"hqp (daqp) Solver.solve median ≤ {TARGET_HQP_MEDIAN_US:g} µs, 0 failures "
            f"({hqp['failures']})", h_med,
            h_med <= TARGET_HQP_MEDIAN_US and hqp["failures"] == 0)  # fmt: skip
    over = sum(int(r["steps_over_Ts"]) for r in by.values())
    add(f"no step over Ts, every configuration ({len(by)})", over, over == 0, _steps(over))
    if over:  # shown beside it: how many of them the process itself spent over Ts computing
        cpu = sum(int(r.get("steps_over_Ts_cpu", 0)) for r in by.values())
        add("(of them, steps whose own CPU time exceeded Ts)", cpu, None, _steps(cpu))
    return rows


def _steps(n: int) -> str:
    return " step" if n == 1 else " steps"
