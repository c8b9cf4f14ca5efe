"""Shared experiments too long for a URL, kept by the server under a short id.

An id is the first 16 hex digits of the SHA-256 of the document's canonical JSON (sorted keys),
so sharing the same experiment twice gives the same link; the document is kept as sent, its
objects' key order included (a stack's tasks read back exactly as they were). The store is
bounded: a document over ``max_document_bytes`` is refused, and past ``max_documents`` or
``max_total_bytes`` the least recently stored ones are dropped (a link is a convenience, not an
archive; the experiment file of ``GET /api/experiment`` is the lasting copy).
"""

from __future__ import annotations

import hashlib
import json
import re
import threading
from collections import OrderedDict
from typing import Any

MAX_DOCUMENT_BYTES = 256 << 10  # one shared experiment, canonical JSON
MAX_DOCUMENTS = 1_000
MAX_TOTAL_BYTES = 32 << 20
ID_PATTERN = re.compile(r"^[0-9a-f]{16}$")


class ShareTooLarge(ValueError):
    """A document over the store's size limit."""


def canonical(document: dict[str, Any]) -> bytes:
    """The document's canonical JSON (sorted keys, no spaces): what its id hashes."""
    return json.dumps(document, sort_keys=True, separators=(",", ":"),
                      allow_nan=False).encode("utf-8")  # fmt: skip


class ShareStore:
    """Documents by id, in memory, within the limits of the module docstring."""

    def __init__(
        self,
        *,
        max_document_bytes: int = MAX_DOCUMENT_BYTES,
        max_documents: int = MAX_DOCUMENTS,
        max_total_bytes: int = MAX_TOTAL_BYTES,
    ) -> None:
        self.max_document_bytes = max_document_bytes
        self.max_documents = max_documents
        self.max_total_bytes = max_total_bytes
        self._docs: OrderedDict[str, bytes] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def put(self, document: dict[str, Any]) -> str:
        """Store ``document``; its id.

        Raises:
            ShareTooLarge: over ``max_document_bytes``.
        """
        raw = canonical(document)
        key = hashlib.sha256(raw).hexdigest()[:16]
        raw = json.dumps(document, separators=(",", ":"), allow_nan=False).encode("utf-8")
        if len(raw) > self.max_document_bytes:
            raise ShareTooLarge(f"{len(raw)} bytes of JSON, more than the "
                                f"{self.max_document_bytes} a share keeps")  # fmt: skip
        with self._lock:
            if key in self._docs:
                self._docs.move_to_end(key)
                return key
            self._docs[key] = raw
            self._bytes += len(raw)
            while len(self._docs) > self.max_documents or self._bytes > self.max_total_bytes:
                _, old = self._docs.popitem(last=False)
                self._bytes -= len(old)
        return key

    def get(self, key: str) -> dict[str, Any] | None:
        """The document stored under ``key`` (None: unknown or dropped)."""
        if not ID_PATTERN.match(key):
            return None
        with self._lock:
            raw = self._docs.get(key)
        return None if raw is None else json.loads(raw)

    def __len__(self) -> int:
        with self._lock:
            return len(self._docs)
