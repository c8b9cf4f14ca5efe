"""The live session: the simulation loop in a process of its own, and its handle.

::

    from taskstack.server.live import LiveClient
    live = LiveClient("dual_arm_assembly")      # starts the loop process
    live.edit(lambda doc: edits.move_level(doc, 1, 2))
    live.stop()

See :mod:`taskstack.server.live.loop` (the loop process),
:mod:`taskstack.server.live.client` (the handle in the
API process), :mod:`taskstack.server.live.protocol` (the typed channel between them).
"""

from taskstack.server.live.client import LiveClient, LoopError
from taskstack.server.live.protocol import GHOST, MAIN, SimStatus, StackView

__all__ = ["GHOST", "MAIN", "LiveClient", "LoopError", "SimStatus", "StackView"]
