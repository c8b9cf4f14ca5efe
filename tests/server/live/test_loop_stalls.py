"""What could hold up the live loop between two steps: a telemetry reader that does not read,
and an import the solver defers to its first use."""

from __future__ import annotations

import multiprocessing as mp
import subprocess
import sys
import time

from taskstack.server.live import protocol as p
from taskstack.server.live.loop import LoopConfig, run_loop
from taskstack.server.live.telemetry_sender import TelemetrySender

START = 60.0  # [s] the loop process imports and loads its preset


def test_the_sender_returns_at_once_while_nobody_reads() -> None:
    """A batch larger than the pipe holds is offered while nobody reads: ``offer`` returns,
    the sender is busy until the other end reads, then idle again."""
    ours, theirs = mp.Pipe(duplex=False)
    sender = TelemetrySender(theirs)
    try:
        sender.offer(b"x" * 1_000_000)
        assert not sender.idle
        assert ours.recv() == b"x" * 1_000_000
        for _ in range(200):
            if sender.idle:
                break
            time.sleep(0.01)
        assert sender.idle and not sender.broken
    finally:
        sender.close()


def test_the_loop_steps_and_answers_while_its_telemetry_is_not_read() -> None:
    """The loop process with a telemetry pipe nobody reads for 2 s (fast-forward: big
    batches): it keeps stepping and answers a command, and the telemetry it sent is read
    afterwards in order."""
    ctx = mp.get_context("spawn")
    cmd, child_cmd = ctx.Pipe()
    tel, child_tel = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=run_loop, args=(LoopConfig("dual_arm_assembly"), child_cmd,
                                              child_tel), daemon=True)  # fmt: skip
    proc.start()
    try:
        assert cmd.poll(START) and cmd.recv().ok
        cmd.send(p.SetSpeed(1, 0.0))  # as fast as possible: the largest batches
        assert cmd.poll(10.0) and cmd.recv().ok
        time.sleep(2.0)  # far more than the pipe holds is offered meanwhile
        cmd.send(p.GetStatus(2))
        assert cmd.poll(10.0), "the loop did not answer: blocked on its telemetry pipe"
        first = cmd.recv().value
        time.sleep(0.5)
        cmd.send(p.GetStatus(3))
        assert cmd.poll(10.0)
        second = cmd.recv().value
        assert second.step > first.step > 0  # still stepping, the pipe still unread
        steps = [r.step for _ in range(3) for r in tel.recv().records[p.MAIN]]
        assert steps == sorted(steps) and len(set(steps)) == len(steps)
    finally:
        cmd.send(p.Stop(9))
        proc.join(5.0)
        if proc.is_alive():
            proc.kill()


def test_warm_up_makes_the_deferred_imports() -> None:
    """After ``warm_up`` (what the loop process runs before its first step) the modules the
    solver would import between two steps are loaded."""
    code = ("import sys; from taskstack.server.live.warm import DEFERRED_IMPORTS, warm_up; "
            "assert not any(m in sys.modules for m in DEFERRED_IMPORTS); warm_up(); "
            "print(all(m in sys.modules for m in DEFERRED_IMPORTS))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)  # fmt: skip
    assert out.stdout.strip() == "True"
