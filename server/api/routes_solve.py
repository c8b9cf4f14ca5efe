"""``POST /api/solve``: a raw problem document (or a batch) → results, as ``taskstack solve``."""

from __future__ import annotations

import json
from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import JSONResponse
from taskstack.hlp.document import DocumentError, parse_documents
from taskstack.hlp.methods.dt_plan import dt_refusal
from taskstack.hlp.settings import Method, QPBackend, Regularization, SolverSettings
from taskstack.limits import MAX_BATCH, MAX_ROWS, MAX_VARIABLES
from taskstack.server.api.deps import errors
from taskstack.server.api.errors import error_response, from_document, non_finite_path
from taskstack.server.api.models import PositiveFinite, SolveResponse
from taskstack.server.api.solve_pool import PoolBusy, PoolTimeout, SolveJob, SolvePool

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

    Limits (tasks/limits.py): n ≤ MAX_VARIABLES, rows ≤ MAX_ROWS per document, every number
    finite and ≤ MAX_MAGNITUDE, at most MAX_BATCH documents, body ≤ 4 MiB (413). Solves run in
    a worker process, at most one request at a time and four waiting (429 with Retry-After
    beyond); a request has 10 s for all its documents (504 past it). ``certificate=true``
    adds to each optimal result the multipliers that prove it lexicographically optimal
    (``taskstack verify`` checks them). ``method=dt`` refuses (422) a document whose folded
    LP would pass DT_MAX_ROWS rows or DT_MAX_NNZ non-zeros (it doubles per level).
    """
    try:
        data = json.loads(await request.body())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        return error_response("malformed", [("body", f"malformed JSON: {err}", "json_invalid")])
    bad = non_finite_path(data)  # the guard skips bodies not labelled JSON
    if bad is not None:
        return error_response("invalid", [(bad, "NaN and infinite numbers are not accepted",
                                           "value")])  # fmt: skip
    try:
        docs, batch = parse_documents(data)
    except DocumentError as err:
        raise from_document(err) from None

    if method == Method.DT:  # refused before a worker is busy with it
        for i, d in enumerate(docs):
            why = dt_refusal(d.to_problem(), regularization=regularization,
                             rate_bounds=d.to_rate_bounds())  # fmt: skip
            if why is not None:
                where = f"body[{i}]" if batch else "body"
                return error_response("invalid", [(where, f"method=dt: {why}", "too_large")])

    pool: SolvePool = request.app.state.solve_pool
    settings = SolverSettings(method, regularization, qp_backend, gamma)
    job = SolveJob([d.model_dump(mode="json") for d in docs], settings, certificate,
                   pool.time_limit)  # fmt: skip
    try:
        results = await pool.run(job)
    except PoolBusy:
        msg = f"{pool.workers + pool.queue} solves are under way or waiting: try again"
        return error_response("too_many", [("", msg, "too_many")])
    except PoolTimeout:
        msg = f"the solve ran past its time limit of {pool.time_limit:g} s"
        return error_response("timeout", [("", msg, "timeout")])
    except RuntimeError as err:
        return error_response("internal", [("", str(err), "internal")])
    return JSONResponse(results if batch else results[0])


__all__ = ["MAX_BATCH", "MAX_ROWS", "MAX_VARIABLES", "router"]
