"""The soak's raw-socket client against a stub server: the status and time of a slow body."""

from __future__ import annotations

import contextlib
import socket
import threading
import time

from taskstack.benchmarks import soak_solve


def stub_server(reply_after: float, reply: bytes) -> tuple[int, threading.Thread]:
    """A one-connection server that reads for ``reply_after`` seconds, then sends ``reply``."""
    srv = socket.create_server(("127.0.0.1", 0))
    port = srv.getsockname()[1]

    def serve() -> None:
        with srv:
            conn, _ = srv.accept()
            with conn:
                conn.settimeout(0.05)
                end = time.perf_counter() + reply_after
                while time.perf_counter() < end:
                    with contextlib.suppress(TimeoutError):
                        conn.recv(65536)
                conn.sendall(reply)

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    return port, th


def test_raw_request_times_a_slow_body_to_the_servers_408() -> None:
    """A body trickled byte by byte is cut short by the server's 408 after ~0.3 s."""
    port, th = stub_server(0.3, b"HTTP/1.1 408 Request Timeout\r\nconnection: close\r\n\r\n{}")
    head = soak_solve._head("/api/solve", 100)
    status, retry, dt = soak_solve.raw_request("127.0.0.1", port, head, [b" "] * 100,
                                               pause=0.05, timeout=5.0)  # fmt: skip
    th.join(5)
    assert (status, retry) == (408, False)
    assert 0.3 <= dt < 2.0


def test_raw_request_reports_no_reply_as_status_0() -> None:
    """A server that never answers within the timeout: status 0, after about the timeout."""
    port, th = stub_server(3.0, b"")
    head = soak_solve._head("/api/solve", None)
    status, _, dt = soak_solve.raw_request("127.0.0.1", port, head, [b"1\r\n \r\n"] * 4,
                                           pause=0.1, timeout=1.0)  # fmt: skip
    assert status == 0 and 0.4 <= dt < 3.0
    th.join(5)


def test_raw_request_reads_retry_after() -> None:
    """A 503 with Retry-After is reported with it."""
    port, th = stub_server(0.1, b"HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\n\r\n")
    status, retry, _ = soak_solve.raw_request("127.0.0.1", port, soak_solve._head("/x", 10),
                                              [b" "] * 10, pause=0.05, timeout=5.0)  # fmt: skip
    th.join(5)
    assert (status, retry) == (503, True)
