"""The soak's ``POST /api/solve`` clients and its raw-socket client (slow, short, bad bodies).

Small random documents go with every method, regularisation and QP backend (some invalid on
purpose, some batched, some with a certificate); a second client sends the large ones within
the limits — n = 2000 dense rows near the 4 MiB body limit, the one-row n = 2000 ℓ2 problem of
each method — and one just over it (413). The raw client holds the body read deadline: a body
sent slower than it, one that never completes its ``Content-Length``, a chunked one that
stalls — each must be answered 408 within the deadline + 1 s — plus malformed and oversized
bodies through an ordinary client.
"""

from __future__ import annotations

import contextlib
import json
import random
import socket
import time
from functools import cache
from typing import Any

from taskstack.benchmarks import soak_clients as sc
from taskstack.limits import MAX_VARIABLES
from taskstack.server.api.body_deadline import BODY_READ_DEADLINE
from taskstack.server.api.errors import MAX_BODY_BYTES, MAX_SOLVE_BODY_BYTES
from taskstack.server.api.solve_pool import SOLVE_TIME_LIMIT

LARGE_BODY = MAX_SOLVE_BODY_BYTES - (128 << 10)  # [bytes] a dense document just within the limit
LARGE_EVERY = (6.0, 20.0)  # [s] between two large documents (CPU-heavy: the machine is shared)
RAW_EVERY = (1.0, 4.0)  # [s] between two raw-socket requests
TRICKLE = 0.5  # [s] between two bytes of a slow body


def small_problem(rng: random.Random) -> dict[str, Any]:
    """A random problem document of 1–6 variables and 1–4 levels (20 %: one coefficient out
    of range, which must be refused)."""
    n = rng.randint(1, 6)
    levels = []
    for _ in range(rng.randint(1, 4)):
        m = rng.randint(1, 3)
        A = [[round(rng.uniform(-2, 2), 4) for _ in range(n)] for _ in range(m)]
        c = [round(rng.uniform(-1, 1), 4) for _ in range(m)]
        levels.append({"A": A, "lb": c, "ub": [x + rng.choice([0.0, 0.5]) for x in c]})
    doc: dict[str, Any] = {"n": n, "bounds": {"lb": [-2.0] * n, "ub": [2.0] * n},
                           "levels": levels}  # fmt: skip
    if rng.random() < 0.2:
        doc["levels"][0]["A"][0][-1] = 1e30
    return doc


@cache
def dense_body(n: int = MAX_VARIABLES, size: int = LARGE_BODY, seed: int = 0) -> bytes:
    """A feasible dense document of ``n`` variables and as many rows as fit in ``size`` bytes
    (one-digit coefficients over two levels; the second level is bounded on one side)."""
    rng = random.Random(seed)
    first = [rng.randint(-9, 9) for _ in range(n)]
    row_bytes = len(json.dumps(first, separators=(",", ":"))) + 8  # and its lb, ub entries
    rows = max(2, size // row_bytes)
    A = [first] + [[rng.randint(-9, 9) for _ in range(n)] for _ in range(rows - 1)]
    half = rows // 2
    doc = {"n": n, "bounds": {"lb": [-1.0] * n, "ub": [1.0] * n},
           "levels": [{"A": A[:half], "lb": [-1.0] * half, "ub": [1.0] * half},
                      {"A": A[half:], "lb": [-1e3] * (rows - half),
                       "ub": [0.0] * (rows - half)}]}  # fmt: skip
    body = json.dumps(doc, separators=(",", ":")).encode()
    while len(body) > size:  # one-digit numbers are 2–3 bytes: drop rows until it fits
        for lv in doc["levels"]:
            lv["A"].pop()
            lv["lb"].pop()
            lv["ub"].pop()
        body = json.dumps(doc, separators=(",", ":")).encode()
    return body


def one_row_problem(n: int = MAX_VARIABLES) -> dict[str, Any]:
    """One equality row over ``n`` variables (``sum(x) = 1``): milliseconds for any method."""
    return {"n": n, "levels": [{"A": [[1] * n], "lb": [1], "ub": [1]}]}


def _params(rng: random.Random, options: dict[str, list[str]]) -> dict[str, Any]:
    params: dict[str, Any] = {"method": rng.choice(options["methods"]),
                              "regularization": rng.choice(options["regularizations"]),
                              "qp_backend": rng.choice(options["qp_backends"])}  # fmt: skip
    if rng.random() < 0.2:
        params["certificate"] = "true"
    if rng.random() < 0.2:
        params["gamma"] = round(10 ** rng.uniform(0, 2), 3)
    return params


def small_solves(shared: sc.Shared, seed: int) -> None:
    """Small documents (and batches of them) with random options, back to back."""
    rng = random.Random(seed)
    api = sc.Api(shared, "solve")
    try:
        while time.perf_counter() < shared.end:
            params = _params(rng, shared.options)
            if rng.random() < 0.15:
                body: Any = [small_problem(rng) for _ in range(rng.randint(2, 8))]
                label = "solve batch"
            else:
                body, label = small_problem(rng), "solve"
            api.call(label, "POST", "/api/solve", SOLVE_TIME_LIMIT, params=params, json=body)
            if rng.random() < 0.05:
                api.call("solve invalid", "POST", "/api/solve", SOLVE_TIME_LIMIT,
                         params={"method": "nope"}, json=small_problem(rng))  # fmt: skip
            time.sleep(rng.uniform(0.0, 0.1))
    finally:
        api.close()


def large_solves(shared: sc.Shared, seed: int) -> None:
    """Large documents within the limits, and one just past the body limit (413)."""
    rng = random.Random(seed)
    api = sc.Api(shared, "large")
    methods = list(shared.options["methods"])
    k = 0
    try:
        while time.perf_counter() < shared.end:
            pick = k % 3
            k += 1
            if pick == 0:  # the one-row n = 2000 ℓ2 problem with every method
                for method in methods:
                    api.call(f"solve one-row n={MAX_VARIABLES} {method}-l2", "POST",
                             "/api/solve", SOLVE_TIME_LIMIT, json=one_row_problem(),
                             params={"method": method, "regularization": "l2"})  # fmt: skip
            elif pick == 1:
                api.call("solve dense near 4 MiB", "POST", "/api/solve", SOLVE_TIME_LIMIT,
                         params=_params(rng, shared.options), content=dense_body(),
                         headers={"content-type": "application/json"})  # fmt: skip
            else:
                r = api.call("solve over 4 MiB", "POST", "/api/solve", SOLVE_TIME_LIMIT,
                             content=b" " * (MAX_SOLVE_BODY_BYTES + 1024),
                             headers={"content-type": "application/json"})  # fmt: skip
                _expect(api, r, 413, "solve over 4 MiB")
            _sleep_until(shared, rng.uniform(*LARGE_EVERY))
    finally:
        api.close()


def _sleep_until(shared: sc.Shared, seconds: float) -> None:
    time.sleep(max(0.0, min(seconds, shared.end - time.perf_counter())))


def _expect(api: sc.Api, r: Any, status: int, what: str) -> None:
    if r is not None and r.status_code != status:
        api.shared.violations.add("bad bodies refused", f"{what}: {r.status_code}, not {status}")


# --------------------------------------------------------------------- raw sockets
def raw_request(host: str, port: int, head: bytes, parts: list[bytes], pause: float,
                timeout: float) -> tuple[int, bool, float]:  # fmt: skip
    """Send ``head`` then each of ``parts`` ``pause`` seconds apart (stopping when the server
    answers); returns (status, Retry-After present, seconds from the first byte to the reply's
    status line). Status 0: no reply within ``timeout``."""
    with socket.create_connection((host, port), timeout=timeout) as s:
        t0 = time.perf_counter()
        s.sendall(head)
        reply = b""
        for part in parts:
            s.settimeout(pause)
            with contextlib.suppress(TimeoutError):
                reply += s.recv(65536)
            if reply:
                break
            try:
                s.sendall(part)
            except OSError:  # the server answered and closed
                break
        s.settimeout(max(0.1, timeout - (time.perf_counter() - t0)))
        while b"\r\n\r\n" not in reply:
            try:
                chunk = s.recv(65536)
            except (TimeoutError, OSError):
                break
            if not chunk:
                break
            reply += chunk
        dt = time.perf_counter() - t0
    if not reply.startswith(b"HTTP/1.1 "):
        return 0, False, dt
    status = int(reply[9:12])
    return status, b"retry-after:" in reply.lower(), dt


def _head(path: str, length: int | None) -> bytes:
    framing = f"Content-Length: {length}" if length is not None else "Transfer-Encoding: chunked"
    return (f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            f"{framing}\r\n\r\n").encode()  # fmt: skip


def raw_client(shared: sc.Shared, seed: int) -> None:
    """Slow, short and stalled bodies on raw sockets (408), malformed and oversized bodies."""
    rng = random.Random(seed)
    api = sc.Api(shared, "raw")
    host, port = shared.api.removeprefix("http://").rsplit(":", 1)
    limit = BODY_READ_DEADLINE
    try:
        while time.perf_counter() < shared.end:
            path = rng.choice(["/api/solve", "/api/stack/move"])
            pick = rng.random()
            if pick < 0.45:
                kind, head = "slow body", _head(path, 200)
                parts = [b" "] * 200  # one byte every TRICKLE s: far slower than the deadline
                pause = TRICKLE
            elif pick < 0.7:
                kind, head = "short body", _head(path, 50_000_000)
                parts, pause = [b" " * 65_536], 0.05
                parts += [b""] * int((limit + 2) / 0.25)  # then nothing: wait for the reply
                pause = 0.25
            elif pick < 0.8:
                kind, head = "stalled chunked body", _head(path, None)
                parts, pause = [b"10\r\n" + b" " * 16 + b"\r\n"] * 40, 0.5
            else:
                _bad_body(api, rng)
                _sleep_until(shared, rng.uniform(*RAW_EVERY))
                continue
            try:
                status, retry, dt = raw_request(host, int(port), head, parts, pause,
                                                timeout=limit + 5.0)  # fmt: skip
            except OSError as err:
                shared.tally.failed(f"raw {kind}", f"{type(err).__name__}: {err}")
                continue
            if status == 0:
                shared.tally.failed(f"raw {kind}", f"no reply in {dt:.1f} s")
                continue
            shared.tally.add(kind, status, dt, limit, "", retry)
            if status != 408:
                shared.violations.add("bad bodies refused", f"{kind} {path}: {status}, not 408")
            _sleep_until(shared, rng.uniform(*RAW_EVERY))
    finally:
        api.close()


def _bad_body(api: sc.Api, rng: random.Random) -> None:
    """A malformed body (400), a body over the edit limit (413), a non-UTF-8 one (400)."""
    headers = {"content-type": "application/json"}
    pick = rng.choice(["malformed", "oversized", "not utf-8"])
    if pick == "malformed":
        r = api.call("malformed body", "PUT", "/api/stack", sc.COMMAND,
                     content=b'{"levels": [', headers=headers)  # fmt: skip
        _expect(api, r, 400, "malformed body")
    elif pick == "oversized":
        r = api.call("oversized body", "PUT", "/api/stack", sc.COMMAND,
                     content=b" " * (MAX_BODY_BYTES + 1), headers=headers)  # fmt: skip
        _expect(api, r, 413, "oversized body")
    else:
        r = api.call("not utf-8 body", "POST", "/api/stack/move", sc.COMMAND,
                     content=b'{"task": "\xff\xfe", "level": 1}', headers=headers)  # fmt: skip
        _expect(api, r, 400, "not utf-8 body")
