"""Many clients editing at once: every edit whole or not at all, the simulation keeps running.

10 clients × 100 edits (moves, level reorders, γ, enable/disable, parameters, and ~10 % invalid
edits) in parallel threads. At the end: the version grew by exactly the number of accepted
edits, no task was lost or duplicated, no relaxable level is empty, the loop process runs
exactly the document the API shows, and the simulated time advanced throughout.
"""

from __future__ import annotations

import random
import threading
import time
import warnings

from taskstack.presets import load_preset
from taskstack.server.live import LiveClient
from taskstack.server.live import protocol as p
from taskstack.stack import StackDocument

from tests.server.api.conftest import sim_advances

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

CLIENTS = 10
EDITS_PER_CLIENT = 100


def relaxable_tasks(doc: dict) -> list[str]:
    return [t["name"] for lv in doc["levels"][1:] for t in lv["tasks"]]


def one_edit(c: TestClient, rng: random.Random, names: list[str], n_levels: int):
    """One random edit; ``n_levels`` as last seen by this client (may be stale: then 422)."""
    kind = rng.random()
    if kind < 0.3:
        body = {"task": rng.choice(names), "level": rng.randint(1, n_levels)}
        return c.post("/api/stack/move", json=body)
    if kind < 0.45 and n_levels > 2:
        a, b = rng.sample(range(1, n_levels), 2)
        return c.post("/api/stack/levels/move", json={"from": a, "to": b})
    if kind < 0.6:
        k = rng.randint(1, n_levels - 1)
        gamma = rng.choice([None, rng.uniform(1.0, 1000.0)])
        return c.patch(f"/api/stack/levels/{k}", json={"gamma": gamma})
    if kind < 0.72:
        name = rng.choice(names)
        return c.patch(f"/api/stack/tasks/{name}", json={"enabled": rng.random() < 0.6})
    if kind < 0.9:
        end = [0.6 + rng.uniform(-0.05, 0.05), 0.2, 0.25 + rng.uniform(-0.05, 0.05)]
        body = {"parameters": {"end": end}}
        return c.patch("/api/stack/tasks/left_path", json=body)
    bad = rng.choice(
        [
            ("patch", "/api/stack/levels/1", {"gamma": -1}),
            ("patch", "/api/stack/tasks/nope", {"enabled": True}),
            ("post", "/api/stack/move", {"task": "left_path", "level": 99}),
            ("patch", "/api/stack/tasks/left_path", {"parameters": {"gain": "x"}}),
        ]
    )
    return getattr(c, bad[0])(bad[1], json=bad[2])


def test_concurrent_edits_consistent_and_live(live: LiveClient):
    app_client = TestClient(
        __import__("taskstack.server.api", fromlist=["create_app"]).create_app(live=live)
    )
    start = app_client.get("/api/stack").json()
    names = relaxable_tasks(start["document"])
    hard = start["document"]["levels"][0]
    all_names = sorted(t["name"] for lv in start["document"]["levels"] for t in lv["tasks"])
    t_start = live.status().t
    codes: list[int] = []
    lock = threading.Lock()
    errors: list[BaseException] = []

    def client_thread(seed: int) -> None:
        rng = random.Random(seed)
        c = TestClient(app_client.app)
        n_levels = len(start["document"]["levels"])
        try:
            for _ in range(EDITS_PER_CLIENT):
                r = one_edit(c, rng, names, n_levels)
                if r.status_code == 200:
                    n_levels = len(r.json()["document"]["levels"])
                with lock:
                    codes.append(r.status_code)
        except BaseException as err:  # pragma: no cover - reported below
            errors.append(err)

    t0 = time.perf_counter()
    threads = [threading.Thread(target=client_thread, args=(s,)) for s in range(CLIENTS)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(120)
    elapsed = time.perf_counter() - t0
    assert not errors, errors[:3]
    assert len(codes) == CLIENTS * EDITS_PER_CLIENT
    assert set(codes) <= {200, 404, 422}, sorted(set(codes))
    accepted = codes.count(200)
    final = app_client.get("/api/stack").json()
    print(
        f"\nconcurrency: {len(codes)} edits by {CLIENTS} clients in {elapsed:.1f} s "
        f"({len(codes) / elapsed:.0f}/s), {accepted} accepted, {len(codes) - accepted} rejected; "
        f"sim t {t_start:.2f} → {live.status().t:.2f} s in {elapsed:.1f} s of wall time, "
        f"solve failures {live.status().failures}"
    )
    # every accepted edit counted exactly once, no lost update
    assert final["version"] == start["version"] + accepted
    doc = final["document"]
    StackDocument.parse(doc, load_preset("dual_arm_assembly").make_robot())
    assert sorted(t["name"] for lv in doc["levels"] for t in lv["tasks"]) == all_names
    assert doc["levels"][0] == hard
    assert all(lv["tasks"] for lv in doc["levels"][1:])
    assert set(final["disabled"]) <= set(all_names)
    # the loop runs exactly this document, at this version
    running = live.call(p.GetStack)
    assert running.version == final["version"]
    assert running.document.model_dump(mode="json") == doc
    assert live.status().t > t_start + 0.5  # it kept running during the edits
    assert sim_advances(app_client)
