"""POST /api/solve runs in worker processes: bounded (429), timed (504), certified, apart."""

from __future__ import annotations

import asyncio

import pytest
from taskstack.hlp.certificate import verify_result
from taskstack.hlp.document import parse_documents, problem_to_document
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.server.api.solve_pool import PoolBusy, PoolTimeout, SolveJob, SolvePool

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
        with pytest.raises(PoolTimeout):
            # a worker busy past the limit (the hook stands for a build that ignores it)
            asyncio.run(pool.run(job([DOC], time_limit=0.5, stall_s=5.0)))
        assert pool.killed == 1
        out = asyncio.run(pool.run(job([DOC])))  # a fresh worker answers
        assert out[0]["status"] == "optimal"
    finally:
        pool.close()


def test_api_certificate_and_a_batch_past_its_time_limit(client):
    r = client.post("/api/solve", params={"certificate": "true"}, json=DOC)
    assert r.status_code == 200 and r.json()["certificate"]["levels"]
    client.app.state.solve_pool = SolvePool(workers=1, queue=0, time_limit=0.05)
    try:
        docs = [big_document(seed) for seed in range(60)]
        r = client.post("/api/solve", params={"method": "slp"}, json=docs)
        assert r.status_code == 200
        statuses = [res["status"] for res in r.json()]
        # the documents the budget did not reach say so; none is a guess
        assert statuses[-1] == "time_limit" and all(
            res["x"] is None for res in r.json() if res["status"] != "optimal"
        )
    finally:
        client.app.state.solve_pool.close()
