"""The garbage collector kept out of the control step (server/sim/heap.py)."""

from __future__ import annotations

import gc
import weakref
from collections.abc import Iterator

import pytest
from taskstack.presets import load_preset
from taskstack.server.sim import headless
from taskstack.server.sim.heap import settle_heap


@pytest.fixture
def thawed() -> Iterator[None]:
    """Each test starts and ends with nothing frozen (the test process goes on collecting)."""
    gc.unfreeze()
    yield
    gc.unfreeze()


class Node:
    def __init__(self) -> None:
        self.other: Node | None = None


def test_cycles_are_collected_and_survivors_frozen(thawed: None) -> None:
    a, b = Node(), Node()
    a.other, b.other = b, a  # unreachable once the names go: only the cyclic collector frees it
    gone = weakref.ref(a)
    del a, b
    kept = Node()
    assert gone() is not None
    settle_heap()
    assert gone() is None  # collected before the freeze: no garbage made permanent
    assert gc.get_freeze_count() > 0
    tracked = {id(o) for o in gc.get_objects()}
    assert id(kept) not in tracked  # frozen: no later collection walks it
    later = Node()
    assert id(later) in {id(o) for o in gc.get_objects()}  # new objects are collected as usual
    assert kept.other is None


def test_settling_does_not_count_the_frozen_heap(
    thawed: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Counting walks every frozen object; a sweep worker settles once per cell, so it never
    counts."""

    def counting() -> int:
        raise AssertionError("the heap is settled without counting it")

    monkeypatch.setattr(gc, "get_freeze_count", counting)
    settle_heap()


def test_a_headless_run_settles_its_heap_before_the_first_step(
    thawed: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[int] = []

    def settle() -> None:
        calls.append(len(steps))
        settle_heap()

    steps: list[int] = []
    monkeypatch.setattr(headless, "settle_heap", settle)
    headless.run_preset(load_preset("didactical"), duration=0.02,
                        on_step=lambda session, k: steps.append(k))  # fmt: skip
    assert calls == [0]  # once, before step 0
    assert len(steps) >= 2
