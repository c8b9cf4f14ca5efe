"""The sessions front over fake children: assignment, the full page, REST and WS proxying."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect
from taskstack.server.sessions import SessionManager, create_front
from taskstack.server.sessions.front import COOKIE
from taskstack.server.sessions.proxy import WS_GONE

from tests.server.sessions.conftest import wait_ready


@pytest.fixture
def manager(make_manager) -> SessionManager:
    """A manager of up to two fake children."""
    return make_manager(limit=2, idle_s=60.0)


@pytest.fixture
def browsers(manager: SessionManager) -> Iterator[tuple[TestClient, TestClient]]:
    """Two clients of one front, each with its own cookies (two browsers)."""
    app = create_front(manager)
    with TestClient(app, follow_redirects=False) as a, TestClient(app, follow_redirects=False) as b:
        yield a, b


def visit(client: TestClient, manager: SessionManager, query: str = "") -> str:
    """Open ``/`` as a browser does; the session id it is sent to (its child ready)."""
    r = client.get("/" + query)
    assert r.status_code == 303, r.text
    location = r.headers["location"]
    assert location.startswith("s/") and not location.startswith("/")  # relative: any prefix
    sid = location.split("/")[1]
    assert client.cookies.get(COOKIE) == sid
    session = manager.get(sid)
    assert session is not None
    wait_ready(session)
    return sid


def test_each_browser_gets_its_own_session_and_keeps_it(browsers, manager) -> None:
    """Two browsers get two sessions; a browser that comes back gets its own again."""
    a, b = browsers
    sid_a, sid_b = visit(a, manager), visit(b, manager)
    assert sid_a != sid_b
    assert visit(a, manager) == sid_a
    assert manager.active() == 2
    assert a.get("/api/sessions").json() == {"limit": 2, "active": 2, "idle_timeout_s": 60.0}


def test_the_query_goes_along_with_the_redirect(browsers, manager) -> None:
    """A shared link's query reaches the session's page (``/?x=1`` → ``s/{id}/?x=1``)."""
    a, _ = browsers
    visit(a, manager)
    assert a.get("/?share=abc").headers["location"].endswith("/?share=abc")


def test_over_the_limit_the_page_says_all_sessions_are_in_use(make_manager) -> None:
    """With one session taken, a second browser gets 503, Retry-After and a page that says so."""
    manager = make_manager(limit=1, idle_s=30.0)
    app = create_front(manager)
    with TestClient(app, follow_redirects=False) as a, TestClient(app, follow_redirects=False) as b:
        visit(a, manager)
        r = b.get("/")
        assert r.status_code == 503
        assert r.headers["retry-after"] == "30"
        assert r.headers["content-type"].startswith("text/html")
        assert "All 1 sessions are in use" in r.text
        assert COOKIE not in b.cookies


def test_rest_calls_reach_only_their_own_session(browsers, manager) -> None:
    """A PUT through one session's path changes its child's state, not the other's."""
    a, b = browsers
    sid_a, sid_b = visit(a, manager), visit(b, manager)
    doc = {"levels": [{"name": "mine"}]}
    assert a.put(f"/s/{sid_a}/api/stack", json=doc).json() == doc
    assert a.get(f"/s/{sid_a}/api/stack").json() == doc
    assert b.get(f"/s/{sid_b}/api/stack").json() == {"levels": []}


def test_the_proxy_passes_path_query_and_headers(browsers, manager) -> None:
    """The child sees the path after ``/s/{id}`` and the query; its headers come back."""
    a, _ = browsers
    sid = visit(a, manager)
    r = a.get(f"/s/{sid}/echo/deep/a%2Fb?x=1&y=two")
    assert r.status_code == 200
    assert r.text == "/echo/deep/a%2Fb?x=1&y=two"  # an escaped slash stays one segment
    assert r.headers["x-fake"] == "1"


def test_a_childs_redirect_to_itself_becomes_relative(browsers, manager) -> None:
    """``Location: http://127.0.0.1:{child}/api/stack`` reaches the client relative to its
    URL under the session, never naming the child's port."""
    a, _ = browsers
    sid = visit(a, manager)
    r = a.get(f"/s/{sid}/deep/redirect")
    assert r.status_code == 307 and r.headers["location"] == "../api/stack"


def test_a_head_request_starts_no_session(browsers, manager) -> None:
    """``HEAD /`` (a balancer's health check) answers 200 and starts no child."""
    a, _ = browsers
    assert a.head("/").status_code == 200
    assert manager.active() == 0


def test_websockets_are_relayed_both_ways_with_the_subprotocol(browsers, manager) -> None:
    """``ws/telemetry`` relays text; ``viser`` gets the child's ``viser-v…`` subprotocol and
    relays bytes; an open socket keeps the session from being idle."""
    a, _ = browsers
    sid = visit(a, manager)
    with a.websocket_connect(f"/s/{sid}/ws/telemetry") as ws:
        assert ws.receive_json() == {"type": "telemetry"}
        ws.send_text("ping")
        assert ws.receive_text() == "ping"
        assert manager.get(sid).open_sockets == 1
    with a.websocket_connect(f"/s/{sid}/viser", subprotocols=["viser-v9"]) as ws:
        assert ws.accepted_subprotocol == "viser-v9"
        ws.send_bytes(b"\x00\x01")
        assert ws.receive_bytes() == b"\x00\x01"


def test_an_unknown_session_is_told_apart_by_what_asks(browsers, manager) -> None:
    """Unknown id: the API answers 404 with a message, the page goes back to ``/`` (a new
    session), a WebSocket is closed with 4404."""
    a, _ = browsers
    r = a.get("/s/nosuch/api/stack")
    assert r.status_code == 404 and "no session 'nosuch'" in r.json()["message"]
    r = a.get("/s/nosuch/?scene=0")
    assert r.status_code == 303 and r.headers["location"] == "../../?scene=0"
    with (
        pytest.raises(WebSocketDisconnect) as closed,
        a.websocket_connect("/s/nosuch/ws/telemetry"),
    ):
        pass
    assert closed.value.code == WS_GONE


def test_another_browsers_page_link_gives_a_session_of_ones_own(browsers, manager) -> None:
    """Opening another browser's ``/s/{id}/`` redirects to ``/`` (this browser's session)."""
    a, b = browsers
    sid_a = visit(a, manager)
    visit(b, manager)
    r = b.get(f"/s/{sid_a}/?share=1")
    assert r.status_code == 303 and r.headers["location"] == "../../?share=1"


def test_the_session_path_without_slash_is_redirected(browsers, manager) -> None:
    """``/s/{id}`` → ``{id}/`` (relative), so the page's relative URLs resolve."""
    a, _ = browsers
    sid = visit(a, manager)
    r = a.get(f"/s/{sid}")
    assert r.status_code == 308 and r.headers["location"] == f"{sid}/"
