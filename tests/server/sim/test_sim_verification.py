"""Telemetry says how adaptive WLP verified each step, and what the sparsest answer is."""

from __future__ import annotations

from taskstack.hlp.result import Verification
from taskstack.hlp.settings import Method, Regularization, SolverSettings
from taskstack.presets import load_preset
from taskstack.server.sim.session import Session

VERIFICATIONS = {v.value for v in Verification}


def test_adaptive_steps_report_their_verification() -> None:
    s = Session(
        load_preset("dual_arm_assembly"),
        solver=SolverSettings(Method.WLP_ADAPTIVE, Regularization.L1),
    )
    records = [s.step() for _ in range(30)]
    assert all(r.ok for r in records)
    seen = {r.verification for r in records}
    assert seen <= VERIFICATIONS and "verified" in seen
    assert records[-1].to_json()["verification"] in VERIFICATIONS


def test_other_methods_report_no_verification() -> None:
    s = Session(
        load_preset("dual_arm_assembly"), solver=SolverSettings(Method.WLP, Regularization.L1)
    )
    assert s.step().verification is None


def test_the_dual_arm_preset_knows_its_optimum() -> None:
    assert load_preset("dual_arm_assembly").joints_actuated_optimum == 10
