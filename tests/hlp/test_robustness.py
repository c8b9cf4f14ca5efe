"""Random feasible hierarchies of every size and scale a document may hold: methods answer.

The family (``taskstack.hlp.random_family.feasible_hierarchy``): up to 40 variables and 10
levels of up to 12 rows, rank-deficient and duplicated rows, each level scaled by up to
10^±6, a feasible hard level. Every problem has an optimum, so a status other than
``optimal`` is a failure of the method. The bounds: ≥ 99.9 % optimal for slp, wlp-adaptive
and hqp (no failure in 200), ≥ 99 % for dt (at most two failures) besides its refusals, which
are counted too: dt refuses only problems whose folded LP is over its size limits, and no more
of them than measured. A wrong x is never allowed: optimal answers of the exact methods match
SLP level by level, to tolerances in normalised units (each level's Σ‖a‖ converts them: the
levels differ in size by up to 12 decades).
"""

from __future__ import annotations

from collections import Counter

import pytest
from taskstack.hlp.compare import level_mismatch, level_scales
from taskstack.hlp.methods.dt_plan import REFUSED, problem_folded_size
from taskstack.hlp.random_family import feasible_hierarchy
from taskstack.hlp.solver import Solver, solve

PROBLEMS = 200
ALLOWED_FAILURES = {"slp": 0, "wlp-adaptive": 0, "hqp": 0, "dt": 2}
# dt's folded LP doubles per level, so dt refuses the problems with many levels up front: 69
# of these 200 (35 %) have a folded LP over DT_MAX_ROWS or DT_MAX_NNZ, and it answers the 131
# others. The size is counted from the problem's structure, not solved, so the count does not
# move with rounding: the bound is that count, and a dt refusing more fails it.
ALLOWED_REFUSALS = {"slp": 0, "wlp-adaptive": 0, "hqp": 0, "dt": 69}
EXACT = ("wlp-adaptive", "dt")


@pytest.fixture(scope="module")
def family():
    return [feasible_hierarchy(seed) for seed in range(PROBLEMS)]


@pytest.fixture(scope="module")
def reference(family):
    return [solve(p, method="slp", regularization="l1") for p in family]


@pytest.mark.parametrize("method", list(ALLOWED_FAILURES))
def test_statuses_on_the_family(method: str, family, reference) -> None:
    """Failures and refusals stay within their bounds, and every optimal answer is SLP's."""
    statuses: Counter[str] = Counter()
    wrong, unjustified = [], []
    for k, (p, ref) in enumerate(zip(family, reference, strict=True)):
        got = ref if method == "slp" else Solver(method, regularization="l1").solve(p)
        refused = got.message.startswith(REFUSED)
        statuses["refused" if refused else got.status.value] += 1
        if refused:
            size = problem_folded_size(p, regularization="l1")
            if size is None or not size.over_limit:
                unjustified.append(k)
        if got.ok and method in EXACT and ref.ok:
            bad = level_mismatch(got.violations, ref.violations,
                                 scales=level_scales(p, l1=True))  # fmt: skip
            if bad is not None:
                wrong.append((k, got.level_names[bad], got.violations[bad], ref.violations[bad]))
        if not got.ok:
            assert got.x is None, (k, got.status)
    print(f"\n{method}: {dict(statuses)}")
    failures = PROBLEMS - statuses["optimal"] - statuses["refused"]
    assert failures <= ALLOWED_FAILURES[method], dict(statuses)
    assert statuses["refused"] <= ALLOWED_REFUSALS[method], dict(statuses)
    assert not unjustified, f"refused though under the size limits: {unjustified[:5]}"
    assert not wrong, wrong[:3]
