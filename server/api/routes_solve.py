"""``POST /api/solve``: a raw problem document (or a batch) → results, as ``taskstack solve``."""

from __future__ import annotations

import json
from typing import Annotated

from fastapi import APIRouter, Query, Request
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from server.api.deps import BODY_ERRORS
from server.api.errors import error_response, non_finite_path
from server.api.models import MethodName, PositiveFinite, RegularizationName, SolveResponse
from server.live import finite_json
from tasks.hlp.document import MAX_ROWS, MAX_VARIABLES, DocumentError, parse_documents
from tasks.hlp.solver import Solver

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
    method: MethodName = "wlp",
    regularization: RegularizationName = "none",
    gamma: Annotated[PositiveFinite | None, Query()] = None,
) -> JSONResponse:
    """Stateless solve of a problem document or a JSON array of them (CLI flags as query).

    Limits: n ≤ MAX_VARIABLES, rows ≤ MAX_ROWS per document, at most MAX_BATCH documents,
    body ≤ 4 MiB (413).
    """
    try:
        data = json.loads(await request.body())
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        return error_response(400, [("body", f"malformed JSON: {err}", "json_invalid")])
    bad = non_finite_path(data)  # the guard skips bodies not labelled JSON
    if bad is not None:
        return error_response(422, [(bad, "NaN and infinite numbers are not accepted", "value")])
    if isinstance(data, list) and len(data) > MAX_BATCH:
        return error_response(
            422, [("body", f"{len(data)} documents, at most {MAX_BATCH} per batch", "too_many")]
        )
    try:
        docs, batch = parse_documents(data)
    except DocumentError as err:
        return error_response(422, [_split(line) for line in err.errors])

    def run() -> list[dict]:
        solver = Solver(method, regularization=regularization, gamma=gamma)
        return [
            solver.solve(d.to_problem(), rate_bounds=d.to_rate_bounds()).to_json() for d in docs
        ]

    results = finite_json(await run_in_threadpool(run))
    return JSONResponse(results if batch else results[0])


def _split(line: str) -> tuple[str, str, str]:
    """``"field: reason"`` of a :class:`DocumentError` → ``(body.field, reason, type)``."""
    field, _, msg = line.partition(": ")
    field = "" if field == "(root)" else field
    head, sep, rest = msg.partition(": ")
    if sep and head and " " not in head:  # a model-level message names the field itself
        field = f"{field}.{head}" if field and not head.startswith("[") else field + head
        msg = rest
    if not msg:
        return "body", line, "value_error"
    return "body" + ("" if not field or field.startswith("[") else ".") + field, msg, "value_error"


__all__ = ["MAX_BATCH", "MAX_ROWS", "MAX_VARIABLES", "router"]
