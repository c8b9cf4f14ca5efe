"""The mink benchmarks, small: correctness and outputs only (never timing)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest
from taskstack.benchmarks import mink_baseline, mink_levels

STEPS = 40


@pytest.fixture(scope="module")
def traces() -> list[mink_levels.Trace]:
    out: list[mink_levels.Trace] = []
    for scene in mink_levels.SCENES:
        out += mink_levels.run_levels(steps=STEPS, scene=scene, show_progress=False)
    return out


def test_every_call_answered_and_strict_is_never_beaten(traces: list[mink_levels.Trace]) -> None:
    rows = mink_levels.summarize(traces)
    assert {(r["scene"], r["method"]) for r in rows} == {
        (s, m) for s in mink_levels.SCENES for m in mink_levels.METHODS
    }
    for r in rows:
        assert r["steps"] == STEPS and r["failures"] == 0, r
        assert r["lex_better_than_strict"] == 0, r  # no weighted answer beats the strict one
        assert r["max_hard_violation"] <= 1e-6, r
    for r in rows:
        if r["method"] in mink_levels.STRICT:
            assert r["max_vertical_tools"] <= 1e-9, r  # level 1 is feasible: held exactly
        else:
            assert r["lex_worse_than_strict"] == STEPS, r  # the posture weight always trades


def test_weighted_split_and_pose_tasks_are_the_same_qp(traces: list[mink_levels.Trace]) -> None:
    for scene in mink_levels.SCENES:
        two, split = (
            next(t for t in traces if t.scene == scene and t.method == m)
            for m in ("weighted 2 frames", "weighted split")
        )
        np.testing.assert_allclose(two.violations, split.violations, rtol=1e-6, atol=1e-10)


def test_run_writes_the_tables_and_files(tmp_path: Path) -> None:
    args = argparse.Namespace(steps=3, scenes=["free"], out=str(tmp_path), no_progress=True, seed=0)
    assert mink_levels.run(args) == 0
    for name in (
        "mink_levels_summary.csv",
        "mink_levels_steps.csv",
        "mink_levels.png",
        "mink_levels.md",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    report = (tmp_path / "mink_levels.md").read_text(encoding="utf-8")
    assert "| free" in report and "Targets: median call as a multiple of mink.solve_ik" in report
    assert "| free  | strict hqp | ≤ 0.8×" in report and "| free  | strict     | ≤ 1×" in report


def test_tracking_targets_circle_their_path_points() -> None:
    """The tracking scene's targets are the free scene's path points plus the circle's offset."""
    from taskstack.benchmarks import mink_tracking

    free, tracking = mink_baseline.make_scene(), mink_tracking.make_tracking_scene()
    for t in (0.0, 0.13, 0.6):
        a, b = free.targets(t), tracking.targets(t)
        for side in ("left", "right"):
            offset = b[side] - a[side]
            assert np.linalg.norm(offset) == pytest.approx(mink_tracking.RADIUS)
            assert offset[2] == 0.0
        assert np.allclose(b["left"] - a["left"], a["right"] - b["right"])  # opposite phase


def test_tracking_keeps_the_position_levels_violated(traces: list[mink_levels.Trace]) -> None:
    """In the tracking scene the strict answers leave a tool position level violated on most
    calls, where the free scene meets them."""
    rows = {(r["scene"], r["method"]): r for r in mink_levels.summarize(traces)}
    assert rows["tracking", "strict"]["position_violated_share"] > 0.5
    assert rows["free", "strict"]["position_violated_share"] < 0.5
    assert rows["tracking", "strict"]["solves_per_call"] >= 1.0


def test_baseline_reports_its_parts() -> None:
    r = mink_baseline.time_mink_solve_ik(steps=5, warmup=2, collision=True)
    assert r["failures"] == 0 and r["steps"] == 5 and len(r["call_us"]) == 5
    assert r["limits"] == ["ConfigurationLimit", "VelocityLimit", "CollisionAvoidanceLimit"]
    for key in ("median_us", "p99_us", "median_build_us", "median_qp_us", "median_solver_us"):
        assert np.isfinite(r[key]) and r[key] > 0.0, key
