"""The soak's invariant checkers and target table on crafted data: clean passes, a breach fails."""

from __future__ import annotations

import csv
import dataclasses
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from taskstack.benchmarks import soak_checks as checks
from taskstack.benchmarks import soak_clients as sc
from taskstack.benchmarks import soak_solve
from taskstack.server.api.errors import MAX_SOLVE_BODY_BYTES


def doc(*levels: str, method: str = "wlp") -> dict[str, Any]:
    """A minimal stack document: a hard level and relaxable levels named ``levels``."""
    return {"solver": {"method": method, "regularization": "l1", "qp_backend": "daqp",
                       "gamma": None, "rate_bound": None, "ts": 0.005},
            "levels": [{"name": n, "tasks": []} for n in ("limits", *levels)]}  # fmt: skip


def msg(step: int, t: float, *, generation: int = 1, version: int = 1,
        levels: tuple[str, ...] = ("a",), **extra: Any) -> dict[str, Any]:  # fmt: skip
    """A WebSocket message carrying a step record."""
    return {"generation": generation, "version": version, "step": step, "t": t,
            "levels": [*levels, "regularization"], **extra}  # fmt: skip


def records(*steps: int, ts: float = 0.005) -> list[dict[str, Any]]:
    return [{"step": s, "t": s * ts} for s in steps]


# --------------------------------------------------------------------- the stack ledger
def test_ledger_passes_one_document_per_version() -> None:
    """The same document twice at a version, and a solver reply that matches it: no breach."""
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    ledger.observe(3, doc("a", "b"), "edit")
    ledger.observe(3, doc("a", "b"), "GET stack")
    ledger.observe_solver(3, {"method": "wlp", "ts": 0.005, "version": 3}, "PUT solver")
    ledger.observe(4, doc("b", "a"), "move level")
    assert out.counts == {}


def test_ledger_fails_two_documents_at_one_version() -> None:
    """An edit's reply and ``GET /api/stack`` showing different stacks at one version."""
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    ledger.observe(3, doc("a", "b"), "edit")
    ledger.observe(3, doc("b", "a"), "GET stack")
    assert out.count("one document per version") == 1


def test_ledger_fails_a_solver_reply_of_another_document() -> None:
    """``PUT /api/solver`` replying a method its version's document does not have."""
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    ledger.observe_solver(5, {"method": "slp", "ts": 0.005, "version": 5}, "PUT solver")
    ledger.observe(5, doc("a", method="wlp"), "GET stack")
    assert out.count("one document per version") == 1


# --------------------------------------------------------------------- versions
def test_versions_may_repeat_and_grow_but_never_go_back() -> None:
    """2 → 2 → 5 passes; 5 → 4 is one breach."""
    out = checks.Violations()
    watch = checks.VersionWatch("c", out)
    for v in (2, 2, 5, None):
        watch.see(v, "x")
    assert out.counts == {}
    watch.see(4, "y")
    assert out.count("versions never go back") == 1


# --------------------------------------------------------------------- telemetry
def test_telemetry_watch_passes_growing_steps_and_a_marked_reset() -> None:
    """Steps grow, repeat (30 Hz over a slower loop), restart once inside a reset window and
    once at a new generation; a message without a record is skipped."""
    out = checks.Violations()
    marks = checks.SessionMarks(slack=0.5)
    watch = checks.TelemetryWatch(marks, out)
    token = marks.begin(10.0)
    marks.end(token, 10.2)
    seq = [(msg(100, 0.5), 9.0), (msg(100, 0.5), 9.1), (msg(101, 0.505), 9.2),
           ({"generation": 1, "step": 7000, "t": 0.0}, 9.3),  # status only: not a record
           (msg(3, 0.015), 10.5), (msg(9, 0.045), 11.0),
           (msg(0, 0.0, generation=2), 12.0), (msg(1, 0.005, generation=2), 12.1)]  # fmt: skip
    for m, t in seq:
        watch.see(m, t)
    assert out.counts == {}


def test_telemetry_watch_fails_a_step_back_without_a_reset() -> None:
    """A step that goes back outside any reset window is a breach."""
    out = checks.Violations()
    watch = checks.TelemetryWatch(checks.SessionMarks(), out)
    watch.see(msg(500, 2.5), 1.0)
    watch.see(msg(40, 0.2), 2.0)
    assert out.count("telemetry monotone") == 1


def test_telemetry_watch_allows_one_restart_per_reset() -> None:
    """Old, new, old again within one reset window: the second step back is a breach."""
    out = checks.Violations()
    marks = checks.SessionMarks()
    watch = checks.TelemetryWatch(marks, out)
    token = marks.begin(1.0)
    marks.end(token, 1.1)
    for step, t in ((500, 1.0), (2, 1.2), (510, 1.3), (3, 1.4)):
        watch.see(msg(step, step * 0.005), t)
    assert out.count("telemetry monotone") == 1


def test_telemetry_watch_fails_a_generation_back_and_time_back() -> None:
    """The generation never goes back; a later step never has an earlier time."""
    out = checks.Violations()
    watch = checks.TelemetryWatch(checks.SessionMarks(), out)
    watch.see(msg(10, 0.05, generation=2), 1.0)
    watch.see(msg(11, 0.01, generation=2), 1.1)
    watch.see(msg(12, 0.06, generation=1), 1.2)
    assert out.count("telemetry monotone") == 2


def test_records_of_one_session_pass() -> None:
    """Consecutive records, fresh from step 0, none past the status time: nothing wrong."""
    assert checks.check_records(records(*range(62)), last=2000, fresh=True, status_t=0.31) == []
    full = records(*range(500, 600))  # as many as asked for: step 0 may be out of the window
    assert checks.check_records(full, last=100, fresh=True, status_t=3.0) == []
    assert checks.check_records([], last=100, fresh=True, status_t=0.0) == []


def test_records_of_a_previous_session_ahead_of_the_new_ones_fail() -> None:
    """The reply after a reset: steps 2596…3104 of before it, then 0…61."""
    stale = records(*range(2596, 3105), *range(62))
    problems = checks.check_records(stale, last=2000, fresh=True, status_t=0.31)
    assert len(problems) == 2  # the step goes back, and the last record is past the status
    assert "2596" not in problems[0] and "3104" in problems[0]


def test_records_without_step_zero_after_a_restart_fail() -> None:
    """The new session's first record missing (fewer than asked for, first step 1)."""
    problems = checks.check_records(records(*range(1, 40)), last=2000, fresh=True, status_t=1.0)
    assert problems == ["first record after a restart is step 1, not 0"]


def test_records_only_of_the_old_session_fail_by_their_time() -> None:
    """Right after a reset, records of before it only: past the session's simulated time."""
    problems = checks.check_records(records(*range(0, 50)), last=2000, fresh=True, status_t=0.0)
    assert len(problems) == 1 and "past the session's t" in problems[0]


# --------------------------------------------------------------------- levels and hard rows
def test_levels_watch_holds_each_step_to_its_versions_stack() -> None:
    """Levels equal to the version's relaxable levels pass; the previous version's levels
    under the new version fail (and say so); an unknown version is counted, not judged."""
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    ledger.observe(1, doc("a", "b"), "GET stack")
    ledger.observe(2, doc("b", "a"), "GET stack")
    watch = checks.LevelsWatch(ledger, out)
    watch.see(msg(1, 0.0, version=1, levels=("a", "b")))
    watch.see(msg(2, 0.0, version=2, levels=("b", "a")))
    watch.see(msg(3, 0.0, version=9, levels=("x",)))
    watch.see(msg(4, 0.0, version=3, levels=("c",)))
    ledger.observe(3, doc("c"), "GET stack")  # known after its message came
    watch.settle()
    assert out.counts == {} and watch.checked == 3 and watch.unknown == 1
    watch.see(msg(5, 0.0, version=2, levels=("a", "b")))
    assert out.count("steps run their version's stack") == 1
    assert "previous version" in out.examples["steps run their version's stack"][0]


def test_applied_commands_off_a_satisfiable_hard_level_fail() -> None:
    """Within the tolerance or on an infeasible hard level: fine; past it otherwise: a breach."""
    out = checks.Violations()
    checks.check_applied({"hard_violation": 1e-9, "hard_satisfiable": True}, out)
    checks.check_applied({"hard_violation": 0.68, "hard_satisfiable": False}, out)
    checks.check_applied({"hard_violation": None, "hard_satisfiable": None}, out)
    assert out.counts == {}
    checks.check_applied({"hard_violation": 0.68, "hard_satisfiable": None,
                          "fallback": "brake"}, out)  # fmt: skip
    assert out.count("applied commands within the hard rows") == 1


# --------------------------------------------------------------------- the request tally
def test_tally_counts_shed_apart_from_5xx() -> None:
    """503 busy / 429 too-many with Retry-After are shed; an internal 503, a 429 without
    Retry-After, a 500 and a 504 are 5xx; a reply past its limit + 1 s is over its limit."""
    tally = sc.Tally()
    tally.add("edit", 503, 0.1, 2.0, "busy", True)
    tally.add("solve", 429, 0.1, 10.0, "too_many", True)
    assert tally.shed == 2 and tally.errors_5xx == []
    tally.add("edit", 503, 0.1, 2.0, "internal", True)
    tally.add("solve", 429, 0.1, 10.0, "too_many", False)
    tally.add("GET stack", 500, 0.1, 0.0, "", False)
    tally.add("solve", 504, 10.2, 10.0, "timeout", False)
    assert len(tally.errors_5xx) == 4 and tally.shed == 2
    tally.add("solve", 200, 11.5, 10.0, "", False)
    tally.add("GET stack", 200, 0.9, 0.0, "", False)
    assert [label for label, _, _ in tally.over_limit] == ["solve"]


def test_gate_lets_a_probe_run_alone() -> None:
    """An exclusive holder waits until the shared ones leave, and keeps new ones out."""
    gate = sc.Gate()
    events: list[str] = []

    def probe() -> None:
        with gate.exclusive():
            events.append("probe")
            time.sleep(0.05)
            events.append("probe done")

    with gate.shared():
        th = threading.Thread(target=probe)
        th.start()
        time.sleep(0.05)
        events.append("shared done")
    time.sleep(0.01)
    with gate.shared():
        events.append("shared again")
    th.join()
    assert events == ["shared done", "probe", "probe done", "shared again"]


# --------------------------------------------------------------------- documents
def test_large_documents_are_within_the_limits() -> None:
    """The dense document: n = 2000, under the 4 MiB body limit, within 4 % of it."""
    body = soak_solve.dense_body()
    assert 0.96 * MAX_SOLVE_BODY_BYTES < len(body) <= MAX_SOLVE_BODY_BYTES
    one = soak_solve.one_row_problem()
    assert one["n"] == 2000 and len(one["levels"][0]["A"][0]) == 2000


# --------------------------------------------------------------------- the table
def figures(**change: Any) -> checks.SoakFigures:
    """The figures of a clean 2-minute run, with ``change`` applied."""
    out = checks.Violations()
    clean = checks.SoakFigures(
        minutes=2.0, requests=1000, codes={200: 900, 422: 90, 408: 5, 503: 5}, errors_5xx=[],
        shed=5, over_limit=[], health_latencies=[0.002] * 1000,
        ws_times=[k / 30.0 for k in range(30 * 120)], step_gap_max=0.02,
        memory=[(float(s), 300.0 + 0.1 * s) for s in range(0, 120, 2)], memory_after=60.0,
        memory_tolerance=0.1, stop_s=0.6, stop_rc=0, ports_free=True, hard=1e-9, joint=0.0,
        clearance=0.3, safe_periods=2,
        applied={"none": {"steps": 9000, "hard_violation_max": 1e-9, "misses": 0}},
        violations=out, checks=("versions never go back",), client_errors=[],
    )  # fmt: skip
    return dataclasses.replace(clean, **change)


def broken_invariant() -> checks.Violations:
    out = checks.Violations()
    out.add("versions never go back", "c: v5 → v4")
    return out


BREACHES: dict[str, Callable[[], dict[str, Any]]] = {
    "requests": lambda: {"errors_5xx": ["edit → 503 internal"]},
    "past their limit": lambda: {"over_limit": [("solve", 12.9, 10.0)]},
    "health": lambda: {"health_latencies": [0.002] * 980 + [0.3] * 20},
    "WebSocket": lambda: {
        "ws_times": [k / 30.0 for k in range(900)] + [30 + k / 10.0 for k in range(100)]
    },
    "gap": lambda: {"step_gap_max": 2.1},
    "RSS": lambda: {"memory": [(0.0, 200.0), (60.0, 241.0), (120.0, 340.0)]},
    "Ctrl-C": lambda: {"stop_s": 2.5},
    "hard rows": lambda: {"joint": 4.8e-4},
    "clearance": lambda: {"clearance": 0.25},
    "applied": lambda: {
        "applied": {"brake": {"steps": 9, "hard_violation_max": 0.68, "misses": 3}}
    },
    "invariant": lambda: {"violations": broken_invariant()},
    "client errors": lambda: {"client_errors": ["editor0 GET stack: ReadTimeout"]},
}


def test_clean_figures_meet_every_target(tmp_path: Path) -> None:
    """Every row met on a clean run; the CSV has one row per target, all 'met'."""
    rows = checks.target_rows(figures())
    assert rows and all(r.met for r in rows), [r for r in rows if not r.met]
    with checks.write_targets(tmp_path / "soak.csv", rows).open(encoding="utf-8") as fh:
        table = list(csv.DictReader(fh))
    assert [r["name"] for r in table] == [r.name for r in rows]
    assert {r["met"] for r in table} == {"met"}


@pytest.mark.parametrize("row", sorted(BREACHES))
def test_each_breach_misses_its_target(row: str) -> None:
    """A crafted breach misses exactly the targets that name it."""
    rows = checks.target_rows(figures(**BREACHES[row]()))
    missed = [r.name for r in rows if not r.met]
    assert missed and all(row in name for name in missed), missed


def test_a_run_without_a_sample_after_the_reference_misses_memory() -> None:
    """No RSS sample from ``memory_after`` on: the memory target is missed, not skipped."""
    rows = checks.target_rows(figures(memory=[(0.0, 300.0), (10.0, 301.0)]))
    assert [r.name for r in rows if not r.met] == ["RSS from 60 s (reference: low – high)"]


def test_ws_windows_rate_each_five_seconds() -> None:
    """30 messages a second for 10 s, then 10 a second for 5 s: windows 30, 30, 10."""
    times = [k / 30.0 for k in range(300)] + [10 + k / 10.0 for k in range(51)]
    assert checks.ws_windows(times) == pytest.approx([30.0, 30.0, 10.0])


# --------------------------------------------------------------------- joint ranges
def limited_doc(enabled: bool) -> dict[str, Any]:
    """A stack whose hard level has a joint position limit, enabled or not."""
    data = doc("a")
    data["levels"][0]["tasks"] = [{"name": "position_limits", "type": "joint_position_limit",
                                   "enabled": enabled, "joints": None, "lower": None,
                                   "upper": None},
                                  {"name": "acceleration_limits", "enabled": True,
                                   "type": "joint_acceleration_limit", "joints": None,
                                   "limit": 2.6}]  # fmt: skip
    return data


def test_joint_range_needs_position_and_acceleration_limits() -> None:
    """Position limits alone (the command may jump: actuator lag) do not count as a stack
    that holds q in range; with the acceleration limit, or the rate bound, they do."""
    data = limited_doc(True)
    assert checks.position_limited(data)
    data["levels"][0]["tasks"][1]["enabled"] = False
    assert not checks.position_limited(data)
    data["solver"]["rate_bound"] = 10.0
    assert checks.position_limited(data)
    assert not checks.position_limited(limited_doc(False))


def test_joint_range_counts_only_steps_whose_stack_limits_q() -> None:
    """Excess on a stack with the limits disabled, and while recovering after they are
    enabled again, is not a breach; once back in range, excess counts."""
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    ledger.observe(1, limited_doc(False), "edit")
    ledger.observe(2, limited_doc(True), "edit")
    watch = checks.JointRangeWatch(ledger)
    for step, (version, excess) in enumerate([(1, 0.05), (2, 0.03), (2, 1e-3), (2, 0.0),
                                              (2, 2e-4)]):  # fmt: skip
        watch.see(msg(step, step * 0.005, version=1, stack_version=version, ok=True,
                      joint_limit_violation=excess))  # fmt: skip
    assert watch.worst == 2e-4 and watch.steps == 2
