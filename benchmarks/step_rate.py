"""The dual-arm run at another control period (``taskstack bench step --ts 0.001``).

``dual_arm_assembly`` with its period set to ``--ts`` (at 1 ms: the ``dual_arm_assembly_1khz``
preset) runs closed loop for ``--steps`` steps (5000: the preset's 5 s at 1 kHz), as the live
loop steps it (the live solve budget ``max(SOLVE_BUDGET × Ts, MIN_SOLVE_TIME)``, derived
figures not measured per step), once per configuration.
Each step's CPU time (``time.process_time``) and wall time are compared with Ts: the target is
no step's CPU time over Ts (a wall time over Ts with the CPU time under it was the process
stopped from outside, not a slow step). The same run without a budget (the headless run's
solver) checks that the budget changed no command: the steps' answers must be equal to the
last bit. It runs first, so that the budgeted run starts in a warm process (the live loop's
first steps after a start or a long pause are cold: that is the loop's to prime). Writes
``step_rate.csv`` and ``step_rate_targets.csv`` to ``--out``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from taskstack.benchmarks import common
from taskstack.benchmarks.step_targets import print_targets
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.presets import Preset, list_presets, load_preset
from taskstack.server.sim.heap import settle_heap
from taskstack.server.sim.session import MIN_SOLVE_TIME, SOLVE_BUDGET, Session

BASE_PRESET = "dual_arm_assembly"
KHZ_PRESET = "dual_arm_assembly_1khz"  # the base preset at ts = 0.001 s
CONFIGS: tuple[SolverSettings | None, ...] = (
    None,  # the preset's own (the 1 kHz preset: wlp-ℓ1; the base preset: wlp-adaptive-ℓ1)
    SolverSettings(Method.WLP, Regularization.L1, QPBackend.DAQP),
    SolverSettings(Method.WLP_ADAPTIVE, Regularization.L1, QPBackend.DAQP),
    SolverSettings(Method.HQP, Regularization.L2, QPBackend.DAQP),
)


def preset_at(ts: float) -> Preset:
    """``dual_arm_assembly`` with control period ``ts`` [s] (the 1 kHz preset at 1 ms).

    Raises:
        pydantic.ValidationError: ``ts`` out of the document's range.
    """
    if abs(ts - 0.001) < 1e-12 and KHZ_PRESET in list_presets():
        return load_preset(KHZ_PRESET)
    data = load_preset(BASE_PRESET).model_dump(mode="python", exclude={"task_sets"})
    data["stack"]["solver"]["ts"] = ts
    data["name"] = f"{BASE_PRESET}@{ts:g}s"
    return Preset.model_validate(data)


@dataclass(frozen=True)
class RateRun:
    """One configuration's closed-loop run at ``ts``: per-step times [s] and commands."""

    label: str
    ts: float
    cpu: np.ndarray
    wall: np.ndarray
    control: np.ndarray
    commands: np.ndarray  # (steps, n) the applied x of each step
    failures: int

    def row(self) -> dict[str, Any]:
        us = 1e6
        ts = self.ts

        def stats(name: str, xs: np.ndarray) -> dict[str, float]:
            return {f"{name}_median_us": float(np.median(xs)) * us,
                    f"{name}_p99_us": float(np.percentile(xs, 99)) * us,
                    f"{name}_max_us": float(xs.max()) * us}  # fmt: skip

        return {
            "config": self.label,
            "steps": int(self.cpu.size),
            **stats("cpu", self.cpu),
            **stats("wall", self.wall),
            **stats("control", self.control),
            "cpu_over_Ts": int(np.count_nonzero(self.cpu > ts)),
            "wall_over_Ts": int(np.count_nonzero(self.wall > ts)),
            "failures": self.failures,
        }


def closed_loop(
    preset: Preset, solver: SolverSettings | None, steps: int, *, budget: bool
) -> RateRun:
    """``steps`` steps of the preset, stepped as the live loop does (``budget``) or headless."""
    session = Session(preset, solver=solver, capacity=1, measure_every_step=False,
                      solve_budget=SOLVE_BUDGET if budget else None)  # fmt: skip
    steps = max(1, steps)
    cpu, wall, control = np.empty(steps), np.empty(steps), np.empty(steps)
    commands = np.empty((steps, session.compiled.n))  # [q̇ | ṡ] applied
    failures = 0
    settle_heap()
    for k in range(steps):
        c0, w0 = time.process_time(), time.perf_counter()
        rec = session.step()
        wall[k], cpu[k] = time.perf_counter() - w0, time.process_time() - c0
        control[k] = rec.control_time_s
        commands[k, : rec.qdot_cmd.size] = rec.qdot_cmd
        commands[k, rec.qdot_cmd.size :] = list(rec.progress_rate.values())
        failures += not rec.ok
    return RateRun(_label(session.solver_settings), session.ts, cpu, wall, control, commands,
                   failures)  # fmt: skip


def _label(s: SolverSettings) -> str:
    qp = f" ({s.qp_backend})" if s.regularization == Regularization.L2 else ""
    return f"{s.method}-{s.regularization}{qp}"


def run(args: argparse.Namespace) -> int:
    ts = float(args.ts)
    out = common.out_dir(args.out)
    preset = preset_at(ts)
    print(common.header(f"Control steps at Ts = {ts * 1e3:g} ms (taskstack bench step --ts)", [
        f"{preset.name}, {args.steps} steps ({args.steps * ts:g} s) closed loop per "
        f"configuration, stepped as the live loop does (solve ≤ max({SOLVE_BUDGET:g}·Ts, "
        f"{MIN_SOLVE_TIME * 1e3:g} ms) = {max(SOLVE_BUDGET * ts, MIN_SOLVE_TIME) * 1e6:.0f} µs);",
        "cpu = the step's process CPU time, wall = its wall time (control + telemetry + "
        "physics); µs. answers = the same run without a budget (headless), equal commands.",
    ]))  # fmt: skip
    t0 = time.perf_counter()
    rows, targets = [], []
    own = preset.stack.solver
    configs = [c for c in CONFIGS if c is None or (c.method, c.regularization)
               != (own.method, own.regularization)]  # fmt: skip
    for solver in configs:
        # headless first: the process warm (imports, kernels, caches) before the timed run
        headless = closed_loop(preset, solver, args.steps, budget=False)
        live = closed_loop(preset, solver, args.steps, budget=True)
        equal = int(np.all(live.commands == headless.commands, axis=1).sum())
        row = {**live.row(), "answers_equal": f"{equal}/{live.cpu.size}"}
        rows.append(row)
        over = row["cpu_over_Ts"]
        targets.append({"target": f"{live.label}: no step's CPU time over Ts ({ts * 1e6:g} µs)",
                        "measured": f"{over} over (max {row['cpu_max_us']:.0f} µs)",
                        "met": over == 0})  # fmt: skip
        targets.append({"target": f"{live.label}: commands equal to the headless run's",
                        "measured": row["answers_equal"],
                        "met": equal == live.cpu.size})  # fmt: skip
    common.write_csv(out / "step_rate.csv", rows)
    common.write_csv(out / "step_rate_targets.csv", targets)
    cols = ("cpu", "wall", "control")
    headers = ["config", *(f"{c} {q}" for c in cols for q in ("med", "p99", "max")),
               "cpu > Ts", "wall > Ts", "failures", "answers equal"]  # fmt: skip
    print(common.format_table(headers, [
        [r["config"], *(r[f"{c}_{q}_us"] for c in cols for q in ("median", "p99", "max")),
         r["cpu_over_Ts"], r["wall_over_Ts"], r["failures"], r["answers_equal"]]
        for r in rows]))  # fmt: skip
    print("\nTargets (this run, this machine):")
    print_targets(targets)
    print(f"\nwrote {out / 'step_rate.csv'}, {out / 'step_rate_targets.csv'} "
          f"({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    return 0
