"""The safe stop's fallback and the run-time conflict reach the API models and the WebSocket
message as typed fields, with the loop's tally of every applied command."""

from __future__ import annotations

import dataclasses

from taskstack.server.api.models import SimStatusModel, TelemetryRecord
from taskstack.server.api.ws_models import StepMessage, TelemetryMessage
from taskstack.server.live.client import _record_message
from taskstack.server.live.loop import Loop, LoopConfig
from taskstack.server.sim.session import Session
from taskstack.stack import StackDocument

from tests.server.api.conftest import PRESET


def _infeasible(doc: StackDocument) -> StackDocument:
    """The hard level also demands 5 m/s of the left tool: impossible at 50 °/s."""
    data = doc.model_dump(mode="python")
    hard = dict(data["levels"][0])
    hard["tasks"] = [*hard["tasks"], {"name": "impossible", "type": "frame_linear_velocity",
                                      "frame": "left_tool", "axes": "xyz",
                                      "target": [5.0, 5.0, 5.0]}]  # fmt: skip
    return StackDocument.model_validate(dict(data, levels=[hard, *data["levels"][1:]]))


def test_a_run_time_conflict_is_typed_in_the_status_record_and_message() -> None:
    """Steps of a stack whose hard level is infeasible (set without the install check) brake;
    the record, the step message and the loop status say so and name the conflict's tasks,
    and the whole message validates against the published schema (extra fields forbidden)."""
    loop = Loop(LoopConfig(PRESET, paused=True))
    main: Session = loop.main
    main.solve_budget = None  # no wall-time limit: the same steps on a loaded machine
    main.solver.time_limit_s = None
    for _ in range(5):
        loop.step_all()
    main.set_stack(_infeasible(main.document))
    for _ in range(4):
        loop.step_all()
    rec = main.telemetry.latest()
    assert rec is not None and rec.fallback == "brake" and rec.hard_satisfiable is False
    record = TelemetryRecord.model_validate(rec.to_json())
    assert record.fallback == "brake"
    assert "impossible" in {c.task for c in record.conflict}
    status = SimStatusModel(**dataclasses.asdict(loop.status()))
    assert status.applied["none"].steps == 5 and status.applied["brake"].steps == 4
    assert status.applied["brake"].misses == 0 and status.applied["none"].misses == 0
    step = _record_message(rec)
    StepMessage.model_validate(step)
    message = TelemetryMessage.model_validate({
        "type": "telemetry", "events": [], "loop_late": False, "late_s": 0.0, "running": True,
        "applied": {k: dataclasses.asdict(v) for k, v in loop.status().applied.items()}, **step,
    })  # fmt: skip
    assert message.fallback == "brake"  # type: ignore[attr-defined]
    assert message.conflict and all(c.message for c in message.conflict)  # type: ignore[attr-defined]
