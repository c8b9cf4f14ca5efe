"""What a ``POST /api/solve`` body asks for: parsed, checked and priced in a worker process.

Parsing and validating a 4 MiB body takes ~0.1–0.3 s of C code that holds the GIL, so it
never runs in the API process (it would stall every other request and the WebSocket): the
route hands the raw bytes to a worker, and :func:`prepare` there either refuses the request
(the same 400/422 replies the API gives elsewhere, :class:`Refusal`) or returns the documents.

The cost model (:func:`estimate_seconds`) refuses before any solve what cannot finish within
the request's limit: per document ``C_method · nnz · rows`` seconds (``rows`` all soft and hard
rows, ``nnz`` their non-zeros; an ``hqp`` or ℓ2 document counts its ``n`` regularisation rows
too), summed over a batch. The constants are fitted as an upper envelope of dense random
documents (the worst case for the simplex: ``taskstack bench solve-cost`` prints estimate
against measured time); a request is refused only past ``REFUSE_FACTOR`` × its limit, so a
misjudged one ends by its deadline (504), never by a refusal it did not deserve.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np
from taskstack.hlp.settings import Method, Regularization, SolverSettings

# [s per non-zero per row]: the simplex's work on a dense document grows as nnz · rows.
COST_PER_NNZ_ROW: dict[Method, float] = {
    Method.WLP: 2e-8,
    Method.WLP_ADAPTIVE: 2e-8,
    Method.SLP: 4e-8,  # per level with rows (one LP each)
    Method.DT: 8e-8,  # the folded LP: twice the rows and columns per level
    Method.HQP: 2e-9,  # DAQP's dense active set
}
L2_FACTOR = 1.5  # the ℓ2 step after the level LPs
REFUSE_FACTOR = 3.0  # refuse when the estimate passes this many times the request's limit
LARGE_BODY_BYTES = 256 << 10  # a body this large goes to the large lane


@dataclass(frozen=True)
class Refusal:
    """A request refused before solving: an error kind and ``(field, message, type)`` items."""

    kind: str
    items: list[tuple[str, str, str]]


def document_cost(doc: Any, settings: SolverSettings) -> float:
    """Estimated seconds to solve one validated ``ProblemDocument`` (module docstring)."""
    rows, nnz = 0, 0
    for block in [doc.hard, *doc.levels]:
        if block is None or not block.A:
            continue
        a = np.asarray(block.A, dtype=float)
        rows += a.shape[0]
        nnz += int(np.count_nonzero(a))
    if settings.method == Method.HQP and settings.regularization != Regularization.NONE:
        rows, nnz = rows + doc.n, nnz + doc.n
    cost = COST_PER_NNZ_ROW[settings.method] * max(nnz, 1) * max(rows, 1)
    if settings.method == Method.SLP:
        cost *= max(sum(1 for level in doc.levels if level.A), 1)
    if settings.regularization == Regularization.L2 and settings.method != Method.HQP:
        cost *= L2_FACTOR
    return cost


def estimate_seconds(docs: list[Any], settings: SolverSettings) -> float:
    """Estimated seconds for a batch of validated documents."""
    return sum(document_cost(d, settings) for d in docs)


def prepare(body: bytes, settings: SolverSettings, time_limit: float) -> tuple[list[Any], bool]:
    """The validated documents of ``body`` and whether it was a batch.

    Raises:
        RefusedRequest: malformed JSON (400), a non-finite number, an invalid document, a DT
            fold over its limits, or an estimate past ``REFUSE_FACTOR × time_limit`` (422).
    """
    from taskstack.hlp.document import DocumentError, parse_documents
    from taskstack.server.api.errors import from_document, non_finite_path

    try:
        data = json.loads(body)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        item = ("body", f"malformed JSON: {err}", "json_invalid")
        raise RefusedRequest("malformed", [item]) from None
    bad = non_finite_path(data)
    if bad is not None:
        raise RefusedRequest("invalid", [(bad, "NaN and infinite numbers are not accepted",
                                          "value")])  # fmt: skip
    try:
        docs, batch = parse_documents(data)
    except DocumentError as err:
        api = from_document(err)
        raise RefusedRequest(api.kind, [(f, m, "value_error") for f, m in api.errors]) from None
    if settings.method == Method.DT:
        from taskstack.hlp.methods.dt_plan import first_dt_refusal

        refused = first_dt_refusal(docs, settings.regularization)
        if refused is not None:
            i, why = refused
            where = f"body[{i}]" if batch else "body"
            raise RefusedRequest("invalid", [(where, f"method=dt: {why}", "too_large")])
    cost = estimate_seconds(docs, settings)
    if cost > REFUSE_FACTOR * time_limit:
        msg = (
            f"estimated {cost:.3g} s to solve ({settings.method.value}), over "
            f"{REFUSE_FACTOR:g} × the {time_limit:.3g} s left of the request's time limit: "
            "split the batch or reduce it"
        )
        raise RefusedRequest("invalid", [("body", msg, "too_large")])
    return docs, batch


class RefusedRequest(Exception):
    """:func:`prepare` refused the request (its :class:`Refusal`)."""

    def __init__(self, kind: str, items: list[tuple[str, str, str]]) -> None:
        super().__init__("; ".join(f"{f}: {m}" for f, m, _ in items))
        self.refusal = Refusal(kind, items)


__all__ = [
    "COST_PER_NNZ_ROW", "LARGE_BODY_BYTES", "REFUSE_FACTOR", "Refusal", "RefusedRequest",
    "document_cost", "estimate_seconds", "prepare",
]  # fmt: skip
