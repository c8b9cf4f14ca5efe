"""What part of its script a preset is in at time t: a timeline segment or an assembly cycle.

The page's top bar names it next to the preset's description, and it must say the same as the
steps the stream reports, so it is computed where they are (the loop) and sent with its status:

- a preset following its ``timeline``: the segment in force (numbered from 1, as the letter
  counts them), its span and its priority order;
- a stack with a periodic ``progress_rate`` task (the dual-arm assembly runs back and forth):
  the cycle, whether the progress runs forward (assembling) or back (returning), the span;
- otherwise none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from taskstack.presets import Preset
from taskstack.stack.document import StackDocument


@dataclass(frozen=True)
class Phase:
    """A named span of the preset's script.

    Attributes:
        kind: ``segment`` (a timeline's) or ``cycle`` (a periodic progress rate's).
        index: 1-based: the segment's number, or the cycle's.
        count: the number of segments (None for cycles: they repeat).
        name: what the span does, e.g. ``S2 ≻ S1 ≻ S3`` or ``assembling (progress forward)``.
        since: when the span began [s].
        until: when it ends [s] (None: the last segment lasts).
    """

    kind: str
    index: int
    count: int | None
    name: str
    since: float
    until: float | None


def _order(doc: StackDocument) -> str:
    return " ≻ ".join(level.name for level in doc.levels[1:])


def timeline_phase(preset: Preset, segment: int) -> Phase:
    """The timeline segment ``segment`` (0-based, as the session counts) as a phase."""
    starts = [e.t_start for e in preset.timeline or []]
    until = starts[segment + 1] if segment + 1 < len(starts) else None
    doc = preset.segments[segment]
    return Phase("segment", segment + 1, len(starts), _order(doc), starts[segment], until)


def cycle_phase(doc: StackDocument, t: float) -> Phase | None:
    """The half-period of the first periodic progress rate of ``doc`` at ``t`` [s], or None."""
    periods = (getattr(task, "period", None) for level in doc.levels for task in level.tasks
               if task.type == "progress_rate")  # fmt: skip
    period = next((float(p) for p in periods if p), None)
    if period is None:
        return None
    half = 0.5 * period
    n = math.floor(t / half + 1e-9)  # half-periods completed (1e-9: t on a boundary is after it)
    forward = n % 2 == 0
    name = "assembling (progress forward)" if forward else "returning (progress back)"
    return Phase("cycle", n // 2 + 1, None, name, n * half, (n + 1) * half)


def phase_at(
    preset: Preset, doc: StackDocument, t: float, segment: int, timeline: bool
) -> Phase | None:
    """The phase in force: the timeline's segment while it is followed, else a cycle."""
    if timeline and preset.timeline:
        return timeline_phase(preset, segment)
    return cycle_phase(doc, t)
