"""The problem document (JSON): validated with pydantic, turned into arrays.

::

    {"n": 25,
     "bounds": {"lb": [...n], "ub": [...n]},                  optional box on x
     "hard":   {"A": [[...n], ...], "lb": [...], "ub": [...]}, optional level 0
     "levels": [{"name": "L1", "A": [[...]], "lb": [...], "ub": [...], "gamma": 0.5}],
     "rate_bounds": {"x_prev": [...n], "rate_lb": [...n], "rate_ub": [...n], "ts": 0.005}}

Rows are ``lb ≤ A x ≤ ub``; ``null`` (or a missing ``lb``/``ub``) is an unbounded
side; ``lb == ub`` is an equality. ``levels`` are relaxable, highest priority
first. Every error names the field, e.g. ``levels[1].A[3]: 24 entries, n = 25``.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from taskstack.errors import FieldError
from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.settings import RateBounds
from taskstack.limits import (
    MAX_BATCH,
    MAX_GAMMA,
    MAX_LEVELS,
    MAX_MAGNITUDE,
    MAX_ROWS,
    MAX_TS,
    MAX_VARIABLES,
)

# Every number a document holds is finite and at most MAX_MAGNITUDE in size: beyond that the
# LP solvers reject the model or lose the answer (tests/hlp/test_limits.py scales levels to it).
Finite = Annotated[float, Field(allow_inf_nan=False, ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
Bound = Annotated[float | None, Field(allow_inf_nan=False, ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class BoundsDoc(_Strict):
    lb: list[Bound] | None = None
    ub: list[Bound] | None = None


class RowsDoc(_Strict):
    A: list[list[Finite]] = Field(min_length=1)
    lb: list[Bound] | None = None
    ub: list[Bound] | None = None


class LevelDoc(RowsDoc):
    name: str | None = Field(default=None, min_length=1, max_length=200)
    gamma: Annotated[float, Field(gt=0.0, le=MAX_GAMMA, allow_inf_nan=False)] | None = None


class RateBoundsDoc(_Strict):
    x_prev: list[Finite]
    rate_lb: list[Finite]
    rate_ub: list[Finite]
    ts: Annotated[float, Field(gt=0.0, le=MAX_TS, allow_inf_nan=False)]  # [s] control period


class ProblemDocument(_Strict):
    """A hierarchical problem as JSON; ``to_problem()`` gives the arrays."""

    n: Annotated[int, Field(gt=0, le=MAX_VARIABLES)]
    bounds: BoundsDoc | None = None
    hard: RowsDoc | None = None
    levels: list[LevelDoc] = Field(default_factory=list, max_length=MAX_LEVELS)
    rate_bounds: RateBoundsDoc | None = None

    @model_validator(mode="after")
    def _check_shapes(self) -> ProblemDocument:
        n = self.n
        if self.bounds is not None:
            _check_len(self.bounds.lb, n, "bounds.lb")
            _check_len(self.bounds.ub, n, "bounds.ub")
            _check_order(self.bounds.lb, self.bounds.ub, "bounds")
        blocks = [("hard", self.hard)] if self.hard is not None else []
        blocks += [(f"levels[{k}]", lv) for k, lv in enumerate(self.levels)]
        total = 0
        for where, rows in blocks:
            assert rows is not None
            m = len(rows.A)
            total += m
            for r, row in enumerate(rows.A):
                if len(row) != n:
                    raise FieldError(f"{where}.A[{r}]", f"{len(row)} entries, n = {n}")
            _check_len(rows.lb, m, f"{where}.lb", what="rows of A")
            _check_len(rows.ub, m, f"{where}.ub", what="rows of A")
            _check_order(rows.lb, rows.ub, where)
        if total > MAX_ROWS:
            raise FieldError("levels", f"{total} rows in all, at most {MAX_ROWS} accepted")
        names = [lv.name for lv in self.levels if lv.name is not None]
        if len(set(names)) != len(names):
            raise FieldError("levels", "level names must be unique")
        if self.rate_bounds is not None:
            rb = self.rate_bounds
            for key in ("x_prev", "rate_lb", "rate_ub"):
                _check_len(getattr(rb, key), n, f"rate_bounds.{key}")
            for i, (lo, hi) in enumerate(zip(rb.rate_lb, rb.rate_ub, strict=True)):
                if lo > hi:
                    raise FieldError("rate_bounds", f"rate_lb[{i}] = {lo} > rate_ub[{i}] = {hi}")
        return self

    def to_problem(self) -> HierarchicalProblem:
        n = self.n
        x_lb = _side(self.bounds.lb if self.bounds else None, n, -np.inf)
        x_ub = _side(self.bounds.ub if self.bounds else None, n, np.inf)
        hard = _rows(self.hard, n) if self.hard is not None else Rows.empty(n)
        levels = tuple(
            Level(lv.name or f"L{k + 1}", _rows(lv, n), lv.gamma)
            for k, lv in enumerate(self.levels)
        )
        return HierarchicalProblem(n=n, levels=levels, hard=hard, x_lb=x_lb, x_ub=x_ub)

    def to_rate_bounds(self) -> RateBounds | None:
        rb = self.rate_bounds
        if rb is None:
            return None
        return RateBounds(np.array(rb.x_prev), np.array(rb.rate_lb), np.array(rb.rate_ub), rb.ts)


class DocumentError(ValueError):
    """An invalid problem document; ``fields`` are ``(field, reason)`` pairs (``levels[0].A``;
    ``(root)`` for the document itself)."""

    def __init__(self, fields: list[tuple[str, str]]) -> None:
        self.fields = fields
        super().__init__("; ".join(self.errors))

    @property
    def errors(self) -> list[str]:
        """``"field: reason"`` lines, as the CLI prints them."""
        return [f"{f or '(root)'}: {m}" for f, m in self.fields]


def parse_documents(data: object) -> tuple[list[ProblemDocument], bool]:
    """Validate one document or a JSON array of them (a batch).

    Returns:
        The documents and whether the input was a batch.

    Raises:
        DocumentError: naming each offending field (``[i].`` prefixed in a batch).
    """
    batch = isinstance(data, list)
    items = data if batch else [data]
    if batch and not items:
        raise DocumentError([("", "empty batch")])
    if batch and len(items) > MAX_BATCH:  # type: ignore[arg-type]
        raise DocumentError([("", f"{len(items)} documents, at most {MAX_BATCH} per batch")])  # type: ignore[arg-type]
    docs, errors = [], []
    for i, item in enumerate(items):  # type: ignore[union-attr]
        try:
            docs.append(ProblemDocument.model_validate(item))
        except ValidationError as err:
            prefix = f"[{i}]" if batch else ""
            for e in err.errors():
                field, reason = _where(prefix, e["loc"]), e["msg"].removeprefix("Value error, ")
                original = (e.get("ctx") or {}).get("error")
                if isinstance(original, FieldError):  # a model check: its own field
                    field, reason = _join(field, original.field), original.reason
                errors.append((field, reason))
    if errors:
        raise DocumentError(errors)
    return docs, batch


def _where(prefix: str, loc: tuple) -> str:
    parts = prefix
    for p in loc:
        parts += f"[{p}]" if isinstance(p, int) else (f".{p}" if parts else str(p))
    return parts


def _join(where: str, field: str) -> str:
    if not where:
        return field
    return where + field if field.startswith("[") else f"{where}.{field}"


def _check_len(values: list | None, m: int, where: str, *, what: str = "n") -> None:
    if values is not None and len(values) != m:
        expected = f"n = {m}" if what == "n" else f"{m} {what}"
        raise FieldError(where, f"{len(values)} entries, expected {expected}")


def _check_order(lb: list | None, ub: list | None, where: str) -> None:
    if lb is None or ub is None:
        return
    for j, (lo, hi) in enumerate(zip(lb, ub, strict=True)):
        if lo is not None and hi is not None and lo > hi:
            raise FieldError(where, f"lb[{j}] = {lo} > ub[{j}] = {hi}")


def _side(values: list | None, m: int, missing: float) -> np.ndarray:
    if values is None:
        return np.full(m, missing)
    return np.array([missing if v is None else v for v in values], dtype=float)


def _rows(doc: RowsDoc, n: int) -> Rows:
    A = np.array(doc.A, dtype=float).reshape(-1, n)
    m = A.shape[0]
    return Rows(A, _side(doc.lb, m, -np.inf), _side(doc.ub, m, np.inf))


def problem_to_document(
    problem: HierarchicalProblem, rate_bounds: RateBounds | None = None
) -> dict:
    """The JSON document of ``problem`` (inverse of ``ProblemDocument.to_problem``)."""

    def side(v: np.ndarray) -> list[float | None]:
        return [float(x) if np.isfinite(x) else None for x in v]

    def rows(r: Rows) -> dict:
        return {"A": r.A.tolist(), "lb": side(r.lb), "ub": side(r.ub)}

    doc: dict = {"n": problem.n, "bounds": {"lb": side(problem.x_lb), "ub": side(problem.x_ub)}}
    if problem.hard.m:
        doc["hard"] = rows(problem.hard)
    doc["levels"] = [
        {"name": lv.name, **rows(lv.rows), **({"gamma": lv.gamma} if lv.gamma else {})}
        for lv in problem.levels
    ]
    if rate_bounds is not None:
        doc["rate_bounds"] = {
            "x_prev": list(map(float, rate_bounds.x_prev)),
            "rate_lb": list(map(float, rate_bounds.rate_lb)),
            "rate_ub": list(map(float, rate_bounds.rate_ub)),
            "ts": float(rate_bounds.ts),
        }
    return doc
