"""Sweeps: a spec's cells (headless runs or raw problems) on local workers or Ray, one row each.

``taskstack sweep SPEC.yaml --out DIR`` (:mod:`.cli`); the spec (:mod:`.spec`) expands into
cells (:mod:`.cells`) that every engine runs through :func:`.worker.execute`: the local pool
(:mod:`.local_pool`) or Ray (:mod:`.ray_engine`, an optional extra). :mod:`.runner` resumes,
retries and writes the table (:mod:`.table`), the summary and plots (:mod:`.summary`).
The names below load on first use, so ``taskstack sweep --help`` imports no numpy.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_WHERE = {
    "Cell": "cells", "expand": "cells", "SweepReport": "runner", "run_sweep": "runner",
    "SpecError": "spec", "SweepSpec": "spec", "load_spec": "spec", "parse_spec": "spec",
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_WHERE[name]}"), name)


__all__ = sorted(_WHERE)
