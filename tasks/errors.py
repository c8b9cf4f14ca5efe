"""An error that names the field it is about, raised inside a document's validators.

pydantic keeps the exception a validator raised (``error["ctx"]["error"]``), so the field
travels typed to whoever reports it (the CLI, the API) — no message is parsed back.
"""

from __future__ import annotations

from typing import Any


class FieldError(ValueError):
    """``field`` (dotted, relative to the document) is wrong for ``reason``."""

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}" if field else reason)
        self.field = field
        self.reason = reason


def error_fields(errors: list[Any]) -> list[tuple[str, str]]:
    """``(field, reason)`` of each entry of a ``pydantic.ValidationError.errors()``."""
    out = []
    for e in errors:
        loc = ".".join(str(p) for p in e.get("loc", ()))
        original = (e.get("ctx") or {}).get("error")
        if isinstance(original, FieldError):
            field = ".".join(p for p in (loc, original.field) if p)
            out.append((field, original.reason))
        else:
            out.append((loc, str(e.get("msg", "invalid")).removeprefix("Value error, ")))
    return out
