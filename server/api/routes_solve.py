"""``POST /api/solve``: a raw problem document (or a batch) → results, as ``taskstack solve``."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import JSONResponse
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.limits import MAX_BATCH, MAX_ROWS, MAX_VARIABLES
from taskstack.server.api.deps import errors
from taskstack.server.api.errors import error_response
from taskstack.server.api.models import PositiveFinite, SolveResponse
from taskstack.server.api.solve_pool import (
    PoolBusy,
    PoolRefused,
    PoolTimeout,
    SolveJob,
    SolvePool,
)

router = APIRouter(tags=["solve"])


def solve_request_schema() -> dict:
    """The request body's OpenAPI schema (refs into components, see ``app.custom_openapi``)."""
    ref = {"$ref": "#/components/schemas/ProblemDocument"}
    batch = {"type": "array", "items": ref, "minItems": 1, "maxItems": MAX_BATCH}
    return {"required": True, "content": {"application/json": {"schema": {"anyOf": [ref, batch]}}}}


@router.post(
    "/api/solve",
    response_model=SolveResponse,
    responses=errors(400, 413, 422, 429, 503, 504),
    openapi_extra={"requestBody": solve_request_schema()},
)
async def solve(
    request: Request,
    method: Method = Method.WLP,
    regularization: Regularization = Regularization.NONE,
    gamma: Annotated[PositiveFinite | None, Query()] = None,
    qp_backend: QPBackend = QPBackend.DAQP,
    certificate: Annotated[bool, Query(description="add a checkable optimality proof")] = False,
) -> JSONResponse:
    """Stateless solve of a problem document or a JSON array of them (CLI flags as query).

    Limits (``taskstack.limits``): n ≤ MAX_VARIABLES, rows ≤ MAX_ROWS per document, every
    number finite and ≤ MAX_MAGNITUDE, at most MAX_BATCH documents, body ≤ 4 MiB (413), read
    within 5 s (408). The body is parsed, checked and solved in a worker process, in one of two
    lanes by size (small bodies never wait behind a large one); each lane runs one request at a
    time with a few waiting (429 with Retry-After beyond). A request has 10 s from its
    admission for all its documents (504 past it); one whose estimated cost passes 3 × that is
    refused before solving (422), as is ``method=dt`` on a document whose folded LP would pass
    DT_MAX_ROWS rows or DT_MAX_NNZ non-zeros. ``certificate=true`` adds to each optimal result
    the multipliers that prove it lexicographically optimal (``taskstack verify`` checks them).
    """
    body = await request.body()
    pool: SolvePool = request.app.state.solve_pool.pick(len(body))
    settings = SolverSettings(method, regularization, qp_backend, gamma)
    job = SolveJob(body, settings, certificate, pool.time_limit)
    try:
        results = await pool.run(job)
    except PoolBusy:
        msg = f"{pool.workers + pool.queue} solves are under way or waiting: try again"
        return error_response("too_many", [("", msg, "too_many")])
    except PoolTimeout:
        msg = f"the solve ran past its time limit of {pool.time_limit:g} s"
        return error_response("timeout", [("", msg, "timeout")])
    except PoolRefused as err:
        return error_response(err.refusal.kind, err.refusal.items)
    except RuntimeError as err:
        return error_response("internal", [("", str(err), "internal")])
    return JSONResponse(results)


__all__ = ["MAX_BATCH", "MAX_ROWS", "MAX_VARIABLES", "router"]
