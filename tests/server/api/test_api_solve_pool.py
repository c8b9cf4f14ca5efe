"""POST /api/solve runs in worker processes: bounded (429), timed (504), certified, apart."""

from __future__ import annotations

import asyncio
import json
import time

import pytest
from taskstack.hlp.certificate import verify_result
from taskstack.hlp.document import parse_documents, problem_to_document
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.server.api.solve_cost import LARGE_BODY_BYTES, RefusedRequest, prepare
from taskstack.server.api.solve_pool import PoolBusy, PoolTimeout, SolveJob, SolveLanes, SolvePool

DOC = {
    "n": 2,
    "bounds": {"lb": [-1, -1], "ub": [1, 1]},
    "levels": [{"A": [[1, 0]], "lb": [0.5], "ub": [0.5]}, {"A": [[1, 1]], "lb": [2], "ub": [2]}],
}


def job(docs, *, method=Method.WLP_ADAPTIVE, time_limit=10.0, certificate=False, stall_s=0.0
        ) -> SolveJob:  # fmt: skip
    settings = SolverSettings(method, Regularization.L1)
    return SolveJob(docs, settings, certificate, time_limit, stall_s)


def big_document(seed: int = 1) -> dict:
    """A problem of 10 levels that SLP solves in ~8 ms (seeds differ, so a batch of them gets
    no hot start from its predecessor: 60 take ~0.5 s)."""
    p = random_problem(10, seed=seed, n=25, m=25, rank=15)
    return problem_to_document(p)


def test_results_equal_the_in_process_solve_and_certificates_verify():
    pool = SolvePool()
    try:
        out = asyncio.run(pool.run(job([DOC, DOC], certificate=True)))
    finally:
        pool.close()
    assert [r["status"] for r in out] == ["optimal", "optimal"]
    assert out[0]["x"] == pytest.approx([0.5, 1.0])
    problem: HierarchicalProblem = parse_documents(DOC)[0][0].to_problem()
    report = verify_result(problem, out[0])
    assert report.ok, report.messages


def test_too_many_at_once_is_refused_not_queued_forever():
    pool = SolvePool(workers=1, queue=1)

    async def burst():
        jobs = [pool.run(job([DOC])) for _ in range(6)]
        return await asyncio.gather(*jobs, return_exceptions=True)

    try:
        results = asyncio.run(burst())
    finally:
        pool.close()
    busy = [r for r in results if isinstance(r, PoolBusy)]
    done = [r for r in results if isinstance(r, list)]
    assert len(busy) == 4 and len(done) == 2  # one running, one waiting, the rest refused


def test_over_the_time_limit_the_worker_is_replaced():
    pool = SolvePool(time_limit=0.5)
    try:
        pool.start()  # the limit counts from admission: a worker still importing would use it
        with pytest.raises(PoolTimeout):
            # a worker busy past the limit (the hook stands for a build that ignores it)
            asyncio.run(pool.run(job([DOC], time_limit=0.5, stall_s=5.0)))
        assert pool.killed == 1
        pool.start()
        out = asyncio.run(pool.run(job([DOC])))  # a fresh worker answers
        assert out[0]["status"] == "optimal"
    finally:
        pool.close()


def test_a_batch_past_its_time_limit_reports_the_rest_as_time_limit():
    """Documents the budget did not reach say time_limit and carry no x; none is a guess."""
    pool = SolvePool(workers=1, queue=0, time_limit=0.3)
    try:
        pool.start()
        docs = [big_document(seed) for seed in range(100)]
        out = asyncio.run(pool.run(job(docs, method=Method.SLP, time_limit=0.3)))
    finally:
        pool.close()
    statuses = [res["status"] for res in out]
    assert statuses[-1] == "time_limit"
    assert all(res["x"] is None for res in out if res["status"] != "optimal")


def test_the_cost_model_refuses_a_batch_priced_past_three_times_what_is_left():
    """A batch whose estimate passes 3× the time left is refused before any solve."""
    body = json.dumps([big_document(seed) for seed in range(60)]).encode()
    slp = SolverSettings(Method.SLP, Regularization.L1)
    with pytest.raises(RefusedRequest, match=r"estimated .* s left"):
        prepare(body, slp, 0.05)
    docs, batch = prepare(body, slp, 10.0)  # the same batch within the API's limit
    assert batch and len(docs) == 60


def test_api_certificate_and_a_document_the_cost_model_refuses(client):
    """A certificate comes back with the result; 20 dense levels priced past 30 s for SLP: 422."""
    r = client.post("/api/solve", params={"certificate": "true"}, json=DOC)
    assert r.status_code == 200 and r.json()["certificate"]["levels"]
    rows = ",".join(["[" + ",".join(["1"] * 500) + "]"] * 20)
    level = f'{{"A": [{rows}], "lb": [{",".join(["0"] * 20)}]}}'
    body = '{"n": 500, "levels": [' + ",".join([level] * 20) + "]}"  # ~0.4 MB, 200 000 entries
    r = client.post("/api/solve", params={"method": "slp"}, content=body.encode(),
                    headers={"content-type": "application/json"})  # fmt: skip
    assert r.status_code == 422
    assert "estimated" in r.json()["message"] and "s left" in r.json()["message"]


def test_a_small_request_does_not_wait_behind_a_large_one():
    """With the large lane busy past a second, a small body's request still answers at once."""
    lanes = SolveLanes()
    large, small = lanes.pick(LARGE_BODY_BYTES), lanes.pick(len(json.dumps(DOC)))
    assert large is not small

    async def both() -> tuple[float, float, list]:
        t0 = time.perf_counter()
        slow = asyncio.create_task(large.run(job([DOC], stall_s=3.0)))
        quick = await small.run(job([DOC]))
        t_small = time.perf_counter() - t0
        await slow
        return t_small, time.perf_counter() - t0, quick

    try:
        lanes.small.warm()
        t_small, t_large, quick = asyncio.run(both())
    finally:
        lanes.close()
    assert quick[0]["status"] == "optimal"
    assert t_small < t_large - 1.0  # answered while the large lane was still stalled


def test_a_request_waiting_for_a_starting_worker_is_answered_by_its_deadline():
    """The limit counts from admission: a worker still importing past it means a 504 in time."""
    pool = SolvePool(time_limit=0.05)
    try:
        t0 = time.perf_counter()
        with pytest.raises(PoolTimeout):
            asyncio.run(pool.run(job([DOC], time_limit=0.05)))
        assert time.perf_counter() - t0 < 0.05 + 1.0
        assert pool.killed == 0  # the starting worker is kept for the next request
    finally:
        pool.close()
