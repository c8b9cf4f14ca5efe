"""hqp through the mink adapter on random dual-iiwa stacks with the hard cases on purpose.

Fresh seeds of :mod:`taskstack.benchmarks.hqp_mink_family` (ComTask, AxisAlignTask, one frame
at two levels, a pose split into position and orientation levels); each answer is judged on
the problem rebuilt from mink's public calls by the descent-LP judge and the reference's point
(a wrong verdict needs an explicit dominating point).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from taskstack.benchmarks.hqp_mink_family import (
    HARD_CASES,
    judge_case,
    mink_case,
    mink_problem,
)
from taskstack.hlp.methods import hqp

SEEDS = range(61_000, 61_050)


@pytest.mark.parametrize("backend", ["daqp", "proxsuite"])
def test_every_stack_is_lexicographically_optimal(backend: str) -> None:
    """No answer is wrong or failed on fifty fresh stacks (each with a hard case)."""
    verdicts = Counter(judge_case(mink_case(s), backend).verdict for s in SEEDS)
    assert verdicts == Counter(correct=len(SEEDS)), verdicts


def test_the_family_holds_every_hard_case() -> None:
    """Across the seeds, each hard case occurs; the ComTask has entries below 1e-15."""
    seen = Counter(c for s in SEEDS for c in mink_case(s).cases)
    assert set(seen) == set(HARD_CASES)
    com = next(mink_case(s) for s in SEEDS if "com" in mink_case(s).cases)
    tiny = [
        np.abs(lv.rows.A[(lv.rows.A != 0) & (np.abs(lv.rows.A) < 1e-15)]).size
        for lv in mink_problem(com).levels
    ]
    assert max(tiny) > 0


def test_the_judge_finds_the_unchecked_answers_wrong(monkeypatch: pytest.MonkeyPatch) -> None:
    """With hqp's level check switched off, DAQP's raw answers are shown wrong on some stacks
    (the judge can fail an answer; the check is what makes them right)."""
    monkeypatch.setattr(hqp, "check_or_repair", lambda el, out, **options: out)
    verdicts = Counter(judge_case(mink_case(s), "daqp").verdict for s in SEEDS[:20])
    assert verdicts["wrong"] >= 1, verdicts
