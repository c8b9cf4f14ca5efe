"""Fixtures: one live loop process for the module, a fresh preset per test, a TestClient."""

from __future__ import annotations

import time
import warnings
from collections.abc import Iterator

import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from taskstack.server.api import create_app
from taskstack.server.live import LiveClient

PRESET = "dual_arm_assembly"


@pytest.fixture(scope="module")
def loop() -> Iterator[LiveClient]:
    """The loop process (started once per module: it loads models for ~2 s)."""
    live = LiveClient(PRESET, allow_stall=True)
    try:
        yield live
    finally:
        live.stop()


@pytest.fixture
def live(loop: LiveClient) -> LiveClient:
    """The loop, back at a fresh copy of the preset (stack, state, no ghost) and running."""
    loop.load_preset(PRESET)
    loop.resume()
    return loop


@pytest.fixture
def client(live: LiveClient) -> Iterator[TestClient]:
    with TestClient(create_app(live=live, viser_url="http://127.0.0.1:8080")) as c:
        yield c


def wait_for(predicate, timeout: float = 5.0, period: float = 0.02) -> bool:
    """Poll ``predicate`` until true or ``timeout`` [s]."""
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        if predicate():
            return True
        time.sleep(period)
    return predicate()


def sim_advances(client: TestClient, dt: float = 0.1) -> bool:
    """The simulation's time grows (it was not stopped by whatever came before)."""
    t0 = client.get("/api/health").json()["t"]
    return wait_for(lambda: client.get("/api/health").json()["t"] >= t0 + dt)
