"""A failed step applies its hard level solved alone (closest to the brake), or brakes when the
hard level is infeasible at the state, and says which (server/sim/safe_stop.py)."""

from __future__ import annotations

import numpy as np
import pytest
from taskstack.hlp.methods.common import Outcome
from taskstack.hlp.model import BackendStatus
from taskstack.hlp.problem import HierarchicalProblem, Rows
from taskstack.hlp.solver import Solver
from taskstack.presets import Preset, load_preset
from taskstack.server.sim.headless import run_preset
from taskstack.server.sim.metrics import compute_metrics
from taskstack.server.sim.safe_stop import Fallback, HardLevelLP
from taskstack.server.sim.session import Session
from taskstack.stack import StackDocument
from taskstack.tolerances import HARD_LEVEL_APPLIED

from tests.server.sim.test_sim_robustness import _infeasible

PRESETS = ("dual_arm_assembly", "interactive")


class FailingMethod:
    """A method whose every solve ends in a solver error."""

    def solve(self, el: object, tally: object) -> Outcome:
        return Outcome(BackendStatus.ERROR, None, "forced failure")


def hard_safety(doc: StackDocument) -> StackDocument:
    """The preset's safety level (tools vertical, clearance) moved into its hard level: hard
    rows the brake leaves as soon as the joints slow unevenly."""
    data = doc.model_dump(mode="python")
    levels = data["levels"]
    hard = dict(levels[0], tasks=[*levels[0]["tasks"], *levels[1]["tasks"]])
    return StackDocument.model_validate(dict(data, name="hard_safety", levels=[hard,
                                             *levels[2:]]))  # fmt: skip


def moving_session(name: str, **options: object) -> Session:
    """A session of preset ``name`` with its safety level hard, after 0.5 s of solved steps."""
    preset = load_preset(name)
    session = Session(preset, **options)  # type: ignore[arg-type]
    session.install(session.compile(hard_safety(preset.stack)))
    recs = session.run(100)
    assert all(r.ok for r in recs)
    return session


def assert_inside_hard_level(recs: list) -> None:
    for r in recs:
        assert r.fallback == Fallback.HARD_LEVEL and r.hard_satisfiable is True, r.event
        assert r.hard_violation <= HARD_LEVEL_APPLIED, (r.step, r.hard_violation_by_task)
        assert r.joint_limit_violation <= HARD_LEVEL_APPLIED


@pytest.mark.parametrize("name", PRESETS)
def test_solver_errors_apply_commands_inside_the_hard_level(name: str) -> None:
    """Every step of a solver that always fails applies a command meeting every hard row and
    bound (joint limits, rate box) to the solved steps' tolerance, and the robot comes to
    rest; on the dual arm the brake alone would have left the hard rows."""
    session = moving_session(name)
    good = session.solver
    session.solver = Solver(settings=good.settings, implementation=FailingMethod())
    brake_x = np.zeros(session.compiled.layout.n)
    brake_x[: session.robot.nv] = session.safe_command(session.qdot_prev)
    problem = session.compiled.fill(session.stack_state())
    brake_violation = problem.hard_violation(brake_x)
    recs = session.run(150)
    assert_inside_hard_level(recs)
    assert session.failures == 150
    assert "safe stop: hard_level" in recs[0].event
    assert np.abs(recs[-1].qdot_cmd).max() < 1e-6  # it stopped
    if name == "dual_arm_assembly":
        assert brake_violation > 1e-3  # the old safe stop would have broken the hard level


@pytest.mark.parametrize("name", PRESETS)
def test_a_time_limit_of_zero_stops_inside_the_hard_level(name: str) -> None:
    """With no time for the solve (every step ``time_limit``) the hard-level LP, not bound by
    the solve's budget, still holds every hard row and bound."""
    session = moving_session(name)
    session.solver.time_limit_s = 1e-9 * session.ts
    recs = session.run(60)
    assert {r.status for r in recs} == {"time_limit"}
    assert_inside_hard_level(recs)


def test_an_infeasible_hard_level_brakes_and_names_its_conflict(dual_arm: Preset) -> None:
    """A hard level infeasible at the state brakes (within the acceleration limits), says so
    and names the conflict on every step of the streak; the metrics keep its violation out of
    the misses."""
    on = 40

    def inject(session: Session, k: int) -> None:
        if k == on:
            session.set_stack(_infeasible(dual_arm.stack))

    run = run_preset(dual_arm, duration=0.4, on_step=inject)
    failed = run.records[on:]
    assert all(r.fallback == Fallback.BRAKE and r.hard_satisfiable is False for r in failed)
    assert all(r.conflict and r.conflict == failed[0].conflict for r in failed)
    assert [c["task"] for c in failed[0].conflict if c["task"] == "impossible"]
    assert all(c["message"] for c in failed[0].conflict)
    assert "safe stop: brake" in failed[0].event
    m = run.metrics
    assert m.fallback_steps == {"none": on, "brake": len(failed)}
    assert m.hard_violation_max_by_fallback["brake"] > 1.0  # 5 m/s asked: unavoidable
    assert m.hard_level_misses == 0


def test_metrics_count_a_fallback_off_the_hard_level_as_a_miss() -> None:
    """A safe stop outside a satisfiable hard level is a miss (the metric can fail)."""
    session = moving_session("dual_arm_assembly")
    session.solver = Solver(settings=session.solver.settings, implementation=FailingMethod())
    # the safe stop as it was: the brake, whatever the hard level says
    session._safe_stop = lambda problem, res: (_brake_x(session), None)  # type: ignore[method-assign]
    recs = session.run(20)
    m = compute_metrics(recs, preset="x", method="m", regularization="r", ts=session.ts,
                        wall_time_s=1.0)  # fmt: skip
    assert m.fallback_steps == {"brake": 20}
    assert m.hard_level_misses > 0


def _brake_x(session: Session) -> np.ndarray:
    x = np.zeros(session.compiled.layout.n)
    x[: session.robot.nv] = session.safe_command(session.qdot_prev)
    return x


def test_hard_level_lp_is_the_l1_closest_point() -> None:
    """On small random hard levels the LP's point meets the rows and box and is no farther in
    ℓ1 from the target than any feasible point found by a fresh, independent LP (scipy)."""
    from scipy.optimize import linprog

    rng = np.random.default_rng(7071)
    lp = HardLevelLP()
    checked = 0
    for _ in range(40):
        n, m = int(rng.integers(2, 7)), int(rng.integers(1, 5))
        A = rng.normal(size=(m, n))
        x0 = rng.uniform(-1, 1, n)
        lb, ub = A @ x0 - rng.uniform(0, 0.3, m), A @ x0 + rng.uniform(0, 0.3, m)
        problem = HierarchicalProblem(n=n, levels=(), hard=Rows(A, lb, ub),
                                      x_lb=np.full(n, -1.5), x_ub=np.full(n, 1.5))  # fmt: skip
        b = rng.uniform(-2, 2, n)
        ans = lp.solve(problem, b)
        assert ans.x is not None and ans.feasible is True
        assert problem.hard_violation(ans.x) <= 1e-8
        # independent: min 1ᵀt, t ≥ ±(x − b), same rows and box
        c = np.r_[np.zeros(n), np.ones(n)]
        eye = np.eye(n)
        A_ub = np.block([[eye, -eye], [-eye, -eye], [A, np.zeros((m, n))],
                         [-A, np.zeros((m, n))]])  # fmt: skip
        b_ub = np.r_[b, -b, ub, -lb]
        ref = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(-1.5, 1.5)] * n + [(0, None)] * n)
        assert ref.status == 0
        assert np.abs(ans.x - b).sum() <= ref.fun + 1e-7
        checked += 1
    assert checked == 40


def test_hard_level_lp_reports_an_infeasible_hard_level() -> None:
    """Contradicting rows or crossed bounds: no x, and the hard level said infeasible."""
    lp = HardLevelLP()
    rows = Rows(np.array([[1.0, 0.0], [1.0, 0.0]]), np.array([1.0, -np.inf]),
                np.array([np.inf, 0.0]))  # fmt: skip
    ans = lp.solve(HierarchicalProblem(n=2, levels=(), hard=rows), np.zeros(2))
    assert ans.x is None and ans.feasible is False
    crossed = HierarchicalProblem(n=2, levels=(), hard=Rows.empty(2),
                                  x_lb=np.array([0.0, 1.5]), x_ub=np.array([1.0, 1.0]))  # fmt: skip
    ans = lp.solve(crossed, np.zeros(2))
    assert ans.x is None and ans.feasible is False and "x[1]" in ans.message
