"""The garbage collector kept out of the control step.

CPython's cyclic collector stops the process for a full (generation 2) collection, which walks
every tracked object. A loop process holds ~92 000 of them after start-up (MuJoCo, Pinocchio,
pydantic and numpy modules, the compiled stack), and a full collection of that heap took
20–25 ms — 4–5 control periods — measured in the live loop's process (dual-arm preset). It
comes unannounced, whenever enough objects have survived to the oldest generation: in the
``wlp``-ℓ2 replay of ``taskstack bench step`` one such collection (31 ms) landed inside a
single DAQP call of four iterations.

:func:`settle_heap` is called once a loop is built: it collects, then *freezes* what survived
(``gc.freeze``: those objects stay alive and reference-counted as before, but no collection
walks them again). After it, in the same process and 2000 steps later, a full collection took
0.1–0.3 ms. What the loop allocates afterwards is collected as usual; the price is that a
start-up object which later becomes part of an unreachable cycle is never freed (start-up
objects live as long as the process).
"""

from __future__ import annotations

import gc


def settle_heap() -> int:
    """Collect everything collectable, then exempt the survivors from later collections.

    Returns:
        How many objects are now frozen (``gc.get_freeze_count()``).
    """
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


__all__ = ["settle_heap"]
