"""A stack whose DT fold would be too large is refused at install, naming ``solver.method``."""

from __future__ import annotations

import copy

import pytest
from taskstack.server.sim.session import Session, StackRefused


def deeper(doc: dict, copies: int) -> dict:
    """``doc`` with ``copies`` more copies of its path-following level (renamed)."""
    doc = copy.deepcopy(doc)
    for k in range(copies):
        level = copy.deepcopy(doc["levels"][2])
        level["name"] = f"paths {k}"
        for task in level["tasks"]:
            task["name"] = f"{task['name']}_{k}"
        doc["levels"].append(level)
    return doc


def test_dt_refuses_a_deep_stack_and_other_methods_run_it(dual_arm) -> None:
    session = Session(dual_arm)
    base = session.document.model_dump(mode="json")
    doc = deeper(base, 10)
    doc["solver"].update(method="dt", regularization="l1")
    with pytest.raises(StackRefused) as info:
        session.check(session.compile(doc))
    ((field, message),) = info.value.errors
    assert field == "solver.method" and message.startswith("DT refused") and "rows" in message
    doc["solver"]["method"] = "wlp-adaptive"
    plan = session.compile(doc)
    session.check(plan)
    session.install(plan)
    assert session.step().status == "optimal"
    shallow = copy.deepcopy(base)
    shallow["solver"]["method"] = "dt"
    session.check(session.compile(shallow))  # the preset's own depth folds well
