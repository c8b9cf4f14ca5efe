"""The phase a preset is in: timeline segments numbered as the letter does, assembly cycles."""

from __future__ import annotations

import pytest
from taskstack.presets import load_preset
from taskstack.server.sim.phase import cycle_phase, phase_at, timeline_phase


def test_timeline_segments_are_numbered_from_one_with_their_span_and_order() -> None:
    """At t = 3.38 s the didactical preset is in its fourth (last) segment, 3 s on."""
    preset = load_preset("didactical")
    seg = preset.segment_index(3.38)
    phase = phase_at(preset, preset.stack_at(3.38), 3.38, seg, True)
    assert phase is not None
    assert (phase.kind, phase.index, phase.count) == ("segment", 4, 4)
    assert (phase.since, phase.until) == (3.0, None)
    assert phase.name == "vy_zero ≻ vx_stretch"
    assert timeline_phase(preset, 1).name == "S2 ≻ S1 ≻ S3"
    assert timeline_phase(preset, 1).until == 2.0


@pytest.mark.parametrize(
    ("t", "index", "forward", "since"),
    [(0.0, 1, True, 0.0), (4.99, 1, True, 0.0), (5.0, 1, False, 5.0), (12.5, 2, True, 10.0)],
)
def test_assembly_cycles_forward_then_back(
    t: float, index: int, forward: bool, since: float
) -> None:
    """The dual-arm progress runs forward for 5 s, back for 5 s: cycle and direction by t."""
    preset = load_preset("dual_arm_assembly")
    phase = cycle_phase(preset.stack, t)
    assert phase is not None
    assert (phase.kind, phase.index, phase.since, phase.until) == (
        "cycle",
        index,
        since,
        since + 5.0,
    )
    assert phase.name.startswith("assembling" if forward else "returning")


def test_no_phase_without_timeline_or_cycle() -> None:
    """The interactive preset has neither: no phase; an edited didactical stack has none either."""
    preset = load_preset("interactive")
    assert phase_at(preset, preset.stack, 1.0, 0, False) is None
    didactical = load_preset("didactical")
    assert phase_at(didactical, didactical.stack_at(1.0), 1.0, 0, False) is None
