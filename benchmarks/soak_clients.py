"""The soak's HTTP clients: the request tally, the live-edit clients and the session driver.

Every request goes through :class:`Api`, which times it against its documented limit, sorts
its status (5xx, shed 503/429 with ``Retry-After``) and feeds each reply to the checkers of
:mod:`.soak_checks` (stack ledger, versions per client). Editors send valid and invalid edits
of the stack and solver; each invalid one is a probe sent alone (:class:`Gate`), so that the
stack before and after it must be the same. One session driver switches presets, round-trips
the experiment, resets, pauses, steps, changes the speed and drives the ghost.
"""

from __future__ import annotations

import random
import threading
import time
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from typing import Any

import httpx
from taskstack.benchmarks import soak_checks as checks
from taskstack.presets import load_preset
from taskstack.server.live.client import COMMAND_TIMEOUT, PRESET_TIMEOUT
from taskstack.server.live.loop import STEP_CALL_BUDGET

READ = 0.0  # [s] GETs answered from the last telemetry: no documented wait of their own
COMMAND = COMMAND_TIMEOUT  # an edit or a simulation command waits this long for the loop
STEP = COMMAND_TIMEOUT + STEP_CALL_BUDGET
SESSION = PRESET_TIMEOUT  # a preset, an experiment or the ghost loads models
TELEMETRY_LAST = 2_000  # records read after a restart (GET /api/telemetry's maximum)
FRESH_WAIT = 0.5  # [s] after a restart, before reading the new session's records


@dataclass
class Tally:
    """Every reply: status counts, 5xx (shed apart), requests past their limit + 1 s."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    codes: Counter[int] = field(default_factory=Counter)
    actions: Counter[str] = field(default_factory=Counter)
    by_label: Counter[tuple[str, int]] = field(default_factory=Counter)
    errors_5xx: list[str] = field(default_factory=list)
    shed: int = 0
    over_limit: list[tuple[str, float, float]] = field(default_factory=list)
    client_errors: list[str] = field(default_factory=list)

    def add(self, label: str, status: int, seconds: float, limit: float, kind: str,
            retry_after: bool, text: str = "") -> None:  # fmt: skip
        with self.lock:
            self.codes[status] += 1
            self.actions[label] += 1
            self.by_label[label, status] += 1
            if seconds > limit + checks.OVER_LIMIT_SLACK:
                self.over_limit.append((label, seconds, limit))
            if status in (429, 503) and retry_after and kind in checks.SHED_KINDS:
                self.shed += 1
            elif status >= 500 or status == 429:
                self.errors_5xx.append(f"{label} → {status} {kind}: {text[:160]}")

    def failed(self, label: str, error: str) -> None:
        with self.lock:
            self.client_errors.append(f"{label}: {error}"[:300])


class Gate:
    """Many requests at once (shared), or one probe alone (exclusive)."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._shared = 0
        self._exclusive = False

    @contextmanager
    def shared(self) -> Iterator[None]:
        with self._cond:
            self._cond.wait_for(lambda: not self._exclusive)
            self._shared += 1
        try:
            yield
        finally:
            with self._cond:
                self._shared -= 1
                self._cond.notify_all()

    @contextmanager
    def exclusive(self) -> Iterator[None]:
        with self._cond:
            self._cond.wait_for(lambda: not self._exclusive)
            self._exclusive = True
            self._cond.wait_for(lambda: self._shared == 0)
        try:
            yield
        finally:
            with self._cond:
                self._exclusive = False
                self._cond.notify_all()


@dataclass
class Shared:
    """What every client of one soak shares."""

    api: str
    end: float  # perf_counter time the clients stop at
    tally: Tally
    violations: checks.Violations
    ledger: checks.StackLedger
    marks: checks.SessionMarks
    gate: Gate
    options: dict[str, list[str]]  # GET /api/solver/options
    presets: list[str]  # GET /api/presets
    robots: dict[str, dict[str, Any]] = field(default_factory=dict)  # a stack seen per robot


def error_kind(r: httpx.Response) -> str:
    """The ``type`` of an error reply's first detail ("" when there is none)."""
    try:
        detail = r.json().get("detail") or [{}]
        return str(detail[0].get("type", ""))
    except (ValueError, AttributeError, IndexError, TypeError):
        return ""


class Api:
    """One client's connection: timed requests, each reply checked (see the module docstring)."""

    def __init__(self, shared: Shared, name: str, timeout: float = 60.0) -> None:
        self.shared, self.name = shared, name
        self.http = httpx.Client(base_url=shared.api, timeout=timeout)
        self.versions = checks.VersionWatch(name, shared.violations)

    def close(self) -> None:
        self.http.close()

    def call(self, label: str, method: str, path: str, limit: float,
             **kw: Any) -> httpx.Response | None:  # fmt: skip
        t0 = time.perf_counter()
        try:
            r = self.http.request(method, path, **kw)
        except httpx.HTTPError as err:
            self.shared.tally.failed(f"{self.name} {label}", f"{type(err).__name__}: {err}")
            return None
        dt = time.perf_counter() - t0
        kind = error_kind(r) if r.status_code >= 400 else ""
        self.shared.tally.add(label, r.status_code, dt, limit, kind,
                              "retry-after" in r.headers, r.text)  # fmt: skip
        if r.status_code < 300:
            self._observe(label, r)
        return r

    def _observe(self, label: str, r: httpx.Response) -> None:
        try:
            body = r.json()
        except ValueError:
            self.shared.tally.failed(f"{self.name} {label}", "reply is not JSON")
            return
        if not isinstance(body, dict):
            return
        version = body.get("version")
        if isinstance(version, int):
            self.versions.see(version, label)
            if "document" in body:
                self.shared.ledger.observe(version, body["document"], f"{self.name} {label}")
            elif "method" in body and "ts" in body:
                self.shared.ledger.observe_solver(version, body, f"{self.name} {label}")

    def stack(self) -> dict[str, Any] | None:
        r = self.call("GET stack", "GET", "/api/stack", READ)
        if r is None or r.status_code != 200:
            return None
        view = r.json()
        self.shared.robots[view["document"]["robot"]] = view["document"]
        return view

    def check_telemetry(self, *, fresh: bool, robot: str = "main", last: int = 100) -> None:
        """Read the records and hold them to :func:`soak_checks.check_records` (on a fresh
        session, against the simulated time of a health read after them)."""
        r = self.call("GET telemetry", "GET", "/api/telemetry", READ,
                      params={"last": last, "robot": robot})  # fmt: skip
        if r is None or r.status_code != 200:
            return
        status_t = None
        if fresh:
            h = self.call("GET health", "GET", "/api/health", READ)
            status_t = h.json()["t"] if h is not None and h.status_code == 200 else None
        for problem in checks.check_records(r.json()["records"], last=last, fresh=fresh,
                                            status_t=status_t):  # fmt: skip
            self.shared.violations.add("telemetry of one session", f"{robot}: {problem}")


# --------------------------------------------------------------------- editors
def _tasks(doc: dict[str, Any], *, relaxable: bool) -> list[dict[str, Any]]:
    levels = doc["levels"][1:] if relaxable else doc["levels"]
    return [t for lv in levels for t in lv["tasks"]]


Request = tuple[str, str, str, Any]  # (label, HTTP method, path, JSON body)


def valid_edit(rng: random.Random, doc: dict[str, Any], options: dict[str, list[str]]) -> Request:
    """One random valid edit of ``doc``: (label, HTTP method, path, JSON body)."""
    n = len(doc["levels"])
    soft = _tasks(doc, relaxable=True)
    k = rng.randrange(1, n) if n > 1 else 1
    pick = rng.random()
    if pick < 0.12 and soft:
        return "move task", "POST", "/api/stack/move", {"task": rng.choice(soft)["name"],
                                                        "level": rng.randint(1, n)}  # fmt: skip
    if pick < 0.18 and n > 2:
        a, b = rng.sample(range(1, n), 2)
        return "move level", "POST", "/api/stack/levels/move", {"from": a, "to": b}
    if pick < 0.24:
        body = {"index": rng.randint(1, n), "name": f"soak{rng.randrange(10**6)}"}
        return "add level", "POST", "/api/stack/levels", body
    if pick < 0.28 and n > 1:
        body = {"name": f"r{rng.randrange(10**6)}"}
        return "rename level", "PATCH", f"/api/stack/levels/{k}", body
    if pick < 0.32 and n > 2:
        empty = [i for i in range(1, n) if not doc["levels"][i]["tasks"]]
        i = rng.choice(empty) if empty and rng.random() < 0.8 else k
        return "remove level", "DELETE", f"/api/stack/levels/{i}", None
    if pick < 0.42 and n > 1:
        gamma = rng.choice([None, round(10 ** rng.uniform(0, 3), 3)])
        return "gamma", "PATCH", f"/api/stack/levels/{k}", {"gamma": gamma}
    if pick < 0.54:
        task = rng.choice(_tasks(doc, relaxable=rng.random() < 0.7) or _tasks(doc, relaxable=False))
        body = {"enabled": rng.random() < 0.7}
        return "enable task", "PATCH", f"/api/stack/tasks/{task['name']}", body
    if pick < 0.68:
        body: dict[str, Any] = {"method": rng.choice(options["methods"]),
                                "regularization": rng.choice(options["regularizations"]),
                                "qp_backend": rng.choice(options["qp_backends"])}  # fmt: skip
        extra = rng.random()
        if extra < 0.2:
            body["gamma"] = round(10 ** rng.uniform(0, 2), 3)
        elif extra < 0.35:
            body["rate_bound"] = rng.choice([None, round(rng.uniform(5.0, 50.0), 2)])
        elif extra < 0.45:
            body["ts"] = rng.choice([0.005, 0.01])
        return "solver", "PUT", "/api/solver", body
    reach = [t for t in soft if t["type"] == "frame_position"]
    if pick < 0.8 and reach:
        task = rng.choice(reach)
        point = [round(x + rng.uniform(-0.1, 0.1), 4) for x in task["target"]]
        return "target", "PUT", f"/api/targets/{task['name']}", {"target": point}
    copies = [t for t in soft if t["name"].startswith("soakcopy")]
    if pick < 0.88 and copies:
        return "remove task", "DELETE", f"/api/stack/tasks/{rng.choice(copies)['name']}", None
    if pick < 0.94 and soft and n > 1:
        task = dict(rng.choice([t for t in soft if not t["name"].startswith("soakcopy")] or soft))
        task["name"] = f"soakcopy{rng.randrange(10**6)}"
        return "add task", "POST", "/api/stack/tasks", {"level": k, "task": task}
    return "put stack", "PUT", "/api/stack", doc


def invalid_edit(rng: random.Random, doc: dict[str, Any]) -> Request:
    """One edit the API must refuse (its body JSON, or raw bytes)."""
    n = len(doc["levels"])
    name = doc["levels"][-1]["name"]
    task = rng.choice(_tasks(doc, relaxable=False))["name"]
    bad: list[tuple[str, str, Any]] = [
        ("PATCH", "/api/stack/levels/1", {"gamma": -1}),
        ("PATCH", "/api/stack/levels/0", {"gamma": 10.0}),
        ("PATCH", f"/api/stack/levels/{n + 3}", {"gamma": 10.0}),
        ("PATCH", "/api/stack/levels/1", {"name": name} if n > 2 else {"gamma": 0}),
        ("DELETE", "/api/stack/levels/0", None),
        ("POST", "/api/stack/levels", {"index": 0}),
        ("PATCH", "/api/stack/tasks/soak-nope", {"enabled": True}),
        ("PATCH", f"/api/stack/tasks/{task}", {"parameters": {"type": "nope"}}),
        ("POST", "/api/stack/move", {"task": task, "level": n + 5}),
        ("POST", "/api/stack/levels/move", {"from": 0, "to": 1}),
        ("PUT", "/api/solver", {"ts": 2.0}),
        ("PUT", "/api/solver", {"rate_bound": -1.0}),
        ("PUT", "/api/solver", {"method": "nope"}),
        ("PUT", "/api/solver", {"gamma": 0}),
        ("PUT", "/api/targets/soak-nope", {"target": [0.1, 0.2, 0.3]}),
        ("PUT", f"/api/targets/{task}", {"target": [0.1, 0.2]}),
        ("PUT", "/api/stack", {"levels": []}),
        ("PUT", "/api/stack", b'{"levels": ['),
        ("POST", "/api/stack/tasks", {"level": 1, "task": {"name": task, "type": "nope"}}),
    ]
    method, path, body = rng.choice(bad)
    return "invalid edit", method, path, body


def editor(shared: Shared, seed: int) -> None:
    """Valid edits (shared with the other clients) and invalid ones (each alone, the stack
    read before and after: a refused edit changes nothing)."""
    rng = random.Random(seed)
    api = Api(shared, f"editor{seed}")
    try:
        while time.perf_counter() < shared.end:
            view = api.stack()
            if view is None:
                time.sleep(0.2)
                continue
            doc = view["document"]
            if rng.random() < 0.25:
                _probe(api, rng)
            elif rng.random() < 0.1:
                api.check_telemetry(fresh=False)
                api.call("GET solver", "GET", "/api/solver", READ)
            else:
                label, method, path, body = valid_edit(rng, doc, shared.options)
                with shared.gate.shared():
                    r = api.call(label, method, path, COMMAND, json=body)
                if r is not None and r.status_code < 300:
                    api.stack()  # the version it made, as GET /api/stack shows it
            time.sleep(rng.uniform(0.0, 0.05))
    finally:
        api.close()


def _probe(api: Api, rng: random.Random) -> None:
    with api.shared.gate.exclusive():  # made from the stack it is sent to
        before = api.stack()
        if before is None:
            return
        doc = before["document"]
        foreign = [d for robot, d in list(api.shared.robots.items()) if robot != doc["robot"]]
        if foreign and rng.random() < 0.1:  # another robot's stack (a page left open)
            label, method, path, body = "invalid edit", "PUT", "/api/stack", rng.choice(foreign)
        else:
            label, method, path, body = invalid_edit(rng, doc)
        kw: dict[str, Any] = ({"content": body, "headers": {"content-type": "application/json"}}
                              if isinstance(body, bytes) else {"json": body})  # fmt: skip
        r = api.call(label, method, path, COMMAND, **kw)
        after = api.stack()
    if r is None or before is None or after is None:
        return
    if r.status_code < 400:
        api.shared.violations.add("invalid edits refused", f"{method} {path} {body!r:.80} → "
                                  f"{r.status_code}")  # fmt: skip
    elif not before["timeline"] and _state(before) != _state(after):
        api.shared.violations.add("a refused edit changes nothing", f"{method} {path}: "
                                  f"v{before['version']} → v{after['version']}")  # fmt: skip


def _state(view: dict[str, Any]) -> tuple[int, str]:
    return view["version"], checks.canonical(view["document"])


# --------------------------------------------------------------------- the session driver
def driver(shared: Shared, seed: int, preset_every: float) -> None:
    """Every preset in turn; between switches the experiment round trip, resets, pause /
    step / resume, speed changes and the ghost (set, sync, its telemetry, delete)."""
    rng = random.Random(seed)
    api = Api(shared, "driver")
    presets = list(shared.presets)
    rng.shuffle(presets)
    next_switch, k = time.perf_counter() + preset_every, 0
    try:
        while time.perf_counter() < shared.end:
            if time.perf_counter() >= next_switch:
                name = presets[k % len(presets)]
                k += 1
                next_switch = time.perf_counter() + preset_every
                if load_preset(name).timeline:
                    _timeline_reset(api, name)
                else:
                    _restart(api, "preset", "POST", "/api/session/preset", SESSION,
                             json={"name": name})  # fmt: skip
            else:
                _session_action(api, rng)
            time.sleep(rng.uniform(0.2, 1.0))
    finally:
        api.close()


def _restart(api: Api, label: str, method: str, path: str, limit: float, *,
             alone: bool = False, **kw: Any) -> httpx.Response | None:  # fmt: skip
    """A request that restarts the session: marked for the WebSocket's monotone check, then
    the new session's records read (no record of the old one, step 0 first). ``alone``: the
    caller holds the gate exclusively."""
    token = api.shared.marks.begin(time.perf_counter())
    try:
        with nullcontext() if alone else api.shared.gate.shared():
            r = api.call(label, method, path, limit, **kw)
    finally:
        api.shared.marks.end(token, time.perf_counter())
    if r is not None and r.status_code == 200:
        time.sleep(FRESH_WAIT)
        api.check_telemetry(fresh=True, last=TELEMETRY_LAST)
    return r


def _timeline_reset(api: Api, name: str) -> None:
    """Load a preset with a timeline and, alone, reset it mid-timeline: the stack in force
    is then the first segment's, at a version of its own."""
    with api.shared.gate.exclusive():
        r = _restart(api, "preset", "POST", "/api/session/preset", SESSION, alone=True,
                     json={"name": name})  # fmt: skip
        timeline = load_preset(name).timeline
        if r is None or r.status_code != 200 or len(timeline) < 2:
            return
        deadline = time.perf_counter() + 10.0
        while time.perf_counter() < deadline:  # into the second segment
            h = api.call("GET health", "GET", "/api/health", READ)
            if h is None or h.status_code != 200 or h.json()["t"] > timeline[1].t_start + 0.05:
                break
            time.sleep(0.1)
        before = api.stack()
        reset = _restart(api, "reset", "POST", "/api/sim/reset", COMMAND, alone=True)
        after = api.stack()
    if reset is None or reset.status_code != 200 or before is None or after is None:
        return
    want = tuple(level.name for level in timeline[0].levels)
    shown = checks.relaxable_names(after["document"])
    if shown != want:
        api.shared.violations.add("a reset restores the timeline's start",
                                  f"{name}: v{before['version']} → v{after['version']}, "
                                  f"levels {list(shown)}, not {list(want)}")  # fmt: skip


def _session_action(api: Api, rng: random.Random) -> None:
    pick = rng.random()
    shared = api.shared
    if pick < 0.15:
        _restart(api, "reset", "POST", "/api/sim/reset", COMMAND)
    elif pick < 0.3:
        _experiment_round_trip(api)
    elif pick < 0.45:
        _pause_step_resume(api, rng)
    elif pick < 0.6:
        factor = rng.choice([0.5, 2.0, 0.0, 1.5])
        api.call("speed", "PUT", "/api/sim/speed", COMMAND, json={"factor": factor})
        time.sleep(rng.uniform(0.5, 2.0))
        api.call("speed", "PUT", "/api/sim/speed", COMMAND, json={"factor": 1.0})
        bad = rng.choice([{"factor": -1.0}, {"factor": 1000.0}, {"speed": 1.0}])
        r = api.call("invalid speed", "PUT", "/api/sim/speed", COMMAND, json=bad)
        if r is not None and r.status_code < 400:
            shared.violations.add("invalid edits refused", f"speed {bad} → {r.status_code}")
    elif pick < 0.8:
        ghost = {"method": rng.choice(shared.options["methods"]),
                 "regularization": rng.choice(shared.options["regularizations"])}  # fmt: skip
        api.call("ghost set", "PUT", "/api/ghost", SESSION, json=ghost)
        time.sleep(rng.uniform(0.3, 1.5))
        api.call("ghost sync", "POST", "/api/ghost/sync", COMMAND)
        api.check_telemetry(fresh=False, robot="ghost")
        api.call("GET lp", "GET", "/api/lp", COMMAND, params={"robot": "ghost"})
        api.call("ghost delete", "DELETE", "/api/ghost", SESSION)
        api.call("GET ghost", "GET", "/api/ghost", READ)
    elif pick < 0.9:
        r = api.call("invalid preset", "POST", "/api/session/preset", SESSION,
                     json={"name": "soak-nope"})  # fmt: skip
        if r is not None and r.status_code != 404:
            shared.violations.add("invalid edits refused", f"preset soak-nope → {r.status_code}")
    else:
        api.call("GET presets", "GET", "/api/presets", READ)
        api.call("GET lp", "GET", "/api/lp", COMMAND)
        api.check_telemetry(fresh=False, last=TELEMETRY_LAST)


def _experiment_round_trip(api: Api) -> None:
    """GET then PUT /api/experiment, alone: the session it loads exports the same experiment."""
    with api.shared.gate.exclusive():
        r = api.call("GET experiment", "GET", "/api/experiment", COMMAND)
        if r is None or r.status_code != 200:
            return
        first = r.json()
        put = _restart(api, "PUT experiment", "PUT", "/api/experiment", SESSION, alone=True,
                       json=first)  # fmt: skip
        if put is None or put.status_code != 200:
            return
        again = api.call("GET experiment", "GET", "/api/experiment", COMMAND)
    if again is None or again.status_code != 200:
        return
    second = again.json()
    if checks.canonical(second) != checks.canonical(first):
        diff = sorted(k for k in set(first) | set(second) if first.get(k) != second.get(k))
        api.shared.violations.add("experiment round trip", f"{first.get('name')}: {diff}")


def _pause_step_resume(api: Api, rng: random.Random) -> None:
    """Pause, step ``n``: the step count grows by 1 … n (fewer when the steps take > 1 s)."""
    pause = api.call("pause", "POST", "/api/sim/pause", COMMAND)
    n = rng.randint(1, 50)
    step = api.call("step", "POST", "/api/sim/step", STEP, json={"n": n})
    if pause is not None and step is not None and pause.status_code == step.status_code == 200:
        grew = step.json()["step"] - pause.json()["step"]
        if not 1 <= grew <= n and step.json()["generation"] == pause.json()["generation"]:
            api.shared.violations.add("sim steps as asked", f"step n={n}: grew by {grew}")
    api.call("resume", "POST", "/api/sim/resume", COMMAND)
