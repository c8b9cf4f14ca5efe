"""A scene cell's preset: the spec's axes applied to the document, then its seed's perturbation.

The perturbation depends on the target and the seed only — never on the method or any other
axis — so every method of a seed meets the same start state and targets (paired comparison).
The distributions are those of :class:`taskstack.server.sweep.spec.Perturbation`.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache
from typing import Any

import numpy as np
from taskstack.presets import Preset
from taskstack.robot import Robot

SOLVER_FIELDS = ("ts", "rate_bound")  # document fields set from axes (the rest: overrides)
TARGET_FIELDS = {"frame_position": "target", "path_following": "end"}  # perturbed [m] points


@lru_cache(maxsize=8)
def robot_of(model: str) -> Robot:
    """The scene's kinematics (joint names and ranges), loaded once per worker."""
    return Robot.from_model_name(model)


def _stream(spec_seed: int, target: str, seed: int, part: int) -> np.random.Generator:
    tag = int.from_bytes(hashlib.sha1(target.encode()).digest()[:8], "little")
    return np.random.default_rng(np.random.SeedSequence((spec_seed, tag, seed, part)))


def apply_axes(data: dict[str, Any], axes: dict[str, Any]) -> dict[str, Any]:
    """The preset document ``data`` with the document-level axes (ts, rate bound, robot)."""
    out = {**data, "stack": {**data["stack"], "solver": dict(data["stack"].get("solver") or {})}}
    for key in SOLVER_FIELDS:
        if axes.get(key) is not None:
            out["stack"]["solver"][key] = axes[key]
    if axes.get("robot") is not None:
        out["model"] = axes["robot"]
        out["stack"]["robot"] = axes["robot"]
    return out


def _task_lists(data: dict[str, Any]) -> list[list[dict[str, Any]]]:
    levels = list(data["stack"].get("levels") or [])
    for entry in data.get("timeline") or []:
        levels += entry.get("levels") or []
    return [lvl.setdefault("tasks", []) for lvl in levels]


def perturb_targets(data: dict[str, Any], rng: np.random.Generator, sigma: float) -> None:
    """Add ``N(0, σ² I₃)`` [m] to each position target, in place; one offset per task name
    (a timeline's copies of a task move together)."""
    tasks = [t for lst in _task_lists(data) for t in lst if t.get("type") in TARGET_FIELDS]
    names = sorted({t["name"] for t in tasks})
    offsets = dict(zip(names, rng.normal(0.0, sigma, (len(names), 3)), strict=True))
    for t in tasks:
        key = TARGET_FIELDS[t["type"]]
        t[key] = [float(a + d) for a, d in zip(t[key], offsets[t["name"]], strict=True)]


def perturb_start(data: dict[str, Any], rng: np.random.Generator, sigma: float,
                  margin: float) -> None:  # fmt: skip
    """Add ``N(0, σ²)`` [rad] to every joint's start position, clipped inside its range."""
    robot = robot_of(data["model"])
    state = data.setdefault("initial_state", {})
    q = dict(state.get("q") or {})
    noise = rng.normal(0.0, sigma, len(robot.joint_names))
    for name, dq in zip(robot.joint_names, noise, strict=True):
        i = robot.joint_velocity_index(name)
        lo, hi = robot.q_min[i] + margin, robot.q_max[i] - margin
        value = float(q.get(name, 0.0)) + float(dq)
        q[name] = float(np.clip(value, lo, hi)) if lo <= hi else float(q.get(name, 0.0))
    state["q"] = q


def cell_preset(job: dict[str, Any], axes: dict[str, Any]) -> Preset:
    """The preset one scene cell runs."""
    import copy

    data = copy.deepcopy(apply_axes(job["preset"], axes))
    p = job["perturb"]
    seed, target = int(axes["seed"]), str(axes["target"])
    if p["target_sigma"] > 0.0:
        perturb_targets(data, _stream(job["spec_seed"], target, seed, 1), p["target_sigma"])
    if p["start_q_sigma"] > 0.0:
        perturb_start(data, _stream(job["spec_seed"], target, seed, 0), p["start_q_sigma"],
                      p["start_margin"])  # fmt: skip
    return Preset.model_validate(data)


__all__ = ["apply_axes", "cell_preset", "perturb_start", "perturb_targets", "robot_of"]
