"""The garbage collector kept out of the control step.

CPython's cyclic collector stops the process for a full (generation 2) collection, which walks
every tracked object; a loop process holds tens of thousands of them after start-up (MuJoCo,
Pinocchio, pydantic, numpy, the compiled stack), so one full collection costs several control
periods and comes unannounced, e.g. inside a single QP call (figures: docs/BENCHMARKS.md).

:func:`settle_heap` is called once a loop is built: it collects, then *freezes* what survived
(``gc.freeze``: those objects stay alive and reference-counted, but no collection walks them
again); what the loop allocates afterwards is collected as usual. The price: a start-up object
that later becomes part of an unreachable cycle is never freed (start-up objects live as long
as the process).
"""

from __future__ import annotations

import gc


def settle_heap() -> None:
    """Collect everything collectable, then exempt the survivors from later collections.

    It does not count the frozen objects (``gc.get_freeze_count()`` walks every one of them):
    a sweep worker settles its heap once per cell.
    """
    gc.collect()
    gc.freeze()


__all__ = ["settle_heap"]
