"""Numba's disk cache dropped when a kernel's sources changed (:func:`drop_if_changed`).

Numba keys a cached kernel on its own file only: a kernel that calls one from another file
(the fused step calls the check in ``_lp``) keeps its compiled copy of the old callee when only
the callee's file changes. An installed package changes all its files together; a working tree
does not. So the first load of a process compares a digest of every kernel source with the one
the cache was built from and, when they differ, removes the cache's indexes (the next calls
compile, as on a fresh machine).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType


def _digest(files: Iterable[Path]) -> str:
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def drop_if_changed(modules: Iterable[ModuleType], sources: Iterable[Path], tag: str) -> bool:
    """Remove the cache indexes of every numba kernel of ``modules`` when ``sources`` differ
    from the sources the cache was built from (a stamp file ``tag`` in numba's cache
    directory); True when it did. Called before any of those kernels runs."""
    kernels = [v for m in modules for v in vars(m).values()
               if hasattr(v, "py_func") and getattr(v, "_cache", None) is not None]  # fmt: skip
    paths = {Path(k._cache._cache_path) for k in kernels}
    if not kernels or len(paths) != 1:
        return False
    stamp = paths.pop() / f"{tag}.sources"
    digest = _digest(sources)
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    dropped = False
    for k in kernels:
        index = k._cache._cache_file._index_path
        if os.path.exists(index):
            os.remove(index)
            dropped = True
    try:
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only cache: numba then compiles in memory anyway
        pass
    return dropped
