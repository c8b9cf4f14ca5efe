"""SessionManager over a fake child: spawn, limit, idle stop, failed start, shutdown."""

from __future__ import annotations

import time

import pytest
from taskstack.server.sessions import SessionsFull
from taskstack.server.sessions.manager import UNCLAIMED_S

from tests.server.sessions.conftest import FAKE_CHILD, group_alive, wait_ready, wait_until


def test_a_session_learns_its_ports_from_the_childs_lines(make_manager) -> None:
    """The child's ``Taskstack API`` and ``Viser scene`` lines give the session its ports."""
    manager = make_manager()
    session = manager.create()
    wait_ready(session)
    assert session.api_port is not None and session.api_port > 0
    assert session.viser_port == session.api_port  # the fake serves both on one port
    assert manager.get(session.id) is session
    assert manager.active() == 1


def test_sessions_beyond_the_limit_are_refused(make_manager) -> None:
    """The limit+1-th session raises SessionsFull; a stopped one frees its place."""
    manager = make_manager(limit=2)
    first, second = manager.create(), manager.create()
    assert first.id != second.id
    with pytest.raises(SessionsFull, match="all 2 sessions"):
        manager.create()
    manager.stop(first.id)
    assert manager.get(first.id) is None
    assert manager.create().id not in (first.id, second.id)


def test_an_idle_session_is_stopped_and_an_open_socket_keeps_it(make_manager) -> None:
    """reap_idle stops a session idle past idle_s, not one with an open WebSocket."""
    manager = make_manager(idle_s=5.0)
    idle, watched = manager.create(), manager.create()
    wait_ready(idle)
    wait_ready(watched)
    watched.open_sockets = 1
    later = time.monotonic() + 6.0
    assert manager.reap_idle(now=later) == [idle.id]
    assert manager.get(idle.id) is None and manager.get(watched.id) is watched
    assert wait_until(lambda: not group_alive(idle.proc.pid))
    watched.open_sockets = 0
    assert manager.reap_idle(now=later) == [watched.id]


def test_the_reaper_thread_stops_idle_sessions(make_manager) -> None:
    """With the reaper running, a session without activity is gone after idle_s."""
    manager = make_manager(idle_s=0.5)
    manager.start_reaper()
    session = manager.create()
    wait_ready(session)
    assert wait_until(lambda: manager.get(session.id) is None, timeout_s=10.0)
    assert wait_until(lambda: not group_alive(session.proc.pid))


def test_a_child_that_does_not_start_says_why(make_manager) -> None:
    """A child that exits before ``ready`` leaves its exit code and output in ``failed``."""
    manager = make_manager(command=[*FAKE_CHILD, "fail"])
    session = manager.create()
    assert wait_until(lambda: session.failed is not None, timeout_s=30.0)
    assert "exited (3)" in session.failed and "fake failure" in session.failed
    assert manager.get(session.id) is None and manager.active() == 0


def test_stop_all_leaves_no_process_and_refuses_new_sessions(make_manager) -> None:
    """After stop_all every child's process group is gone and create raises SessionsFull."""
    manager = make_manager(limit=3)
    sessions = [manager.create() for _ in range(3)]
    for s in sessions:
        wait_ready(s)
    manager.stop_all()
    for s in sessions:
        assert s.proc.poll() is not None
        assert not group_alive(s.proc.pid)
    with pytest.raises(SessionsFull):
        manager.create()


def test_a_session_nobody_opened_stops_before_the_idle_timeout(make_manager) -> None:
    """An unclaimed session (no request through the front) is stopped after UNCLAIMED_S even
    with a long idle timeout; a claimed one waits for the idle timeout."""
    manager = make_manager(idle_s=600.0)
    unclaimed, claimed = manager.create(), manager.create()
    claimed.claimed = True
    assert manager.reap_idle(now=time.monotonic() + UNCLAIMED_S + 1.0) == [unclaimed.id]
    assert manager.get(claimed.id) is claimed
