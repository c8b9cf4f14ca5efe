"""`taskstack bench pivots`: the pivots on and off side by side on one recorded sequence."""

from __future__ import annotations

from taskstack.benchmarks import kept_pivots as bench
from taskstack.hlp.backends import kept_pivots
from taskstack.hlp.settings import Method


def test_the_off_side_never_pivots_and_the_switch_is_restored() -> None:
    """Both sides report one row each; the side without pivots has no pivot outcome at all and
    runs HiGHS more often (the start of the run moves the LP), and the switch is on again."""
    states = bench.record_sequence(80)
    on, off = bench.compare(states, Method.WLP, block=20)
    assert (on["pivots"], off["pivots"]) == ("on", "off")
    outcomes = [k for k in off if k.startswith("pivots_")]
    assert len(outcomes) == kept_pivots.PIVOT_OUTCOMES
    assert all(off[k] == 0 for k in outcomes) and off["pivoted_per_1000_steps"] == 0.0
    assert on["pivoted_per_1000_steps"] > 0.0
    assert on["highs_runs_per_1000_steps"] < off["highs_runs_per_1000_steps"]
    assert kept_pivots.enabled()
