"""PNG plots of a run (matplotlib's Agg canvas through ``Figure``; no pyplot, no display).

Per run (:func:`write_plots`): joint velocities and task-frame velocities over time (letter
Fig. 2 style), per-level violations, step-time histogram, and — when the stack has them —
progress and collision-pair distance. Comparison plots overlay several runs.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from taskstack.server.sim.telemetry import StepRecord

DPI = 110


def _finish(
    fig: Figure, ax: Any, path: Path, *, xlabel: str, ylabel: str, title: str, **legend: Any
) -> Path:
    """Labels, legend (``legend`` options), grid, then write the PNG."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=6, **legend)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path


def _t(records: Sequence[StepRecord]) -> np.ndarray:
    return np.array([r.t for r in records])


def _switches(ax, records: Sequence[StepRecord]) -> None:
    """Dotted vertical lines where the timeline segment changes."""
    for a, b in itertools.pairwise(records):
        if b.segment != a.segment:
            ax.axvline(b.t, color="0.6", ls=":", lw=0.8)


def plot_joint_velocities(
    records: Sequence[StepRecord], joint_names: Sequence[str], path: Path, title: str = ""
) -> Path:
    """Commanded joint velocities [rad/s] over time."""
    fig = Figure(figsize=(8, 3.6))
    ax = fig.add_subplot()
    t = _t(records)
    qd = np.array([r.qdot_cmd for r in records])
    for j, name in enumerate(joint_names):
        ax.plot(t, qd[:, j], lw=1.0, label=name)
    _switches(ax, records)
    return _finish(
        fig,
        ax,
        path,
        xlabel="t [s]",
        ylabel="q̇ command [rad/s]",
        title=title or "joint velocities",
        ncol=4 if len(joint_names) > 8 else 2,
        loc="best",
    )


def plot_frame_velocities(records: Sequence[StepRecord], path: Path, title: str = "") -> Path:
    """Linear velocity of each task frame (from the measured q̇) [m/s], world x/y/z."""
    fig = Figure(figsize=(8, 3.6))
    ax = fig.add_subplot()
    t = _t(records)
    frames = list(records[0].frame_velocity_meas) if records else []
    for f in frames:
        v = np.array([r.frame_velocity_meas.get(f, (np.nan,) * 3) for r in records])
        for i, axis in enumerate("xyz"):
            ax.plot(t, v[:, i], lw=1.0, label=f"{f} v{axis}")
    _switches(ax, records)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("frame velocity [m/s]")
    ax.set_title(title or "task-frame linear velocities (measured)")
    if frames:
        ax.legend(fontsize=6, ncol=3, loc="best")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_violations(records: Sequence[StepRecord], path: Path, title: str = "") -> Path:
    """ℓ1 violation of every relaxable level over time (task units, symlog scale)."""
    fig = Figure(figsize=(8, 3.6))
    ax = fig.add_subplot()
    names: list[str] = []
    for r in records:
        names.extend(n for n in r.level_names if n not in names)
    for name in names:
        t, v = [], []
        for r in records:
            if name in r.level_names:
                t.append(r.t)
                v.append(r.violations[r.level_names.index(name)])
            else:
                t.append(r.t)
                v.append(np.nan)
        ax.plot(t, v, lw=1.0, label=name)
    _switches(ax, records)
    ax.set_yscale("symlog", linthresh=1e-6)
    return _finish(
        fig,
        ax,
        path,
        xlabel="t [s]",
        ylabel="ℓ1 violation [task units]",
        title=title or "violation per level",
        loc="best",
    )


def plot_step_times(runs: Mapping[str, Sequence[StepRecord]], path: Path, title: str = "") -> Path:
    """Histogram of the control time (read q → command) and solver time per step [µs]."""
    fig = Figure(figsize=(8, 3.6))
    ax = fig.add_subplot()
    all_t = [r.control_time_s * 1e6 for recs in runs.values() for r in recs]
    hi = float(np.percentile(all_t, 99.5)) if all_t else 1.0
    bins = np.linspace(0.0, hi, 60)
    for label, recs in runs.items():
        ax.hist([r.control_time_s * 1e6 for r in recs], bins=bins, alpha=0.5,
                label=f"{label} control step")  # fmt: skip
        ax.hist([r.solver_time_s * 1e6 for r in recs], bins=bins, alpha=0.5,
                histtype="step", lw=1.2, label=f"{label} solver only")  # fmt: skip
    return _finish(
        fig, ax, path, xlabel="time per step [µs]", ylabel="steps", title=title or "step times"
    )


def plot_progress(runs: Mapping[str, Sequence[StepRecord]], path: Path, title: str = "") -> Path:
    """Progress variables over time [–], one line per (run, variable)."""
    fig = Figure(figsize=(8, 3.6))
    ax = fig.add_subplot()
    for label, recs in runs.items():
        t = _t(recs)
        for name in recs[0].progress if recs else ():
            ax.plot(t, [r.progress.get(name, np.nan) for r in recs], lw=1.0,
                    label=f"{label} {name}")  # fmt: skip
    return _finish(
        fig, ax, path, xlabel="t [s]", ylabel="progress s [–]", title=title or "progress", ncol=2
    )


def plot_distance(
    runs: Mapping[str, Sequence[StepRecord]],
    path: Path,
    clearance: float | None = None,
    title: str = "",
) -> Path:
    """Collision-pair distance over time [m], with the clearance line."""
    fig = Figure(figsize=(8, 3.6))
    ax = fig.add_subplot()
    for label, recs in runs.items():
        ax.plot(_t(recs), [r.min_distance for r in recs], lw=1.0, label=label)
    if clearance is not None:
        ax.axhline(clearance, color="k", ls="--", lw=0.8, label=f"clearance {clearance} m")
    return _finish(
        fig,
        ax,
        path,
        xlabel="t [s]",
        ylabel="distance [m]",
        title=title or "collision-pair distance",
    )


def plot_side_by_side(
    runs: Mapping[str, Sequence[StepRecord]],
    joint_names: Sequence[str],
    frame: str,
    path: Path,
) -> Path:
    """Letter Fig. 2 layout: per run, joint velocities (top) and frame vx, vy (bottom)."""
    fig = Figure(figsize=(5 * len(runs), 6))
    axes = fig.subplots(2, len(runs), squeeze=False, sharex=True)
    for col, (label, recs) in enumerate(runs.items()):
        t = _t(recs)
        qd = np.array([r.qdot_cmd for r in recs])
        for j, name in enumerate(joint_names):
            axes[0, col].plot(t, qd[:, j], lw=1.0, label=name)
        v = np.array([r.frame_velocity_meas.get(frame, (np.nan,) * 3) for r in recs])
        axes[1, col].plot(t, v[:, 0], lw=1.0, label=f"{frame} vx")
        axes[1, col].plot(t, v[:, 1], lw=1.0, label=f"{frame} vy")
        for ax in axes[:, col]:
            _switches(ax, recs)
            ax.grid(alpha=0.3)
        axes[0, col].set_title(label)
        axes[0, col].set_ylabel("q̇ [rad/s]")
        axes[1, col].set_ylabel("flange velocity [m/s]")
        axes[1, col].set_xlabel("t [s]")
        axes[0, col].legend(fontsize=6, ncol=2)
        axes[1, col].legend(fontsize=6)
    return _save(fig, path)


def write_plots(
    records: Sequence[StepRecord],
    joint_names: Sequence[str],
    directory: str | Path,
    *,
    prefix: str = "",
    clearance: float | None = None,
) -> list[Path]:
    """The PNGs of one run (joint and frame velocities, violations, step times; progress and
    tool distance when the run has them) in ``directory`` (created); returns their paths."""
    d = Path(directory)
    one = {"run": records}
    out = [
        plot_joint_velocities(records, joint_names, d / f"{prefix}joint_velocities.png"),
        plot_frame_velocities(records, d / f"{prefix}frame_velocities.png"),
        plot_violations(records, d / f"{prefix}violations.png"),
        plot_step_times(one, d / f"{prefix}step_times.png"),
    ]
    if records and records[0].progress:
        out.append(plot_progress(one, d / f"{prefix}progress.png"))
    if records and records[0].distances:
        out.append(plot_distance(one, d / f"{prefix}distance.png", clearance))
    return out
