"""``POST /api/solve``: a raw problem document (or a batch) → results, as ``taskstack solve``."""

from __future__ import annotations

import json
from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from server.api.deps import BODY_ERRORS
from server.api.errors import error_response, from_document, non_finite_path
from server.api.models import PositiveFinite, SolveResponse
from server.jsonable import finite_json
from tasks.hlp.document import DocumentError, parse_documents
from tasks.hlp.settings import Method, QPBackend, Regularization
from tasks.hlp.solver import Solver
from tasks.limits import MAX_ROWS, MAX_VARIABLES

MAX_BATCH = 100

router = APIRouter(tags=["solve"])


def solve_request_schema() -> dict:
    """The request body's OpenAPI schema (refs into components, see ``app.custom_openapi``)."""
    ref = {"$ref": "#/components/schemas/ProblemDocument"}
    batch = {"type": "array", "items": ref, "minItems": 1, "maxItems": MAX_BATCH}
    return {"required": True, "content": {"application/json": {"schema": {"anyOf": [ref, batch]}}}}


@router.post(
    "/api/solve",
    response_model=SolveResponse,
    responses=BODY_ERRORS,
    openapi_extra={"requestBody": solve_request_schema()},
)
async def solve(
    request: Request,
    method: Method = Method.WLP,
    regularization: Regularization = Regularization.NONE,
    gamma: Annotated[PositiveFinite | None, Query()] = None,
    qp_backend: QPBackend = QPBackend.DAQP,
) -> JSONResponse:
    """Stateless solve of a problem document or a JSON array of them (CLI flags as query).

    Limits: n ≤ MAX_VARIABLES, rows ≤ MAX_ROWS per document, at most MAX_BATCH documents,
    body ≤ 4 MiB (413).
    """
    try:
        data = json.loads(await request.body())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        return error_response("malformed", [("body", f"malformed JSON: {err}", "json_invalid")])
    bad = non_finite_path(data)  # the guard skips bodies not labelled JSON
    if bad is not None:
        return error_response("invalid", [(bad, "NaN and infinite numbers are not accepted",
                                           "value")])  # fmt: skip
    if isinstance(data, list) and len(data) > MAX_BATCH:
        return error_response("invalid", [("body", f"{len(data)} documents, at most {MAX_BATCH} "
                                                   "per batch", "too_many")])  # fmt: skip
    try:
        docs, batch = parse_documents(data)
    except DocumentError as err:
        raise from_document(err) from None

    def run() -> list[dict]:
        solver = Solver(method, regularization=regularization, gamma=gamma, qp_backend=qp_backend)
        return [
            solver.solve(d.to_problem(), rate_bounds=d.to_rate_bounds()).to_json() for d in docs
        ]

    results = finite_json(await run_in_threadpool(run))
    return JSONResponse(results if batch else results[0])


__all__ = ["MAX_BATCH", "MAX_ROWS", "MAX_VARIABLES", "router"]
