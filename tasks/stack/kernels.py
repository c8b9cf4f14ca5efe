"""Compiled row and bound writers of the control loop's task types (numba, cached on disk).

Inside a control step a numpy call costs about the same however small its arrays, and a
task's rows took 3–6 of them. Each kernel writes one task's rows (or bounds) into the stack's
buffers in one call (figures: docs/BENCHMARKS.md, step), with the same
floating-point operations in the same order as the task's numpy ``write_rows`` /
``compute_bounds``, which stay the reference (:class:`~taskstack.stack.build.CompiledStack`
``compiled=False``, or ``TASKSTACK_KERNELS=numpy`` as for the solver's kernels): the rows
agree to the last bit, except where numpy's dot products go through BLAS (within
``STACK_KERNEL_ROWS``; tests/stack/test_stack_kernels.py). ``stack_fill`` runs them for a
whole stack in one call (:mod:`taskstack.stack.fused`). The kernels (``_row_kernels``)
and numba are imported on first use, compiled once per machine and loaded from the disk
cache afterwards; :func:`warm_up` does it ahead of a live loop.
"""

from __future__ import annotations

import os
import time
from typing import Any

_NAMES = ("jacobian_rows", "path_rows", "collision_row", "symmetric_bounds", "position_bounds",
          "box_of_entries", "stack_fill", "frame_jacobians")  # fmt: skip


def enabled() -> bool:
    """The default of ``CompiledStack.compiled``: False with ``TASKSTACK_KERNELS=numpy``."""
    return os.environ.get("TASKSTACK_KERNELS", "numba").strip().lower() != "numpy"


def _load() -> None:
    from taskstack.stack import _row_kernels

    for name in _NAMES:
        globals()[name] = getattr(_row_kernels, name)


def __getattr__(name: str) -> Any:
    """A kernel, numba imported and the kernels loaded on the first one asked for."""
    if name not in _NAMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    _load()
    return globals()[name]


def warm_up() -> float:
    """Load every kernel from the disk cache, compiling what is not cached yet (the first run
    on a machine); returns the time it took [s]."""
    t0 = time.perf_counter()
    from taskstack.stack import _row_kernels

    _row_kernels.warm_up()
    _load()
    return time.perf_counter() - t0
