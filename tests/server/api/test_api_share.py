"""Sharing an experiment: the document, its store under an id and opening it again."""

from __future__ import annotations

import json

import pytest
from taskstack.server.api.share_store import ShareStore, ShareTooLarge

from tests.server.api.conftest import *  # noqa: F403 — the loop and client fixtures


def test_share_round_trip_through_the_store(client):
    """An edited experiment with a ghost, stored and opened, gives the same stack and ghost."""
    assert client.patch("/api/stack/levels/2", json={"gamma": 55.0}).status_code == 200
    assert client.put("/api/ghost", json={"method": "slp"}).status_code == 200
    doc = client.get("/api/share").json()
    assert doc["format"] == "taskstack-share" and doc["ghost"]["method"] == "slp"
    before = client.get("/api/stack").json()["document"]
    r = client.post("/api/shares", json=doc)
    assert r.status_code == 200, r.text
    sid = r.json()["id"]
    assert client.post("/api/shares", json=doc).json()["id"] == sid  # same document, same id
    client.post("/api/session/preset", json={"name": "didactical"})  # something else meanwhile
    got = client.get(f"/api/shares/{sid}").json()
    assert json.dumps(got) == json.dumps(doc)  # key order too: a stack reads back as it was
    client.post("/api/sim/pause")  # no step between the experiment and the ghost commands
    r = client.put("/api/share", json=got)
    assert r.status_code == 200, r.text
    assert client.get("/api/stack").json()["document"] == before
    assert client.get("/api/ghost").json()["method"] == "slp"
    assert r.json()["step"] == 0  # from its start state


def test_unknown_or_malformed_id_is_404(client):
    """An id the store never gave, or not an id at all, is 404 naming path.id."""
    for bad in ("0123456789abcdef", "Not-An-Id", "x" * 300):
        r = client.get(f"/api/shares/{bad}")
        assert r.status_code == 404, (bad, r.text)
        assert r.json()["detail"][0]["field"] == "path.id"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d.update(format="zip"), "body.format"),
        (lambda d: d.pop("experiment"), "body.experiment"),
        (lambda d: d["experiment"].pop("model"), "body.experiment.model"),
        (lambda d: d["experiment"]["stack"]["levels"][1].update(gamma=-1), "body.experiment.stack"),
        (lambda d: d.update(ghost={"method": "nope"}), "body.ghost.method"),
    ],
)
def test_bad_document_is_422_naming_the_field(client, change, field):
    """Storing or opening a damaged document is refused (422) with the field it is in."""
    doc = client.get("/api/share").json()
    change(doc)
    for verb, path in (("post", "/api/shares"), ("put", "/api/share")):
        r = client.request(verb.upper(), path, json=doc)
        assert r.status_code == 422, r.text
        assert any(d["field"].startswith(field) for d in r.json()["detail"]), r.json()


def test_a_document_over_the_limit_is_413(client):
    """A share larger than the store keeps is 413, and nothing is stored."""
    doc = client.get("/api/share").json()
    doc["experiment"]["description"] = "x" * (300 << 10)
    r = client.post("/api/shares", json=doc)
    assert r.status_code == 413, r.text
    assert r.json()["detail"][0]["field"] == "body"


def test_store_keeps_key_order_and_ids_ignore_it():
    """A document reads back in its own key order; the same content in another order has the
    same id."""
    store = ShareStore()
    key = store.put({"b": 1, "a": {"y": 2, "x": 3}})
    assert json.dumps(store.get(key)) == '{"b": 1, "a": {"y": 2, "x": 3}}'
    assert store.put({"a": {"x": 3, "y": 2}, "b": 1}) == key


def test_store_limits_drop_the_oldest():
    """Past its count or byte limit the store drops what it kept longest; a big one is refused."""
    store = ShareStore(max_document_bytes=100, max_documents=2, max_total_bytes=1000)
    a, b, c = (store.put({"n": i}) for i in range(3))
    assert store.get(a) is None and store.get(b) == {"n": 1} and store.get(c) == {"n": 2}
    assert len(store) == 2
    with pytest.raises(ShareTooLarge):
        store.put({"x": "y" * 200})
    small = ShareStore(max_document_bytes=100, max_documents=10, max_total_bytes=25)
    first = small.put({"a": "0123456789"})
    small.put({"b": "0123456789"})
    assert small.get(first) is None  # two of ~16 bytes exceed 25
