"""Failure accounting: failed steps per status and fallback, over the last minute (wall time)
and since the server and the session started, with the last failures' messages."""

from __future__ import annotations

import dataclasses

import numpy as np
from taskstack.server.live import protocol as p
from taskstack.server.live.loop import Loop, LoopConfig
from taskstack.server.sim.failures import RECENT_FAILURES, FailureTally
from taskstack.server.sim.telemetry import StepRecord


def _record(step: int, status: str = "optimal", fallback: str = "none") -> StepRecord:
    ok = fallback == "none"
    z = np.zeros(2)
    return StepRecord(step=step, t=0.005 * step, q=z, qdot_meas=z, qdot_cmd=z, progress={},
                      progress_rate={}, level_names=(), violations=(), joints_actuated=0,
                      status=status, ok=ok, solver_time_s=0.0, solve_wall_time_s=0.0,
                      control_time_s=0.0, step_time_s=0.0, fallback=fallback,
                      failure="" if ok else f"{status}: why (safe stop: {fallback})")  # fmt: skip


class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_counts_per_status_and_fallback_over_the_window_and_since_start() -> None:
    """Failures older than the window leave last_minute but stay in the totals; solved steps
    count as steps and as fallback none."""
    clock = _Clock()
    tally = FailureTally(60, clock=clock, wall_clock=clock)
    tally.add(_record(0, "time_limit", "hard_level"))
    tally.add(_record(1, "infeasible_hard", "brake"))
    tally.add(_record(2))
    clock.now += 61.0
    tally.add(_record(3, "time_limit", "hard_level"))
    tally.add(_record(4))
    report = tally.report()
    assert report.last_minute.steps == 2 and report.last_minute.failed == 1
    assert report.last_minute.by_status == {"time_limit": 1}
    assert report.last_minute.by_fallback == {"hard_level": 1, "none": 1}
    total = report.since_server_start
    assert total.steps == 5 and total.failed == 3
    assert total.by_status == {"infeasible_hard": 1, "time_limit": 2}
    assert total.by_fallback == {"brake": 1, "hard_level": 2, "none": 2}
    assert [n.step for n in report.recent] == [0, 1, 3]
    assert report.recent[1].message == "infeasible_hard: why (safe stop: brake)"
    clock.now += 61.0
    assert tally.report().last_minute.steps == 0  # nothing in the last minute


def test_a_new_session_restarts_its_counts_and_notes_not_the_servers() -> None:
    """After a session switch, since_session_start and recent start from zero; the server's
    counts go on; only the last RECENT_FAILURES failures are kept."""
    tally = FailureTally()
    for k in range(RECENT_FAILURES + 3):
        tally.add(_record(k, "solver_error", "brake"))
    assert len(tally.report().recent) == RECENT_FAILURES
    assert tally.report().recent[-1].step == RECENT_FAILURES + 2
    tally.new_session()
    tally.add(_record(0))
    report = tally.report()
    assert report.since_session_start.steps == 1 and report.since_session_start.failed == 0
    assert report.since_server_start.failed == RECENT_FAILURES + 3
    assert report.recent == ()


def test_the_loop_counts_failures_forced_by_a_tiny_time_limit() -> None:
    """Each step's solve limited to 1e-9 Ts: every step fails with time_limit, the loop's
    status counts them all (main robot only) and a preset switch restarts the session's."""
    loop = Loop(LoopConfig("dual_arm_assembly", paused=True))
    loop.main.set_solve_budget(None)  # the first steps solved, however loaded the machine
    for _ in range(3):
        loop.step_all()
    loop.main.set_solve_budget(1e-9)
    for _ in range(10):
        loop.step_all()
    report = loop.status().failure_counts
    assert report is not None
    assert report.since_session_start.steps == 13
    assert report.since_session_start.failed == report.last_minute.failed == 10
    assert report.last_minute.by_status == {"time_limit": 10}
    assert sum(report.last_minute.by_fallback.values()) == 13
    assert report.last_minute.by_fallback.get("none") == 3
    note = report.recent[-1]
    assert note.status == "time_limit" and note.message.startswith("time_limit: ")
    assert dataclasses.asdict(report)["recent"][-1]["fallback"] in ("hard_level", "brake")
    loop.handle(p.LoadPreset(1, "dual_arm_assembly"))
    after = loop.status().failure_counts
    assert after is not None and after.since_session_start.steps == 0
    assert after.since_server_start.failed == 10 and after.recent == ()
