"""Pure stack edits: a move drops only the level the task left, never another empty one."""

from __future__ import annotations

from taskstack.presets import load_preset
from taskstack.stack import StackDocument, edits


def _names(doc: StackDocument) -> list[str]:
    return [lv.name for lv in doc.levels]


def test_a_move_keeps_an_empty_level_just_added() -> None:
    """A level added empty survives a move between two other levels."""
    doc = load_preset("dual_arm_assembly").stack
    task = doc.levels[1].tasks[0].name
    added = edits.add_level(doc, name="spare")
    moved = edits.move_task(added, task, 2)
    assert "spare" in _names(moved)
    assert task in [t.name for t in moved.levels[2].tasks]


def test_a_move_drops_the_level_it_emptied() -> None:
    """A task moved to a new last level and back: that level, left empty, disappears."""
    doc = load_preset("dual_arm_assembly").stack
    task = next(lv.tasks[0].name for lv in doc.levels[1:] if len(lv.tasks) > 1)
    out = edits.move_task(doc, task, len(doc.levels))
    assert len(out.levels) == len(doc.levels) + 1
    back = edits.move_task(out, task, 1)
    assert _names(back) == _names(doc)
    assert task in [t.name for t in back.levels[1].tasks]


def test_the_hard_level_stays_when_emptied() -> None:
    """Moving every hard task away leaves level 0 in place, empty."""
    doc = load_preset("dual_arm_assembly").stack
    n = len(doc.levels)
    for spec in list(doc.levels[0].tasks):
        doc = edits.move_task(doc, spec.name, 1)
    assert len(doc.levels[0].tasks) == 0 and len(doc.levels) == n
