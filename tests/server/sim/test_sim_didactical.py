"""Didactical example with its priority timeline (letter Fig. 2), WLP-ℓ1, 5.5 s headless."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.server.sim.headless import run_preset

from tests.server.sim.conftest import TOL_HARD, V_MAX, max_rate

RATE = np.deg2rad(60.0)  # [rad/s²] the preset's rate_bound
SEGMENTS = ((0, 200), (200, 400), (400, 600), (600, 1100))  # steps of each timeline segment


@pytest.fixture(scope="module")
def run(didactical):
    return run_preset(didactical, solver=SolverSettings(Method.WLP, Regularization.L1))


def test_timeline_switches_at_1_2_3_s(run):
    switches = [e for e in run.events if e.kind == "segment"]
    assert [(e.step, round(e.t, 9)) for e in switches] == [(200, 1.0), (400, 2.0), (600, 3.0)]
    assert [r.segment for r in run.records[199:201]] == [0, 1]


def test_higher_set_met_after_each_switch(run):
    # Met unless a hard bound is active: around t = 0.95 s joint 4 reaches 50 °/s and the rate
    # bound (60 °/s²) keeps the other joints from taking over at once, so S1 misses by up to
    # ~4.4e-3 m/s (task frame: the mechanical flange, 0.126 past J6; it was ~3e-4 m/s at the
    # joint-7 frame) until the switch at 1 s. Hence: ≤ 1e-6 m/s, or ≤ 5e-3 m/s with a velocity
    # or rate bound active.
    recs = run.records
    for seg, (_a, b) in enumerate(SEGMENTS):
        tail = [k for k in range(b - 50, b) if recs[k].ok]
        assert len(tail) >= 45, f"segment {seg}: too few solved steps"
        floor = 0.6 if seg == 2 else 0.0  # S1 vs S2 in one level: |Δ|₁ ≥ 0.6 m/s
        for k in tail:
            r = recs[k]
            excess = r.violations[0] - floor
            if excess <= 1e-6:
                continue
            at_v = np.abs(r.qdot_cmd).max() >= V_MAX - 1e-9
            at_rate = (
                np.abs(r.qdot_cmd - recs[k - 1].qdot_cmd).max() >= RATE * run.metrics.ts - 1e-9
            )
            assert excess <= 5e-3 and (at_v or at_rate), (seg, r.t, r.level_names[0], excess)


def test_l1_meets_s3_during_the_tie(run):
    _a, b = SEGMENTS[2]
    for r in run.records[b - 50 : b]:
        assert r.level_names[1] == "S3"
        assert r.violations[1] <= 1e-6  # ℓ1: any point of the tie segment; S3 = (0, 0) is one
        assert np.abs(r.frame_velocity_cmd["flange"][:2]).max() <= 1e-6


def test_limits_and_smoothness(run):
    m = run.metrics
    assert m.hard_violation_max <= TOL_HARD
    assert m.velocity_command_max <= V_MAX + TOL_HARD
    qdot = np.array([r.qdot_cmd for r in run.records])
    assert max_rate(qdot, m.ts) <= RATE * (1 + 1e-6)  # smooth through the singularity too
    assert m.joint_limit_violation_max <= 1e-9
    # The core's WLP has returned HiGHS status "Not Set" on a step or two near t = 0.54 s in
    # some runs (not every run); the safe stop covers it.
    assert m.failures <= 5, m.failure_statuses
