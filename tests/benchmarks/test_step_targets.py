"""`taskstack bench step`'s target lines: each target judged on the run's own figures."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from taskstack.benchmarks.step import CONFIGS, Series
from taskstack.benchmarks.step_targets import (
    RUN_PHASE,
    TARGET_ADAPTIVE_RATIO,
    TARGET_CONTROL_MEDIAN_US,
    TARGET_CONTROL_MEDIAN_X,
    TARGET_CONTROL_P99_US,
    TARGET_CONTROL_P99_X,
    TARGET_HEADLESS_RTF,
    TARGET_HQP_MEDIAN_US,
    TARGET_HQP_MEDIAN_X,
    TARGET_RUN_MEDIAN_US,
    TARGET_SOLVE_MEDIAN_US,
    TARGET_SOLVE_MEDIAN_X,
    relative_rows,
    target_rows,
)

Figures = tuple[dict[str, dict[str, Any]], dict[str, tuple[float, int]], float]


def figures(*, slack: float) -> Figures:
    """Rows of ``bench step`` at every target ± ``slack`` (> 0: met, < 0: missed)."""
    f = 1.0 - slack  # at most: below the target by the slack
    wlp = {"control_median_us": TARGET_CONTROL_MEDIAN_US * f,
           "control_p99_us": TARGET_CONTROL_P99_US * f,
           "solve_median_us": TARGET_SOLVE_MEDIAN_US * f, "failures": 0,
           "steps_over_Ts": 0}  # fmt: skip
    adaptive = {"solve_median_us": wlp["solve_median_us"] * TARGET_ADAPTIVE_RATIO * f,
                "failures": 3, "steps_over_Ts": 0}  # fmt: skip
    hqp = {"solve_median_us": TARGET_HQP_MEDIAN_US * f, "failures": 0, "steps_over_Ts": 0}
    every = {"solver_median_us": TARGET_RUN_MEDIAN_US * f, "failures": 0, "steps_over_Ts": 0}
    by = {"wlp-l1": wlp, "wlp-l1 (HiGHS every solve)": every, "wlp-adaptive-l1": adaptive,
          "hqp-l2 (daqp)": hqp}  # fmt: skip
    return by, {RUN_PHASE: (150.0, 107)}, TARGET_HEADLESS_RTF * (1.0 + slack)


def test_every_target_is_met_just_inside_and_missed_just_outside() -> None:
    met = [r for r in target_rows(*figures(slack=0.01)) if r["met"] is not None]
    assert len(met) == 8 and all(r["met"] for r in met), met
    missed = [r for r in target_rows(*figures(slack=-0.01)) if r["met"] is not None]
    # (the last, no step over Ts, is still met)
    assert [r["met"] for r in missed] == [False] * 7 + [True], missed


def test_run_where_the_check_fails_is_shown_not_judged() -> None:
    rows = target_rows(*figures(slack=0.01))
    shown = [r for r in rows if r["met"] is None]
    assert len(shown) == 1 and "107" in shown[0]["target"] and shown[0]["measured"] == "150 µs"


def test_a_step_over_ts_or_an_hqp_failure_misses_its_target() -> None:
    by, ph, rtf = figures(slack=0.01)
    by["wlp-adaptive-l1"]["steps_over_Ts"] = 1
    by["hqp-l2 (daqp)"]["failures"] = 1
    rows = {r["target"].split(" ")[0]: r for r in target_rows(by, ph, rtf)}
    assert not rows["no"]["met"] and rows["no"]["measured"] == "1 step"
    assert not rows["hqp"]["met"]


def test_configurations_not_run_are_left_out() -> None:
    rows = target_rows({}, {}, TARGET_HEADLESS_RTF + 1.0)
    assert [r["target"].split(" ")[0] for r in rows] == ["headless", "no"]
    assert all(r["met"] for r in rows)


def test_steps_over_ts_are_counted_by_wall_time_and_listed_with_their_cpu_time() -> None:
    ts = 0.005
    ser = Series(CONFIGS[0])
    # (step wall time, its CPU time) [s]: in time; stopped from outside; computing too long
    for wall, cpu in ((0.001, 0.001), (0.0062, 0.0014), (0.0071, 0.0069)):
        rec = SimpleNamespace(control_time_s=wall, solve_wall_time_s=wall, solver_time_s=wall,
                              step_time_s=wall, solves=1, ok=True, status="optimal")  # fmt: skip
        ser.add(rec, cpu)  # type: ignore[arg-type]
    row = ser.row(ts)
    assert row["steps_over_Ts"] == 2 and row["steps_over_Ts_cpu"] == 1
    assert row["over_Ts"] == "6.2/1.4ms 7.1/6.9ms"
    by, ph, rtf = figures(slack=0.01)
    by["wlp-l1"].update(steps_over_Ts=2, steps_over_Ts_cpu=1)
    rows = target_rows(by, ph, rtf)
    judged, shown = rows[-2], rows[-1]
    assert judged["met"] is False and judged["measured"] == "2 steps"
    assert shown["met"] is None and shown["measured"] == "1 step" and "CPU" in shown["target"]


def test_the_cpu_row_is_left_out_when_no_step_is_over_ts() -> None:
    rows = target_rows(*figures(slack=0.01))
    assert not any("CPU" in r["target"] for r in rows)


def test_targets_relative_to_mink_scale_with_the_machine() -> None:
    """The multiples of mink are met just inside and missed just outside, on any machine."""
    mink_us = 63.0
    inside = 0.99  # every figure 1 % under its multiple of mink
    by = {"wlp-l1": {"control_median_us": TARGET_CONTROL_MEDIAN_X * mink_us * inside,
                     "control_p99_us": TARGET_CONTROL_P99_X * mink_us * inside,
                     "control_p99_in_turn_us": TARGET_CONTROL_P99_X * mink_us * inside,
                     "solve_median_us": TARGET_SOLVE_MEDIAN_X * mink_us * inside},
          "hqp-l2 (daqp)": {"solve_median_us": TARGET_HQP_MEDIAN_X * mink_us * inside}}  # fmt: skip
    for speed in (1.0, 1.6):  # mink and every figure as measured, then 1.6× slower
        scaled = {k: {q: v * speed for q, v in r.items()} for k, r in by.items()}
        rows = relative_rows(scaled, mink_us * speed)
        assert len(rows) == 5 and all(r["met"] for r in rows), rows
        # the same figures against a mink 2 % faster than that: every ratio over its bound
        rows = relative_rows(scaled, mink_us * speed * 0.98)
        assert not any(r["met"] for r in rows), rows
    assert relative_rows({}, mink_us) == []
