"""The soak's per-message checks on a real live loop: a WebSocket message sent after an
install but before the next step carries the record of the previous version, and the checks
judge that record by the version it ran, not by the one in force."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import pytest
from taskstack.benchmarks import soak_checks as checks
from taskstack.benchmarks import soak_probes as probes
from taskstack.server.live import LiveClient
from taskstack.stack import edits


@pytest.fixture(scope="module")
def live() -> Iterator[LiveClient]:
    client = LiveClient("interactive_ur5", paused=True)
    try:
        yield client
    finally:
        client.stop()


def _kept(live: LiveClient) -> dict[str, Any]:
    """The latest WebSocket message as the soak's listener keeps it."""
    msg = live.message()
    return {k: msg[k] for k in probes.KEPT if k in msg}


def _wait_message(live: LiveClient, version: int, ran: int | None = None) -> dict[str, Any]:
    """The first message at ``version`` whose record ran version ``ran`` (any: None)."""
    end = time.perf_counter() + 10.0
    while time.perf_counter() < end:
        kept = _kept(live)
        if kept.get("version") == version and ran in (None, kept.get("stack_version")):
            return kept
        time.sleep(0.01)
    raise AssertionError(f"no message of version {version} with a record of {ran}")


def test_a_record_of_the_previous_version_is_judged_by_its_own_stack(live: LiveClient) -> None:
    """Paused, one step, then a level renamed: the message shows the new version and the
    old record; the levels check passes (the record ran its own stack)."""
    live.step(1)
    before = live.stack()
    name = before.document.levels[-1].name
    after = live.edit(lambda d: edits.patch_level(d, len(d.levels) - 1, {"name": name + "x"}))
    msg = _wait_message(live, after.version)
    assert msg["stack_version"] == before.version  # no step since the install
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    for view in (before, after):
        ledger.observe(view.version, view.document.model_dump(mode="json"), "GET stack")
    levels = checks.LevelsWatch(ledger, out)
    levels.see(msg)
    live.step(1)
    levels.see(_wait_message(live, after.version, after.version))
    levels.settle()
    assert levels.checked == 2 and out.counts == {}


def test_joint_range_is_judged_while_the_stack_limits_q(live: LiveClient) -> None:
    """The joint-range watch measures a real message whose stack has its position limits
    enabled, and skips one of a stack with them disabled."""
    out = checks.Violations()
    ledger = checks.StackLedger(out)
    view = live.stack()
    ledger.observe(view.version, view.document.model_dump(mode="json"), "GET stack")
    watch = checks.JointRangeWatch(ledger)
    live.step(1)
    watch.see(_wait_message(live, view.version, view.version))
    assert watch.steps == 1
    off = live.edit(lambda d: edits.patch_task(d, "position_limits", enabled=False))
    ledger.observe(off.version, off.document.model_dump(mode="json"), "GET stack")
    live.step(1)
    watch.see(_wait_message(live, off.version, off.version))
    assert watch.steps == 1
