"""The live loop's stack versions: a step runs the stack of the version it reports, versions
only grow (installs, timeline segments, resets, preset switches), and an install whose result
equals the stack in force, or that declares other progress variables, goes in like any other."""

from __future__ import annotations

from taskstack.server.live import protocol as p
from taskstack.server.live.loop import Loop, LoopConfig
from taskstack.stack import StackDocument, edits


def _loop(preset: str) -> Loop:
    loop = Loop(LoopConfig(preset, paused=True))
    for session in loop.sessions.values():
        session.set_solve_budget(None)  # the same steps on a loaded machine
    return loop


def _level_names(doc: StackDocument) -> tuple[str, ...]:
    return tuple(lv.name for lv in doc.levels[1:])


def test_a_no_op_edit_on_an_all_disabled_stack_is_installed() -> None:
    """Every task disabled, then the same document again (a no-op patch, a solver change):
    both install at a new version instead of failing on the plans' comparison."""
    loop = _loop("interactive_ur5")
    doc = loop.main.document
    for spec in [t for lv in doc.levels for t in lv.tasks]:
        doc = edits.patch_task(doc, spec.name, enabled=False)
        loop.install(doc, loop.version)
    loop.step_all()
    before = loop.version
    view = loop.install(edits.patch_task(doc, "position_limits", enabled=False), loop.version)
    assert view.version == before + 1
    view = loop.install(edits.set_solver(doc, {"method": "wlp-adaptive"}), loop.version)
    assert view.version == before + 2 and loop.main.solver_settings.method.value == "wlp-adaptive"
    assert loop.main.step().stack_version == view.version


def test_a_stack_without_the_presets_progress_variables_installs() -> None:
    """On dual_arm_assembly (progress s_left, s_right) a stack declaring none is checked at
    the state fitted to its own variables, not refused for an unknown 's_left'."""
    loop = _loop("dual_arm_assembly")
    loop.step_all()
    data = loop.main.document.model_dump(mode="python", exclude={"start", "variables"})
    hard, *levels = data["levels"]
    hard["tasks"] = [t for t in hard["tasks"] if t["type"].startswith("joint_")]
    tools = [t for lv in levels for t in lv["tasks"] if t["type"] == "frame_angular_velocity"]
    custom = StackDocument.model_validate(dict(data, levels=[hard, {"name": "tools",
                                                                   "tasks": tools}]))  # fmt: skip
    assert tuple(custom.progress_variables()) == ()
    view = loop.install(custom, loop.version)
    assert _level_names(view.document) == ("tools",)
    rec = loop.main.step()
    assert rec.ok and rec.progress == {} and rec.stack_version == view.version


def test_a_timeline_reset_is_a_new_version_with_segment_zero() -> None:
    """didactical reset in segment 2: segment 0 is in force, the version grows, the view
    shows segment 0's levels, and the next step runs them at that version."""
    loop = _loop("didactical")
    while loop.main.segment < 2:
        loop.step_all()
    assert loop.main.step().stack_version == loop.version
    seg2, before = loop.view(), loop.version
    loop.handle(p.Reset(1))
    view = loop.view()
    assert view.version > before and loop.main.segment == 0
    assert _level_names(view.document) != _level_names(seg2.document)
    assert _level_names(view.document) == _level_names(loop.main.preset.segments[0])
    loop.step_all()
    rec = loop.main.telemetry.latest()
    assert rec is not None and rec.stack_version == view.version
    assert tuple(rec.level_names[: len(view.document.levels) - 1]) == _level_names(view.document)


def test_versions_grow_across_resets_and_preset_switches() -> None:
    """Install, reset, preset switch, experiment: the version never goes back."""
    loop = _loop("dual_arm_assembly")
    seen = [loop.version]
    loop.install(loop.main.document, loop.version)
    seen.append(loop.version)
    loop.handle(p.Reset(1))  # an edited stack stays: the same version
    seen.append(loop.version)
    loop.handle(p.LoadPreset(2, "didactical"))
    seen.append(loop.version)
    loop.handle(p.Reset(3))  # back to the timeline's first segment: a new version
    seen.append(loop.version)
    loop.handle(p.LoadPreset(4, "dual_arm_assembly"))
    seen.append(loop.version)
    assert seen == sorted(seen) and len(set(seen)) == len(seen) - 1


def test_no_record_of_before_a_reset_is_sent_after_it() -> None:
    """Steps, a batch, more steps, a reset: the next batches hold only post-reset steps,
    and the latest record is none until the first step after the reset."""
    loop = _loop("dual_arm_assembly")
    for _ in range(5):
        loop.step_all()
    loop.batch()
    for _ in range(3):
        loop.step_all()
    loop.handle(p.Reset(1))
    batch = loop.batch()
    assert batch.records[p.MAIN] == [] and p.MAIN not in batch.latest
    assert batch.status.epoch > 1
    for _ in range(2):
        loop.step_all()
    steps = [r.step for r in loop.batch().records[p.MAIN]]
    assert steps == [0, 1]
