"""Share an experiment: one document that a link carries or the server keeps under an id.

A share document is ``{format: "taskstack-share", version: 1, experiment, ghost}``:
``experiment`` is what ``GET /api/experiment`` exports (scene, start state, stack with its
solver, timeline while in force) and ``ghost`` the ghost's solver (null: off). The page puts
it in its URL (``#x=`` + base64url of the deflated JSON) when that fits, else stores it here
(``POST /api/shares`` → id, the link ``#s=<id>``). ``PUT /api/share`` loads one: the
simulation restarts from its start state with its stack, solver and ghost.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, Depends
from pydantic import BaseModel, ConfigDict, ValidationError
from taskstack.errors import error_fields
from taskstack.presets import Preset
from taskstack.server.api.deps import errors, get_live, status_reply
from taskstack.server.api.errors import ApiError, from_loop
from taskstack.server.api.models import GhostRequest, SimStatusModel
from taskstack.server.api.share_store import ShareStore, ShareTooLarge
from taskstack.server.live import LiveClient, LoopError

FORMAT = "taskstack-share"
VERSION = 1

router = APIRouter()
Live = Annotated[LiveClient, Depends(get_live)]


class ShareDocument(BaseModel):
    """One experiment as a link carries it (see the module docstring)."""

    model_config = ConfigDict(extra="forbid")

    format: Literal["taskstack-share"] = FORMAT
    version: Literal[1] = VERSION
    experiment: dict[str, Any]
    ghost: GhostRequest | None = None


class ShareId(BaseModel):
    """Where the server keeps a share document: ``GET /api/shares/{id}``."""

    id: str


_STORE = ShareStore()  # one per process: a link works whichever visitor's session opens it


def share_store() -> ShareStore:
    """The process's store of shared documents."""
    return _STORE


Store = Annotated[ShareStore, Depends(share_store)]


def validate_share(body: Any, prefix: str = "body") -> ShareDocument:
    """``body`` as a share document whose experiment is a valid preset document.

    Raises:
        ApiError: ``invalid`` naming each offending field (``body.experiment.stack.levels``).
    """
    try:
        doc = ShareDocument.model_validate(body)
    except ValidationError as err:
        raise ApiError("invalid", _fields(prefix, err)) from None
    try:
        Preset.model_validate(doc.experiment)
    except ValidationError as err:
        raise ApiError("invalid", _fields(f"{prefix}.experiment", err)) from None
    return doc


def _fields(prefix: str, err: ValidationError) -> list[tuple[str, str]]:
    return [(".".join(p for p in (prefix, f) if p), m) for f, m in error_fields(err.errors())]


def current_share(live: LiveClient) -> ShareDocument:
    """The experiment in force and the ghost's solver, as a share document."""
    try:
        experiment = live.experiment()
    except LoopError as err:
        raise from_loop(err) from None
    ghost = live.ghost
    return ShareDocument(experiment=experiment,
                         ghost=None if ghost is None else GhostRequest.of(ghost))  # fmt: skip


def apply_share(live: LiveClient, doc: ShareDocument) -> SimStatusModel:
    """Load ``doc``: its experiment (the simulation restarts), then its ghost."""
    try:
        status = live.load_experiment(doc.experiment)
        if doc.ghost is not None:
            status = live.set_ghost(doc.ghost.to_settings())
    except LoopError as err:
        raise from_loop(err, "body.experiment") from None
    return status_reply(status)


@router.get("/api/share", response_model=ShareDocument, responses=errors(503), tags=["share"])
def get_share(live: Live) -> ShareDocument:
    """The experiment in force as a share document (what the page's Share puts in a link)."""
    return current_share(live)


@router.put("/api/share", response_model=SimStatusModel,
            responses=errors(400, 413, 422, 503), tags=["share"])  # fmt: skip
def put_share(body: Annotated[dict[str, Any], Body()], live: Live) -> SimStatusModel:
    """Open a shared experiment: scene, start state, stack, timeline, solver and ghost."""
    return apply_share(live, validate_share(body))


@router.post("/api/shares", response_model=ShareId,
             responses=errors(400, 413, 422), tags=["share"])  # fmt: skip
def post_share(body: Annotated[dict[str, Any], Body()], store: Store) -> ShareId:
    """Keep a share document (validated) under an id, for a link too long to carry it."""
    doc = validate_share(body)
    try:
        return ShareId(id=store.put(doc.model_dump(mode="json", exclude_none=True)))
    except ShareTooLarge as err:
        raise ApiError("too_large", [("body", str(err))]) from None


@router.get("/api/shares/{id}", response_model=ShareDocument, responses=errors(404),
            tags=["share"])  # fmt: skip
def get_shared(id: str, store: Store) -> ShareDocument:
    """A kept share document (404: unknown, or dropped from the bounded store)."""
    data = store.get(id)
    if data is None:
        raise ApiError("not_found", [("path.id", f"no shared experiment {id!r} (unknown, or "
                                      "dropped: the server keeps the latest ones)")])  # fmt: skip
    return ShareDocument.model_validate(data)


__all__ = ["ShareDocument", "ShareId", "apply_share", "current_share", "router", "validate_share"]
