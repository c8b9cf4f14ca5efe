"""Fixtures: a fresh live session (running in real time) and a TestClient around it."""

from __future__ import annotations

import time
import warnings
from collections.abc import Iterator

import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from server.api import create_app
from server.live import LiveSession


@pytest.fixture
def live() -> Iterator[LiveSession]:
    session = LiveSession("dual_arm_assembly")
    try:
        yield session
    finally:
        session.stop()


@pytest.fixture
def client(live: LiveSession) -> Iterator[TestClient]:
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
