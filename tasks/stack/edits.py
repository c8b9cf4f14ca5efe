"""Edits of a stack document: pure functions from (document, edit) to a new document.

Every edit returns a *new*, validated :class:`~taskstack.stack.document.StackDocument` or raises
:class:`EditError` naming the field and the reason; the document passed in is never changed.
Nothing here knows about a robot or a running loop: the caller compiles the result (frame and
joint names are checked then) and decides whether to install it. Fields are named as in the
document (``levels.2.tasks.0.gain``) or as the edit's own arguments (``task``, ``level``,
``index``) — the API prefixes them with where they came from (``body.``, ``path.``).

Levels are numbered as in the document: 0 is the hard level, 1… the relaxable ones, highest
priority first. A relaxable level a move leaves empty disappears (only that one: other empty
levels, e.g. one just added, stay); the hard level always stays.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any

from pydantic import ValidationError
from taskstack.errors import error_fields
from taskstack.stack.document import TASK_TYPES, StackDocument

PROTECTED_TASK_FIELDS = ("name", "type")


class EditErrorKind(StrEnum):
    """Why an edit was refused (the API maps each kind to an HTTP status in one place)."""

    INVALID = "invalid"  # the edit or its result is not a valid document
    NOT_FOUND = "not_found"  # it names a task or level the document does not have


class EditError(ValueError):
    """A refused edit: ``errors`` are ``(field, message)`` pairs."""

    def __init__(self, kind: EditErrorKind, errors: list[tuple[str, str]]) -> None:
        super().__init__("; ".join(f"{f}: {m}" for f, m in errors))
        self.kind = kind
        self.errors = errors


def invalid(field: str, message: str) -> EditError:
    return EditError(EditErrorKind.INVALID, [(field, message)])


def not_found(field: str, message: str) -> EditError:
    return EditError(EditErrorKind.NOT_FOUND, [(field, message)])


def validation_errors(err: ValidationError) -> list[tuple[str, str]]:
    """``(field, message)`` pairs of a pydantic error of a stack document."""
    return error_fields(err.errors())


def validated(data: dict[str, Any]) -> StackDocument:
    """``data`` as a document, or :class:`EditError` naming each invalid field."""
    try:
        return StackDocument.model_validate(data)
    except ValidationError as err:
        raise EditError(EditErrorKind.INVALID, validation_errors(err)) from None


def _data(doc: StackDocument) -> dict[str, Any]:
    return doc.model_dump(mode="python")


def find_task(doc: StackDocument, name: str, field: str = "task") -> tuple[int, int]:
    """``(level, position)`` of task ``name``."""
    for li, lv in enumerate(doc.levels):
        for ti, spec in enumerate(lv.tasks):
            if spec.name == name:
                return li, ti
    raise not_found(field, f"no task {name!r} in the stack")


def _level(doc: StackDocument, k: int, field: str) -> None:
    if not 0 <= k < len(doc.levels):
        raise not_found(field, f"no level {k}; levels 0 to {len(doc.levels) - 1}")


def move_task(doc: StackDocument, task: str, level: int, index: int | None = None) -> StackDocument:
    """Move ``task`` to position ``index`` of ``level`` (``level == len(levels)``: a new last
    level). ``index`` counts in the target level after the task has left its own (None: the
    end)."""
    li, ti = find_task(doc, task)
    data = _data(doc)
    levels = data["levels"]
    if not 0 <= level <= len(levels):
        raise invalid("level", f"must be between 0 and {len(levels)}, got {level}")
    spec = levels[li]["tasks"].pop(ti)
    if level == len(levels):
        levels.append({"name": new_level_name(doc), "tasks": []})
    target = levels[level]["tasks"]
    index = len(target) if index is None else index
    if not 0 <= index <= len(target):
        raise invalid("index", f"must be between 0 and {len(target)}, got {index}")
    target.insert(index, spec)
    if li != 0 and not levels[li]["tasks"]:  # the level the task left, nothing else
        del levels[li]
    return validated(data)


def move_level(doc: StackDocument, src: int, dst: int) -> StackDocument:
    """Move relaxable level ``src`` to position ``dst`` (the hard level 0 stays first)."""
    n = len(doc.levels)
    for field, k in (("from", src), ("to", dst)):
        if not 1 <= k < n:
            raise invalid(field, f"must be a relaxable level, 1 to {n - 1}, got {k}")
    data = _data(doc)
    data["levels"].insert(dst, data["levels"].pop(src))
    return validated(data)


def patch_level(doc: StackDocument, k: int, fields: dict[str, Any]) -> StackDocument:
    """Change ``gamma`` (None: the solver's default) and/or ``name`` of level ``k``."""
    _level(doc, k, "k")
    unknown = sorted(set(fields) - {"gamma", "name"})
    if unknown:
        raise invalid(unknown[0], "a level has only gamma and name to change")
    if k == 0 and fields.get("gamma") is not None:
        raise invalid("gamma", "level 0 is the hard level: it has no γ")
    data = _data(doc)
    data["levels"][k].update(fields)
    return validated(data)


def add_level(
    doc: StackDocument, index: int | None = None, name: str | None = None
) -> StackDocument:
    """An empty relaxable level at ``index`` (1 … len; None: last), named ``name`` or
    ``level<k>``."""
    n = len(doc.levels)
    index = n if index is None else index
    if not 1 <= index <= n:
        raise invalid("index", f"a new level goes at 1 to {n}, got {index}")
    data = _data(doc)
    data["levels"].insert(index, {"name": name or new_level_name(doc), "tasks": []})
    return validated(data)


def remove_level(doc: StackDocument, k: int) -> StackDocument:
    """Remove relaxable level ``k`` and its tasks."""
    if not 1 <= k < len(doc.levels):
        raise invalid("k", f"only a relaxable level (1 to {len(doc.levels) - 1}) can go, got {k}")
    data = _data(doc)
    del data["levels"][k]
    return validated(data)


def add_task(
    doc: StackDocument, level: int, spec: dict[str, Any], index: int | None = None
) -> StackDocument:
    """Add the task ``spec`` (a document task: ``name``, ``type``, its fields) to ``level``."""
    _level(doc, level, "level")
    if not isinstance(spec, dict) or spec.get("type") not in TASK_TYPES:
        raise invalid("task.type", f"must be one of {sorted(TASK_TYPES)}")
    data = _data(doc)
    tasks = data["levels"][level]["tasks"]
    index = len(tasks) if index is None else index
    if not 0 <= index <= len(tasks):
        raise invalid("index", f"must be between 0 and {len(tasks)}, got {index}")
    tasks.insert(index, spec)
    return validated(data)


def remove_task(doc: StackDocument, name: str) -> StackDocument:
    """Remove task ``name`` (its level stays, even when empty)."""
    li, ti = find_task(doc, name)
    data = _data(doc)
    del data["levels"][li]["tasks"][ti]
    return validated(data)


def patch_task(
    doc: StackDocument,
    name: str,
    *,
    enabled: bool | None = None,
    parameters: dict[str, Any] | None = None,
) -> StackDocument:
    """Enable/disable task ``name`` and/or change its parameters (not its name or type)."""
    li, ti = find_task(doc, name, "name")
    data = _data(doc)
    spec = data["levels"][li]["tasks"][ti]
    if parameters:
        bad = [k for k in PROTECTED_TASK_FIELDS if k in parameters]
        if bad:
            raise invalid(f"parameters.{bad[0]}", "cannot be changed by a patch")
        spec.update(parameters)
        if "target" in parameters and "motion" not in parameters:
            spec.pop("motion", None)  # a target set by hand (a drag) stops its motion
    if enabled is not None:
        spec["enabled"] = enabled
    return validated(data)


def set_solver(doc: StackDocument, fields: dict[str, Any]) -> StackDocument:
    """Change solver settings (``method``, ``regularization``, ``qp_backend``, ``gamma``,
    ``rate_bound``, ``ts``); a field set to None goes back to its default."""
    data = _data(doc)
    for key, value in fields.items():
        if value is None:
            data["solver"].pop(key, None)
        else:
            data["solver"][key] = value
    return validated(data)


def new_level_name(doc: StackDocument) -> str:
    """``level<k>``, the first such name not taken."""
    names = {lv.name for lv in doc.levels}
    k = len(doc.levels)
    while f"level{k}" in names:
        k += 1
    return f"level{k}"
