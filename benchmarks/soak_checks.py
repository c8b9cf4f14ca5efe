"""The soak's invariant checkers and its target table (pure: no sockets, no server).

Each checker is fed what the clients saw — replies, WebSocket messages, telemetry records —
and files what breaks an invariant into a :class:`Violations` collector; :func:`target_rows`
turns the run's :class:`SoakFigures` into the met/missed table. Kept apart from the clients
so that each check can be held to crafted data (``tests/benchmarks/test_soak_checks.py``).
"""

from __future__ import annotations

import itertools
import json
import threading
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from taskstack.benchmarks import common
from taskstack.tolerances import HARD_LEVEL_APPLIED

SHED_KINDS = ("busy", "too_many")  # the error types a 503/429 may shed load with
EXAMPLES = 5  # violations kept per check, for the report
OVER_LIMIT_SLACK = 1.0  # [s] a request may pass its documented limit by this much
HEALTH_P99_LIMIT = 0.100  # [s] GET /api/health, 99th percentile
WS_MIN_RATE = 20.0  # [msg/s] in every WS_WINDOW
WS_WINDOW = 5.0  # [s]
GAP_LIMIT = 0.1  # [s] between two steps of the running loop
STOP_LIMIT = 2.0  # [s] SIGINT to exit
HARD_LIMIT, JOINT_LIMIT, CLEARANCE = 1e-6, 1e-4, 0.299  # hard rows, joint range [rad], [m]
REGULARIZATION = "regularization"  # the last entry of a record's levels


class Violations:
    """Thread-safe collector: how often each invariant broke, and the first few details."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.counts: Counter[str] = Counter()
        self.examples: dict[str, list[str]] = defaultdict(list)

    def add(self, check: str, detail: str) -> None:
        with self._lock:
            self.counts[check] += 1
            if len(self.examples[check]) < EXAMPLES:
                self.examples[check].append(detail)

    def count(self, check: str) -> int:
        with self._lock:
            return self.counts[check]


def canonical(value: Any) -> str:
    """One string per JSON value (keys sorted), to compare documents."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def relaxable_names(document: dict[str, Any]) -> tuple[str, ...]:
    """The names of a stack document's relaxable levels (all but the hard level 0)."""
    return tuple(level["name"] for level in document["levels"][1:])


SOLVER_FIELDS = ("method", "regularization", "qp_backend", "gamma", "rate_bound", "ts")


class StackLedger:
    """Every stack the soak was shown, by version: one version has one document.

    A reply of ``PUT /api/solver`` must show the solver of its version's document; a
    ``GET /api/stack`` at a version must show what the edit that made it replied.
    """

    def __init__(self, out: Violations) -> None:
        self.out = out
        self._lock = threading.Lock()
        self._docs: dict[int, tuple[str, dict[str, Any], str]] = {}
        self._solvers: dict[int, tuple[dict[str, Any], str]] = {}

    def observe(self, version: int, document: dict[str, Any], source: str) -> None:
        key = canonical(document)
        with self._lock:
            seen = self._docs.setdefault(version, (key, document, source))
            solver = self._solvers.get(version)
        if seen[0] != key:
            self.out.add("one document per version", f"v{version}: {seen[2]} ≠ {source}")
        if solver is not None:
            self._compare_solver(version, document, *solver)

    def observe_solver(self, version: int, solver: dict[str, Any], source: str) -> None:
        with self._lock:
            self._solvers.setdefault(version, (solver, source))
            seen = self._docs.get(version)
        if seen is not None:
            self._compare_solver(version, seen[1], solver, source)

    def _compare_solver(self, version: int, doc: dict[str, Any], solver: dict[str, Any],
                        source: str) -> None:  # fmt: skip
        wrong = [k for k in SOLVER_FIELDS if k in solver and doc["solver"].get(k) != solver[k]]
        if wrong:
            self.out.add("one document per version", f"v{version}: {source} solver {wrong}")

    def document(self, version: int) -> dict[str, Any] | None:
        with self._lock:
            seen = self._docs.get(version)
        return None if seen is None else seen[1]


class VersionWatch:
    """The stack versions one client is shown never go back."""

    def __init__(self, client: str, out: Violations) -> None:
        self.client, self.out = client, out
        self.last, self.source = -1, ""

    def see(self, version: int | None, source: str) -> None:
        if version is None:
            return
        if version < self.last:
            self.out.add("versions never go back", f"{self.client}: v{self.last} "
                         f"({self.source}) → v{version} ({source})")  # fmt: skip
        elif version > self.last:
            self.last, self.source = version, source


@dataclass
class SessionMarks:
    """When the soak restarted the session (reset, preset, experiment): wall-time windows
    ``[sent, answered + slack]`` within which the telemetry's step may start again."""

    slack: float = 1.0  # [s] the last messages of the old session may still be on their way
    windows: list[list[float]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def begin(self, t: float) -> int:
        with self.lock:
            self.windows.append([t, float("inf")])
            return len(self.windows) - 1

    def end(self, token: int, t: float) -> None:
        with self.lock:
            self.windows[token][1] = t + self.slack

    def covering(self, t: float) -> list[int]:
        with self.lock:
            return [k for k, (a, b) in enumerate(self.windows) if a <= t <= b]


class TelemetryWatch:
    """WebSocket messages: within a generation the step never goes back, except once per
    session restart the soak asked for (:class:`SessionMarks`); generations never go back;
    within a session ``t`` grows with the step."""

    def __init__(self, marks: SessionMarks, out: Violations) -> None:
        self.marks, self.out = marks, out
        self.generation, self.step, self.t = -1, -1, -1.0
        self._used: set[int] = set()

    def see(self, msg: dict[str, Any], received: float) -> None:
        gen, step, t = msg.get("generation"), msg.get("step"), msg.get("t")
        if gen is None or step is None or t is None or "levels" not in msg:
            return  # no step record in it (its step and t would be the status's)
        if gen < self.generation:
            self.out.add("telemetry monotone", f"generation {self.generation} → {gen}")
            return
        if gen > self.generation:
            self.generation, self.step, self.t = gen, step, t
            return
        if step < self.step:
            free = [k for k in self.marks.covering(received) if k not in self._used]
            if not free:
                self.out.add("telemetry monotone",
                             f"step {self.step} → {step} (t {self.t:.3f} → {t:.3f}) "
                             "without a reset")  # fmt: skip
            else:
                self._used.add(free[0])
        elif step > self.step and t < self.t:
            self.out.add("telemetry monotone", f"step {self.step} → {step}, t {self.t} → {t}")
        self.step, self.t = step, t


def check_records(records: list[dict[str, Any]], *, last: int, fresh: bool,
                  status_t: float | None) -> list[str]:  # fmt: skip
    """What is wrong with one ``GET /api/telemetry?last=…`` reply (empty: nothing).

    Its steps and times strictly increase (one session, no record of a previous one ahead of
    the new ones); no record lies past ``status_t``, the simulated time the server reported
    after it; and, ``fresh`` (read just after a restart, fewer records than ``last``), the
    first record is step 0.
    """
    problems = []
    for a, b in itertools.pairwise(records):
        if not (b["step"] > a["step"] and b["t"] > a["t"]):
            problems.append(f"step {a['step']} (t {a['t']}) → {b['step']} (t {b['t']})")
            break
    if status_t is not None and records and records[-1]["t"] > status_t + 1e-9:
        problems.append(f"record at t {records[-1]['t']} past the session's t {status_t}")
    if fresh and records and len(records) < last and records[0]["step"] != 0:
        problems.append(f"first record after a restart is step {records[0]['step']}, not 0")
    return problems


def record_levels(msg: dict[str, Any]) -> tuple[str, ...]:
    """The relaxable levels a telemetry record ran (its levels without the regularisation)."""
    levels = list(msg.get("levels") or [])
    if levels and levels[-1] == REGULARIZATION:
        levels.pop()
    return tuple(levels)


class LevelsWatch:
    """A step runs the stack of the version it reports: a message's levels (its step record's)
    are the relaxable levels of the record's ``stack_version`` (the stack that step ran; the
    message's ``version`` is the stack in force now, which an install may have moved on), as the
    ledger saw it. A message of a version the ledger does not know yet waits for
    :meth:`settle`."""

    def __init__(self, ledger: StackLedger, out: Violations) -> None:
        self.ledger, self.out = ledger, out
        self.checked = self.unknown = 0
        self._pending: list[dict[str, Any]] = []

    def see(self, msg: dict[str, Any]) -> None:
        version = msg.get("stack_version", msg.get("version"))
        if version is None or "levels" not in msg:
            return
        msg = {**msg, "version": version}
        if self.ledger.document(version) is None:
            self._pending.append({k: msg.get(k) for k in ("version", "step", "levels", "paused")})
            return
        self._judge(msg)

    def settle(self) -> None:
        """Judge the messages that waited; those of a version never seen stay unknown."""
        pending, self._pending = self._pending, []
        for msg in pending:
            if self.ledger.document(msg["version"]) is None:
                self.unknown += 1
            else:
                self._judge(msg)

    def _judge(self, msg: dict[str, Any]) -> None:
        version = msg["version"]
        doc = self.ledger.document(version)
        assert doc is not None
        self.checked += 1
        ran, shown = record_levels(msg), relaxable_names(doc)
        if ran != shown:
            prev = self.ledger.document(version - 1)
            lag = prev is not None and relaxable_names(prev) == ran
            self.out.add("steps run their version's stack",
                         f"step {msg.get('step')} v{version}: ran {list(ran)}, stack "
                         f"{list(shown)}{' (the previous version)' if lag else ''}"
                         f"{' (paused)' if msg.get('paused') else ''}")  # fmt: skip


def position_limited(doc: dict[str, Any]) -> bool:
    """The stack's hard level holds every joint in its range: an enabled
    ``joint_position_limit`` task over all joints at the robot's own limits, and a bounded
    acceleration (an enabled ``joint_acceleration_limit`` over all joints, or the solver's
    rate bound). The limit rows bound the *command* one step ahead; the velocity actuators
    follow it with a first-order lag, so a command that may jump (no acceleration bound)
    carries the joint past its limit by up to v·τ (τ ≈ inertia/kv: a few 1e-4 rad)."""
    tasks = [t for t in doc["levels"][0]["tasks"] if t.get("enabled", True)
             and t.get("joints") is None]  # fmt: skip
    position = any(t["type"] == "joint_position_limit" and t.get("lower") is None
                   and t.get("upper") is None for t in tasks)  # fmt: skip
    rate = doc["solver"].get("rate_bound") is not None or any(
        t["type"] == "joint_acceleration_limit" for t in tasks
    )
    return position and rate


class JointRangeWatch:
    """The largest joint-range excess [rad] of applied steps whose stack (the record's
    ``stack_version``) keeps every joint in its range. A stack with the limits disabled lets
    q leave the range legally; after the limits come back into force the watch waits until q
    is back within ``JOINT_LIMIT`` (the recovery is not a breach), as after a new session."""

    def __init__(self, ledger: StackLedger) -> None:
        self.ledger = ledger
        self.worst = 0.0
        self.steps = 0  # messages measured
        self._armed = False
        self._session: tuple[Any, Any] | None = None

    def see(self, msg: dict[str, Any]) -> None:
        session = (msg.get("generation"), msg.get("epoch"))
        version = msg.get("stack_version", msg.get("version"))
        excess = msg.get("joint_limit_violation")
        if session != self._session:
            self._session, self._armed = session, False
        doc = self.ledger.document(version) if version is not None else None
        if doc is None or excess is None or not position_limited(doc):
            self._armed = False
            return
        if not self._armed:
            self._armed = excess <= JOINT_LIMIT
        if self._armed and msg.get("ok"):
            self.steps += 1
            self.worst = max(self.worst, excess)


def check_applied(msg: dict[str, Any], out: Violations) -> None:
    """An applied command off the hard level by more than ``HARD_LEVEL_APPLIED`` while that
    level was not known infeasible (``hard_satisfiable`` false) breaks the hard rows."""
    v = msg.get("hard_violation")
    if msg.get("hard_satisfiable") is not False and v is not None and v > HARD_LEVEL_APPLIED:
        out.add("applied commands within the hard rows", f"step {msg.get('step')} "
                f"({msg.get('fallback')}, {msg.get('status')}): {v:.2e}")  # fmt: skip


def ws_windows(times: list[float], width: float = WS_WINDOW) -> list[float]:
    """Message rate [msg/s] in consecutive windows of ``width`` seconds from the first."""
    rates, k = [], 0
    if not times:
        return rates
    start = times[0]
    while start + width <= times[-1]:
        n = 0
        while k < len(times) and times[k] < start + width:
            n += 1
            k += 1
        rates.append(n / width)
        start += width
    return rates


@dataclass
class SoakFigures:
    """What a soak measured (see :func:`target_rows` for what each is held to)."""

    minutes: float
    requests: int
    codes: dict[int, int]
    errors_5xx: list[str]  # ≥ 500, and 429/503 without Retry-After or of another kind
    shed: int  # 429/503 with Retry-After (busy, too many solves)
    over_limit: list[tuple[str, float, float]]  # (label, seconds, its limit)
    health_latencies: list[float]  # [s]
    ws_times: list[float]  # [s] wall time of every WebSocket message
    step_gap_max: float  # [s]
    memory: list[tuple[float, float]]  # (s since start, RSS MB) of the server's processes
    memory_after: float  # [s] the reference sample's time
    memory_tolerance: float  # ± fraction of the reference
    stop_s: float
    stop_rc: int
    ports_free: bool
    hard: float  # max hard violation of applied (ok) commands seen
    joint: float  # max joint-range excess seen while the stack limits q [rad]
    clearance: float  # min tool distance while the safety level held [m]
    safe_periods: int
    applied: dict[str, dict[str, Any]]  # the server's tally by fallback
    violations: Violations
    checks: tuple[str, ...]  # the invariants checked (each gets a row)
    client_errors: list[str]
    actions: Counter[str] = field(default_factory=Counter)  # requests by label
    replies: Counter[tuple[str, int]] = field(default_factory=Counter)  # by (label, status)


@dataclass(frozen=True)
class Target:
    """One row of the table."""

    name: str
    measured: str
    target: str
    met: bool


def memory_figures(f: SoakFigures) -> tuple[float, float, float] | None:
    """(reference, lowest, highest) RSS [MB] from ``memory_after`` on, or None without a
    sample there."""
    later = [(s, m) for s, m in f.memory if s >= f.memory_after]
    if not later:
        return None
    ref = later[0][1]
    return ref, min(m for _, m in later), max(m for _, m in later)


def target_rows(f: SoakFigures) -> list[Target]:
    """The targets of the soak, each judged on ``f``."""
    rows: list[Target] = []
    n4 = sum(v for c, v in f.codes.items() if 400 <= c < 500)
    rows.append(Target("requests (2xx / 4xx / 5xx, shed)",
                       f"{f.requests} ({sum(v for c, v in f.codes.items() if c < 300)} / {n4} / "
                       f"{sum(v for c, v in f.codes.items() if c >= 500)}, {f.shed} shed)",
                       "0 5xx but shed 503/429 with Retry-After", not f.errors_5xx))  # fmt: skip
    worst = max(f.over_limit, key=lambda o: o[1] - o[2], default=None)
    rows.append(Target("requests past their limit + 1 s",
                       f"{len(f.over_limit)}" + (f" (worst {worst[0]}: {worst[1]:.2f} s, limit "
                                                 f"{worst[2]:g} s)" if worst else ""),
                       "0", not f.over_limit))  # fmt: skip
    h = f.health_latencies
    p99 = common.percentile(h, 99) if h else float("nan")
    rows.append(Target("GET /api/health p99 (max, probes)",
                       f"{p99 * 1e3:.1f} ms ({max(h, default=0) * 1e3:.0f} ms, {len(h)})",
                       f"≤ {HEALTH_P99_LIMIT * 1e3:.0f} ms",
                       bool(h) and p99 <= HEALTH_P99_LIMIT))  # fmt: skip
    windows = ws_windows(f.ws_times)
    span = f.ws_times[-1] - f.ws_times[0] if len(f.ws_times) > 1 else 0.0
    rows.append(Target("WebSocket msg/s, mean / worst 5 s window",
                       f"{len(f.ws_times) / span:.1f} / {min(windows):.1f}" if windows else "—",
                       f"≥ {WS_MIN_RATE:g}",
                       bool(windows) and min(windows) >= WS_MIN_RATE))  # fmt: skip
    rows.append(Target("longest gap between steps", f"{f.step_gap_max * 1e3:.1f} ms",
                       f"≤ {GAP_LIMIT * 1e3:.0f} ms", f.step_gap_max <= GAP_LIMIT))  # fmt: skip
    mem = memory_figures(f)
    tol = f.memory_tolerance
    rows.append(Target(f"RSS from {f.memory_after:g} s (reference: low – high)",
                       f"{mem[0]:.0f}: {mem[1]:.0f} – {mem[2]:.0f} MB" if mem else "no sample",
                       f"± {tol:.0%}", mem is not None and
                       (1 - tol) * mem[0] <= mem[1] and mem[2] <= (1 + tol) * mem[0]))  # fmt: skip
    stop_ok = f.stop_rc == 0 and f.stop_s <= STOP_LIMIT and f.ports_free
    rows.append(Target("Ctrl-C → exit", f"{f.stop_s:.2f} s, rc {f.stop_rc}, ports free "
                       f"{f.ports_free}", f"≤ {STOP_LIMIT:g} s, rc 0, ports free",
                       stop_ok))  # fmt: skip
    rows.append(Target("hard rows / joint range while limited (applied, seen)",
                       f"{f.hard:.1e} / {f.joint:.1e} rad", f"≤ {HARD_LIMIT:g} / {JOINT_LIMIT:g}",
                       f.hard <= HARD_LIMIT and f.joint <= JOINT_LIMIT))  # fmt: skip
    rows.append(Target("clearance while the safety level holds (stretches)",
                       f"{f.clearance:.4f} m ({f.safe_periods})", f"≥ {CLEARANCE}",
                       f.clearance >= CLEARANCE))  # fmt: skip
    rows += applied_rows(f.applied)
    for check in f.checks:
        n = f.violations.count(check)
        rows.append(Target(f"invariant: {check}", f"{n} broken", "0", n == 0))
    rows.append(Target("client errors (no reply, bad JSON)", f"{len(f.client_errors)}", "0",
                       not f.client_errors))  # fmt: skip
    return rows


APPLIED_LABELS = {"none": "solved", "hard_level": "hard-level fallback", "brake": "brake"}


def applied_rows(applied: dict[str, dict[str, Any]]) -> list[Target]:
    """One row per fallback from the server's tally of every step: count, max hard
    violation and misses (off a hard level not known infeasible); no tally is a miss."""
    if not applied:
        return [Target("applied commands (server tally)", "no tally", "a tally", False)]
    rows = []
    for kind, label in APPLIED_LABELS.items():
        f = applied.get(kind, {"steps": 0, "hard_violation_max": 0.0, "misses": 0})
        worst = f["hard_violation_max"]
        rows.append(Target(f"applied: {label} (steps / max hard violation / misses)",
                           f"{f['steps']} / {'—' if worst is None else f'{worst:.1e}'} / "
                           f"{f['misses']}", f"0 misses (≤ {HARD_LEVEL_APPLIED:g} unless "
                           "infeasible)", f["misses"] == 0))  # fmt: skip
    return rows


def write_targets(path: Path, rows: list[Target]) -> Path:
    """The table as CSV (name, measured, target, met)."""
    return common.write_csv(path, [{"name": r.name, "measured": r.measured,
                                    "target": r.target, "met": "met" if r.met else "missed"}
                                   for r in rows])  # fmt: skip


def format_targets(rows: list[Target]) -> str:
    return common.format_table(["", "measured", "target", ""],
                               [[r.name, r.measured, r.target, "met" if r.met else "MISSED"]
                                for r in rows])  # fmt: skip
