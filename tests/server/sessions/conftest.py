"""Session managers over the fake child (``fake_child.py``), stopped after each test."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from taskstack.server.sessions import Session, SessionManager

FAKE_CHILD = [sys.executable, str(Path(__file__).with_name("fake_child.py"))]
READY_TIMEOUT_S = 30.0  # [s] a loaded machine


def wait_ready(session: Session) -> None:
    """Block until ``session``'s child printed ``ready`` (or fail the test)."""
    assert session.ready.wait(READY_TIMEOUT_S), list(session.log)


def group_alive(pid: int) -> bool:
    """Some process of the process group ``pid`` still runs (zombies do not count)."""
    for status in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = status.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pid and fields[0] != "Z":  # state, ppid, pgrp
            return True
    return False


def wait_until(condition: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    """Poll ``condition`` until it holds or ``timeout_s`` passed; whether it held."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return condition()


@pytest.fixture
def make_manager() -> Iterator[Callable[..., SessionManager]]:
    """A factory of managers over the fake child; every manager is stopped at the end."""
    made: list[SessionManager] = []

    def make(limit: int = 2, idle_s: float = 60.0, command: list[str] | None = None):
        manager = SessionManager(command or FAKE_CHILD, limit=limit, idle_s=idle_s)
        made.append(manager)
        return manager

    yield make
    for manager in made:
        manager.stop_all()
