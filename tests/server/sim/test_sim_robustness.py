"""The session survives stack/solver changes every step and an infeasible hard level."""

from __future__ import annotations

import numpy as np
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.server.sim.headless import run_preset
from taskstack.server.sim.session import Session
from taskstack.stack import StackDocument
from taskstack.tolerances import LP_PRIMAL_FEASIBILITY

from tests.server.sim.conftest import A_MAX, CLEARANCE, TOL_HARD


def _variants(doc: StackDocument) -> list[StackDocument]:
    """The preset stack, its progress levels swapped, and one without the right progress."""
    data = doc.model_dump(mode="python")
    swapped = dict(data, name="swapped")
    swapped["levels"] = [*data["levels"][:3], data["levels"][4], data["levels"][3]]
    shorter = dict(data, name="shorter", levels=data["levels"][:4])
    gamma = dict(data, name="gamma")
    gamma["solver"] = dict(data["solver"], gamma=400.0)
    return [doc, *(StackDocument.model_validate(d) for d in (swapped, shorter, gamma))]


def test_stack_change_every_step(dual_arm):
    docs = _variants(dual_arm.stack)
    methods = [Method.WLP, Method.WLP_ADAPTIVE, Method.SLP]

    def change(session: Session, k: int) -> None:
        session.set_stack(docs[k % len(docs)])
        if k % 10 == 0:
            session.set_solver(SolverSettings(methods[(k // 10) % len(methods)], Regularization.L1))

    run = run_preset(dual_arm, duration=0.4, on_step=change)
    m = run.metrics
    assert m.steps == 80
    assert m.failures == 0, [e for e in run.events if e.kind == "solve_failed"][:3]
    kinds = [e.kind for e in run.events]
    assert kinds.count("stack_changed") == 80 and "compile_failed" not in kinds
    assert m.hard_violation_max <= TOL_HARD
    assert m.min_distance >= CLEARANCE - 1e-3
    # every step's level set is the one set before it (never half-applied)
    for k, r in enumerate(run.records):
        expected = [lv.name for lv in docs[k % len(docs)].levels[1:]] + ["regularization"]
        assert list(r.level_names) == expected


def _infeasible(doc: StackDocument) -> StackDocument:
    """The hard level also demands 5 m/s of the left tool: impossible at 50 °/s."""
    data = doc.model_dump(mode="python")
    hard = dict(data["levels"][0])
    hard["tasks"] = [*hard["tasks"], {"name": "impossible", "type": "frame_linear_velocity",
                                      "frame": "left_tool", "axes": "xyz",
                                      "target": [5.0, 5.0, 5.0]}]  # fmt: skip
    return StackDocument.model_validate(dict(data, name="infeasible", levels=[hard,
                                             *data["levels"][1:]]))  # fmt: skip


def test_infeasible_stack_mid_run_slows_to_rest_and_recovers(dual_arm):
    bad, good = _infeasible(dual_arm.stack), dual_arm.stack
    on, off = 40, 90  # steps: infeasible from `on` until `off`

    def inject(session: Session, k: int) -> None:
        if k == on:
            session.set_stack(bad)
        elif k == off:
            session.set_stack(good)

    run = run_preset(dual_arm, duration=0.6, on_step=inject)
    recs, m = run.records, run.metrics
    assert m.steps == 120  # the run continued
    assert m.failures == off - on
    assert m.failure_statuses == {"infeasible_hard": off - on}
    assert all(not r.ok for r in recs[on:off]) and all(r.ok for r in recs[off:])
    speed = np.array([np.abs(r.qdot_cmd).max() for r in recs])
    assert speed[on - 1] > 0.05  # it was moving
    assert np.all(np.diff(speed[on - 1 : off]) <= 1e-12)  # never speeds up while failing
    assert speed[off - 1] == 0.0  # commanded to rest
    assert np.abs(recs[off - 1].qdot_meas).max() < 5e-3  # and the plant is at rest
    qdot = np.array([r.qdot_cmd for r in recs])
    # rate-bounded: the LP holds the bound to its feasibility tolerance, the safe stop exactly
    assert np.abs(np.diff(qdot, axis=0)).max() <= A_MAX * m.ts + LP_PRIMAL_FEASIBILITY
    assert m.joint_limit_violation_max <= 1e-9
    assert m.min_distance >= CLEARANCE - 1e-3
    assert all(np.isnan(v) for v in recs[on].violations)
    assert "infeasible_hard" in recs[on].event
