"""The live solve budget: a fraction of Ts with a floor in time, so a 1 kHz loop's cold steps
get the time a few pivots take (server/sim/session.py)."""

from __future__ import annotations

import pytest
from taskstack.presets import load_preset
from taskstack.server.sim.session import MIN_SOLVE_TIME, SOLVE_BUDGET, Session


@pytest.mark.parametrize(("preset", "expected"), [
    ("dual_arm_assembly", SOLVE_BUDGET * 0.005),
    ("dual_arm_assembly_1khz", MIN_SOLVE_TIME),
])  # fmt: skip
def test_the_solve_budget_is_a_share_of_ts_above_a_floor(preset: str, expected: float) -> None:
    """At Ts = 5 ms the budget is 0.4·Ts; at 1 ms the floor, above 0.4·Ts and below Ts."""
    session = Session(load_preset(preset), solve_budget=SOLVE_BUDGET)
    assert session.ts == pytest.approx(0.005 if preset == "dual_arm_assembly" else 0.001)
    assert session.solver.time_limit_s == pytest.approx(expected)
    assert SOLVE_BUDGET * session.ts <= session.solver.time_limit_s < session.ts


def test_prime_keeps_the_answer_of_the_next_step() -> None:
    """Priming (as the loop does on resume) solves unapplied: the next step's command is the one
    an unprimed session computes from the same state."""
    primed, plain = (Session(load_preset("dual_arm_assembly")) for _ in range(2))
    for _ in range(20):
        primed.step()
        plain.step()
    primed.prime()
    a, b = primed.step(), plain.step()
    assert a.qdot_cmd == pytest.approx(b.qdot_cmd, abs=1e-9)
