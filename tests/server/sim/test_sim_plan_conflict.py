"""An infeasible hard level is told by task and joint: at edit time and for a failed step."""

from __future__ import annotations

import pytest
from taskstack.hlp.rows import Block, RowRef
from taskstack.presets import load_preset
from taskstack.server.sim.plan import StackRefused, conflict_tasks, describe_conflict
from taskstack.server.sim.session import Session

JOINT = "left_joint4"


@pytest.fixture(scope="module")
def session() -> Session:
    return Session(load_preset("dual_arm_assembly"), measure_every_step=False)


def _with_limit(session: Session, lower: float, upper: float, *, rate_bound: float | None = None,
                drop: str | None = None) -> dict:  # fmt: skip
    """The preset's stack plus ``pl_x`` on JOINT (optionally without task ``drop``)."""
    data = session.document.model_dump(mode="python")
    hard = data["levels"][0]["tasks"]
    hard[:] = [t for t in hard if t["name"] != drop]
    hard.append({"name": "pl_x", "type": "joint_position_limit", "joints": [JOINT],
                 "lower": lower, "upper": upper})  # fmt: skip
    data["solver"]["rate_bound"] = rate_bound
    return data


def _q(session: Session) -> float:
    q, _ = session.read_state()
    return float(q[session.robot.joint_position_index(JOINT)])


def test_a_limit_that_excludes_the_current_position_is_refused_by_name(session) -> None:
    """The refusal names pl_x on its joint with q and the acceleration limit that cannot help."""
    q = _q(session)
    plan = session.compile(_with_limit(session, q + 0.5, q + 1.0))
    with pytest.raises(StackRefused) as err:
        session.check(plan)
    ((field, msg),) = err.value.errors
    assert field == "levels.0"
    assert f"pl_x[{JOINT}]: q = " in msg and "outside" in msg
    assert "cannot bring it back within one step" in msg
    tasks = {(m.task, m.joint) for m in err.value.conflict}
    assert tasks == {("pl_x", JOINT), ("acceleration_limits", JOINT)}


def test_a_rate_bound_that_cannot_reach_the_limit_box_is_named(session) -> None:
    """Without acceleration limits, solver.rate_bound 5 is what cannot reach the box."""
    q = _q(session)
    plan = session.compile(_with_limit(session, q + 0.05, q + 1.0, rate_bound=5.0,
                                       drop="acceleration_limits"))  # fmt: skip
    with pytest.raises(StackRefused) as err:
        session.check(plan)
    assert "the rate bound 5.0 rad/s² cannot bring it back" in err.value.errors[0][1]
    assert {m.task for m in err.value.conflict} == {"pl_x", "rate_bound"}


def test_a_failed_step_is_described_by_task_and_joint(session) -> None:
    """The run-time path: the filled problem fails on a column bound; describe_conflict names
    the tasks behind it, one message per member of infeasible_rows."""
    q = _q(session)
    plan = session.compile(_with_limit(session, q - 1.0, q - 0.5))
    res = session.solver.solve(plan.stack.fill(session.stack_state()))
    assert res.status.value == "infeasible_hard"
    messages = describe_conflict(plan, res.infeasible_rows)
    assert len(messages) == len(res.infeasible_rows)
    assert any(m.startswith(f"pl_x[{JOINT}]: q = ") for m in messages), messages
    assert {t.task for t in conflict_tasks(plan, res.infeasible_rows)} >= {"pl_x"}


def test_an_inverted_limit_at_run_time_is_told_as_such(session) -> None:
    """A task whose own bounds cross (built past validation) is the conflict alone."""
    plan = session.compile(_with_limit(session, -1.0, 1.0))
    task = next(t for t in plan.stack.hard.tasks if t.name == "pl_x")
    task.lower[:] = 1.5
    task._limit2[1] = 1.5  # its kept (upper, lower) vector
    plan.stack.refresh()  # changed in place: the fused fill's tables read again
    res = session.solver.solve(plan.stack.fill(session.stack_state()))
    assert res.status.value == "infeasible_hard"
    assert describe_conflict(plan, res.infeasible_rows) == (
        f"pl_x[{JOINT}]: lower 1.5 > upper 1.0",
    )


def test_a_hard_row_is_named_by_its_task_label(session) -> None:
    """A general hard row (not a bound) is its task's own row label."""
    data = session.document.model_dump(mode="python")
    data["levels"][0]["tasks"].append(
        {
            "name": "tool_v",
            "type": "frame_linear_velocity",
            "frame": "left_tool",
            "axes": "z",
            "target": [0.0],
        }
    )
    plan = session.compile(data)
    plan.stack.fill(session.stack_state())
    assert describe_conflict(plan, [RowRef(Block.HARD, 0)]) == ("tool_v[vz]",)
    (member,) = conflict_tasks(plan, [RowRef(Block.HARD, 0)])
    assert (member.task, member.row, member.joint) == ("tool_v", 0, None)
