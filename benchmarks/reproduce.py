"""Reproduce the letter's robot results (§V-A, §V-D) in one command.

    python -m taskstack.benchmarks.reproduce [--out DIR] [--duration S] [--only dual|didactical]

Runs, once each, headless MuJoCo sessions (:mod:`taskstack.server.sim`) of

* the dual-arm assembly with ``wlp``+ℓ1, ``wlp-adaptive``+ℓ1, ``wlp``+ℓ2, ``slp``+ℓ1 and
  ``hqp`` (without its Tikhonov damping, see ``DIDACTICAL_RUNS``) — joints actuated, step
  and solve times side by side, progress of both arms and their distance over time;
* the didactical example with its priority timeline, WLP-ℓ1 beside HQP (letter Fig. 2),

and writes ``REPORT.md`` (tables beside the letter's numbers), PNG plots and one metrics JSON
per run into ``DIR`` (default ``benchmarks/out/reproduce``). Timings are medians on whatever
machine runs this; compare methods within one report only.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import queue as queue_mod
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.presets import Preset, load_preset
from taskstack.server.sim.headless import HeadlessRun, clearance_of, run_preset
from taskstack.server.sim.metrics import Metrics
from taskstack.server.sim.plots import (
    plot_distance,
    plot_joint_velocities,
    plot_progress,
    plot_side_by_side,
    plot_step_times,
)
from taskstack.server.sim.telemetry import StepRecord

DEFAULT_OUT = Path("benchmarks/out/reproduce")
DEFAULT_BUDGET = 60.0  # [s] wall time per run before it is cut short
HANG_GRACE = 30.0  # [s] after the budget, a child still inside one solve is ended

DUAL_RUNS: tuple[tuple[str, Method, Regularization], ...] = (
    ("WLP-ℓ1", Method.WLP, Regularization.L1),
    ("WLP-adaptive-ℓ1", Method.WLP_ADAPTIVE, Regularization.L1),
    ("WLP-ℓ2", Method.WLP, Regularization.L2),
    ("SLP-ℓ1", Method.SLP, Regularization.L1),
    ("HQP", Method.HQP, Regularization.NONE),
)
DIDACTICAL_RUNS: tuple[tuple[str, Method, Regularization], ...] = (
    ("WLP-ℓ1", Method.WLP, Regularization.L1),
    ("HQP", Method.HQP, Regularization.NONE),
)
# HQP runs without its Tikhonov damping: with regularization l1/l2 (both mean damping for
# HQP) the core's ProxSuite cascade hits MAX_ITER at the last dual-arm level on every step.

# Letter Table III (joints actuated) and Fig. 4 (time per step), §V-D.
LETTER_JOINTS = {"WLP-ℓ1": "9.83", "WLP-ℓ2": "11.63", "HQP": "13.93"}
LETTER_TIME = {
    "WLP-ℓ1": "55 µs (MOSEK simplex only, hot-started)",
    "WLP-ℓ2": "350 µs (qpOASES via CasADi)",
    "HQP": "35 µs (LexLS); cascaded QP ~1.5 ms",
    "SLP-ℓ1": "≥ 4× the weighted method",
}
TIMING_NOTE = (
    "**Times** (per control step, median / p99, µs): *step* = the whole control step (read q̇, "
    "q from MuJoCo, kinematics, rows, solve, command, telemetry, and the physics: 5 × mj_step); "
    "*control* = read q → command written (no physics); *solve wall* = the whole "
    "`Solver.solve` call (elastic-model build, every LP/QP solve incl. adaptive test solves, "
    "extraction); *solver* = time inside HiGHS `run` / ProxSuite `solve` only — the closest to "
    "the letter's Fig. 4 numbers (MOSEK simplex time)."
)


@dataclass(frozen=True)
class Entry:
    """One run of the report."""

    label: str
    method: str
    regularization: str
    run: HeadlessRun

    @property
    def m(self) -> Metrics:
        return self.run.metrics

    @property
    def records(self) -> tuple[StepRecord, ...]:
        return self.run.records


def _fmt(v: float | None, spec: str = ".3f") -> str:
    if v is None or not np.isfinite(v):
        return "–"
    return format(v, spec)


def _pct(p) -> str:
    return f"{_fmt(p.median, '.0f')} / {_fmt(p.p99, '.0f')}"


def _child(preset: Preset, method: str, reg: str, label: str, duration: float | None,
           budget: float, counter, queue) -> None:  # fmt: skip
    """Child process: one run, result through ``queue``; ``counter`` = steps started."""

    def tick(_session, k: int) -> None:
        counter.value = k

    run = run_preset(preset, duration=duration, solver=SolverSettings(method, reg), label=label,
                     max_wall_s=budget, on_step=tick)  # fmt: skip
    queue.put(run)


def _run_one(
    preset: Preset, label: str, method: str, reg: str, duration: float | None, budget: float
) -> tuple[HeadlessRun | None, str]:
    """One run in a forked child (a hung solve cannot stall the report); ``(run, note)``.

    The child stops itself between steps after ``budget`` [s]; a single solve that hangs is
    ended by the parent ``HANG_GRACE`` s later (the run is then missing).
    """
    ctx = mp.get_context("fork")
    counter, queue = ctx.Value("i", -1), ctx.Queue()
    proc = ctx.Process(target=_child, args=(preset, method, reg, label, duration, budget,
                                            counter, queue), daemon=True)  # fmt: skip
    proc.start()
    try:
        run = queue.get(timeout=budget + HANG_GRACE)
    except queue_mod.Empty:
        proc.terminate()
        proc.join(5)
        limit = budget + HANG_GRACE
        return None, (f"no result: step {counter.value} did not return within {limit:.0f} s "
                      "of the run's start (one solve hung)")  # fmt: skip
    proc.join(10)
    note = ""
    if run.metrics.truncated:
        note = (f"stopped after {run.metrics.steps} of {run.metrics.steps_planned} steps "
                f"(wall budget {budget:.0f} s)")  # fmt: skip
    return run, note


def _run_all(
    preset: Preset, runs: Sequence[tuple[str, str, str]], duration: float | None, budget: float
) -> tuple[list[Entry], list[str]]:
    out, notes = [], []
    for label, method, reg in runs:
        t0 = time.perf_counter()
        run, note = _run_one(preset, label, method, reg, duration, budget)
        msg = f"{preset.name} {label}: {time.perf_counter() - t0:.1f} s" + (
            f" ({note})" if note else ""
        )
        print(f"  {msg}", file=sys.stderr, flush=True)
        if note:
            notes.append(f"- {label}: {note}.")
        if run is not None:
            out.append(Entry(label, method, reg, run))
    return out, notes


def _write_json(out: Path, prefix: str, entries: Sequence[Entry]) -> None:
    for e in entries:
        name = f"{prefix}_{e.method}_{e.regularization}.json"
        (out / name).write_text(json.dumps(e.m.to_json(), indent=2) + "\n", encoding="utf-8")


def dual_arm_section(out: Path, duration: float | None, budget: float) -> list[str]:
    """Run the dual-arm configurations; plots into ``out``; the report's markdown lines."""
    preset = load_preset("dual_arm_assembly")
    entries, notes = _run_all(preset, DUAL_RUNS, duration, budget)
    _write_json(out, "dual_arm", entries)
    clearance = clearance_of(preset.stack)
    runs = {e.label: e.records for e in entries}
    plot_progress(runs, out / "dual_arm_progress.png", "progress of both arms (s_left, s_right)")
    plot_distance(runs, out / "dual_arm_distance.png", clearance,
                  "tool-tip distance (the collision pair)")  # fmt: skip
    plot_step_times(
        {e.label: e.records for e in entries if e.method in (Method.WLP, Method.SLP) and
         e.regularization == Regularization.L1}, out / "dual_arm_step_times.png",
        "control step and solver time per step: WLP-ℓ1 vs SLP-ℓ1",
    )  # fmt: skip
    for e in entries:
        plot_joint_velocities(e.records, e.run.joint_names,
                              out / f"dual_arm_qdot_{e.method}_{e.regularization}.png",
                              f"dual arm, {e.label}: joint velocity commands")  # fmt: skip

    lines = ["## Dual-arm assembly (letter §V-D, Tables II–III, Fig. 4)", ""]
    lines += [
        f"Preset `dual_arm_assembly`, {entries[0].m.steps} steps of Ts = {entries[0].m.ts} s "
        f"({entries[0].m.duration_s:g} s), one run per method. The collision pair of the preset "
        f"is the two mechanical flanges (see the preset header); clearance {clearance} m.",
        "",
        "| run | joints actuated | letter | failures | s_left final | s_right peak → final "
        "| min flange distance [m] | hard viol. max | joint-limit viol. [rad] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        m = e.m
        s_r = [r.progress.get("s_right", np.nan) for r in e.records]
        lines.append(
            f"| {e.label} | {m.joints_actuated_mean:.2f} | {LETTER_JOINTS.get(e.label, '–')} "
            f"| {m.failures} | {_fmt(m.progress_final.get('s_left'))} "
            f"| {_fmt(float(np.nanmax(s_r)))} → {_fmt(m.progress_final.get('s_right'))} "
            f"| {_fmt(m.min_distance, '.4f')} "
            f"| {_fmt(m.hard_violation_max, '.1e')} | {_fmt(m.joint_limit_violation_max, '.1e')} |"
        )
    lines += ["", "Letter: the left arm reaches its goal at about 4 s; the right arm gets to "
              "s ≈ 0.6, backs off to s ≈ 0.33 and waits at 0.3 m. Joints actuated = arm joints "
              "(turntable excluded) with |q̇| ≥ 1e-3 rad/s, mean over steps (10 is the optimum "
              "while both arms track their paths).", ""]  # fmt: skip
    lines += [TIMING_NOTE, ""]
    lines += [
        "| run | step | control | solve wall | solver | LP/QP solves per step | letter "
        "| real-time factor |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        m = e.m
        lines.append(
            f"| {e.label} | {_pct(m.step_time_us)} | {_pct(m.control_time_us)} "
            f"| {_pct(m.solve_wall_time_us)} | {_pct(m.solve_time_us)} | {m.solves_mean:.2f} "
            f"| {LETTER_TIME.get(e.label, '–')} | {m.real_time_factor:.2f} |"
        )
    by = {e.label: e for e in entries}
    lines += ["", *_targets(by), ""]
    lines += _failures(entries)
    if notes:
        lines += ["**Runs cut short or missing:**", "", *notes, ""]
    images = ["dual_arm_progress.png", "dual_arm_distance.png",
              "dual_arm_step_times.png"] + [f"dual_arm_qdot_{e.method}_{e.regularization}.png"
                                            for e in entries]  # fmt: skip
    lines += [f"![{name[:-4]}]({name})" for name in images if (out / name).exists()]
    lines.append("")
    return lines


def _targets(by: dict[str, Entry]) -> list[str]:
    out = ["**Targets:**", ""]
    w = by.get("WLP-ℓ1")
    s = by.get("SLP-ℓ1")
    if w is not None:
        ja = w.m.joints_actuated_mean
        out.append(
            f"- WLP-ℓ1 joints actuated ≤ 10.5: {ja:.2f} — {'met' if ja <= 10.5 else 'NOT met'}"
        )
        wall = w.m.wall_time_s
        out.append(
            f"- headless dual-arm {w.m.duration_s:g} s simulated in well under 1 s of wall time: "
            f"{wall:.2f} s wall, real-time factor {w.m.real_time_factor:.2f} — "
            f"{'met' if wall < 1.0 else 'NOT met'}"
        )
    if w is not None and s is not None:
        pairs = (("control step", "control_time_us"), ("solve wall", "solve_wall_time_us"),
                 ("solver only", "solve_time_us"))  # fmt: skip
        for name, attr in pairs:
            a, b = getattr(w.m, attr).median, getattr(s.m, attr).median
            ratio = b / a if a > 0 else float("nan")
            verdict = "met" if ratio >= 5 else "NOT met"
            out.append(f"- `wlp` {name} ≥ 5× faster than `slp` (same run): SLP/WLP = "
                       f"{ratio:.2f} — {verdict}")  # fmt: skip
    return out


def _failures(entries: Sequence[Entry]) -> list[str]:
    bad = [e for e in entries if e.m.failures]
    if not bad:
        return ["No solve failed in any run.", ""]
    out = ["**Solve failures** (the session applied its safe stop: previous command brought "
           "toward zero by the rate bound, progress frozen):", ""]  # fmt: skip
    for e in bad:
        first = next((ev for ev in e.run.events if ev.kind == "solve_failed"), None)
        msg = "" if first is None else f" first at t = {first.t:.3f} s: `{first.message[:160]}`"
        out.append(f"- {e.label}: {e.m.failures} steps {e.m.failure_statuses};{msg}")
    return [*out, ""]


# ----------------------------------------------------------------------- didactical
def _segment_rows(e: Entry) -> list[str]:
    recs = e.records
    segs = sorted({r.segment for r in recs})
    rows = []
    for seg in segs:
        idx = [k for k, r in enumerate(recs) if r.segment == seg]
        tail = [recs[k] for k in idx[len(idx) // 2 :] if recs[k].ok]  # second half: settled
        if not tail:
            rows.append(f"| {e.label} | {seg} | – | – | – | – |")
            continue
        names = tail[0].level_names
        top = np.array([r.violations[0] for r in tail])
        v = np.array([r.frame_velocity_meas.get("flange", (np.nan,) * 3)[:2] for r in tail])
        second = np.array([r.violations[1] for r in tail]) if len(names) > 2 else None
        rows.append(
            f"| {e.label} | {seg} ({recs[idx[0]].t:.0f}–{recs[idx[-1]].t + e.m.ts:.1f} s) "
            f"| {names[0]}: {top.mean():.2e} / {top.max():.2e} "
            f"| {'–' if second is None else f'{names[1]}: {second.mean():.2e}'} "
            f"| ({v[:, 0].mean():+.3f}, {v[:, 1].mean():+.3f}) "
            f"| {sum(1 for k in idx if not recs[k].ok)} |"
        )
    return rows


def didactical_section(out: Path, duration: float | None, budget: float) -> list[str]:
    """Run the didactical timeline with WLP-ℓ1 and HQP; the report's markdown lines."""
    preset = load_preset("didactical")
    entries, notes = _run_all(preset, DIDACTICAL_RUNS, duration, budget)
    _write_json(out, "didactical", entries)
    runs = {e.label: e.records for e in entries}
    plot_side_by_side(runs, entries[0].run.joint_names, "flange", out / "didactical_fig2.png")
    lines = ["## Didactical example (letter §V-A, Fig. 2)", ""]
    lines += [
        "Preset `didactical`: one iiwa, flange linear velocity (vx, vy) in the base frame; "
        "|q̇| ≤ 50 °/s and |q̈| ≤ 60 °/s² hard; timeline 0–1 s S1 ≻ S2 ≻ S3, 1–2 s S2 ≻ S1 ≻ S3, "
        "2–3 s {S1, S2} tie ≻ S3, 3–5.5 s vy = 0 ≻ vx = 1. Statistics over the second half of "
        "each segment (after the rate-limited transient); violations in m/s (ℓ1 over the "
        "level's rows, mean / max); flange velocity measured from MuJoCo's q̇.",
        "",
        "| run | segment | top level violation | next level violation | mean flange (vx, vy) "
        "[m/s] | failed steps |",
        "|---|---|---|---|---|---|",
    ]
    for e in entries:
        lines += _segment_rows(e)
    lines += ["", "| run | joints actuated | max \\|q̇\\| [rad/s] | max \\|Δq̇\\|/Ts [rad/s²] "
              "| step (median/p99 µs) | solver (median/p99 µs) | failures |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for e in entries:
        m = e.m
        lines.append(
            f"| {e.label} | {m.joints_actuated_mean:.2f} | {m.velocity_command_max:.3f} "
            f"| {m.acceleration_command_max:.3f} | {_pct(m.step_time_us)} "
            f"| {_pct(m.solve_time_us)} | {m.failures} |"
        )
    lines += [
        "",
        "Letter's behaviours to read off the table and the figure: the higher set is met after "
        "each switch (top-level violation ≈ 0 in segments 0, 1, 3; in the tie it is the "
        "unavoidable 0.6 m/s); during the tie ℓ1 meets S3 = (0, 0) (flange at rest) while the "
        "least-squares HQP takes the midpoint (0.05, 0.05) of S1 and S2; near the singularity "
        "(3–5.5 s) the joint velocities stay smooth (rate bound 60 °/s² = 1.047 rad/s²).",
        "",
    ]
    lines += _failures(entries)
    if notes:
        lines += ["**Runs cut short or missing:**", "", *notes, ""]
    lines += ["![didactical, Fig. 2 style](didactical_fig2.png)", ""]
    return lines


# ----------------------------------------------------------------------- entry point
def main(argv: Sequence[str] | None = None) -> int:
    """Run everything and write the report; returns 0 (2 on bad arguments)."""
    parser = argparse.ArgumentParser(
        prog="python -m taskstack.benchmarks.reproduce",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output directory")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time per run [s] (default: each preset's)")  # fmt: skip
    parser.add_argument("--only", choices=["dual", "didactical"], default=None)
    parser.add_argument("--budget", type=float, default=DEFAULT_BUDGET,
                        help="wall-time budget per run [s]; a slower run is cut short")  # fmt: skip
    args = parser.parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        parser.error("--duration must be > 0")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    lines = [
        "# Reproduction of the letter's robot experiments",
        "",
        "Generated by `python -m taskstack.benchmarks.reproduce` on "
        f"{time.strftime('%Y-%m-%d %H:%M')} "
        f"({platform.machine()}, Python {platform.python_version()}). Simulation: MuJoCo, "
        "velocity actuators, timestep 1 ms, 5 substeps per control step; controller: "
        "`taskstack.stack` rows in physical units + `taskstack.hlp.Solver` kept across steps (hot "
        "start). The letter's numbers: its §V-A and §V-D (Tables II–III, Fig. 2 and 4).",
        "",
    ]
    if args.only in (None, "dual"):
        lines += dual_arm_section(out, args.duration, args.budget)
    if args.only in (None, "didactical"):
        lines += didactical_section(out, args.duration, args.budget)
    lines.append(f"_Total wall time of this report: {time.perf_counter() - t0:.1f} s._")
    report = out / "REPORT.md"
    report.write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
