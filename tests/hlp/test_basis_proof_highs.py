"""Adaptive WLP's level proofs after a HiGHS run, on HiGHS's basis refactored as a kept one
(tasks/hlp/methods/highs_basis.py ``HighsBasisFactor``, tasks/hlp/kernels/_proofs.py).

The kernel's index sets are held to the numpy reference (``highs_basis_statuses`` and
``KeptBasis``) exactly; every proof taken from such a basis is confirmed by its check LP; the
batched proofs give the same answers, proofs and check LPs as level-by-level ones and as the
numpy path; a point that is not the basis' vertex is refused.
"""

from __future__ import annotations

import functools
from collections import Counter
from collections.abc import Iterator

import numpy as np
import pytest
from taskstack.hlp import kernels
from taskstack.hlp.backends.kept_basis import KeptBasis
from taskstack.hlp.elastic import ElasticLP
from taskstack.hlp.methods import adaptive, highs_basis
from taskstack.hlp.methods.highs_basis import HighsBasisFactor, highs_basis_statuses
from taskstack.hlp.methods.wlp import level_weights
from taskstack.hlp.problem import HierarchicalProblem
from taskstack.hlp.random_family import feasible_hierarchy, random_problem
from taskstack.hlp.solver import Solver
from taskstack.tolerances import KEPT_BASIS_MAX_ENTRIES

from tests.hlp.test_basis_proof import check_lp_optimum, nudged


@pytest.fixture
def with_kernels() -> Iterator[None]:
    """The kernels on for the test, the switch restored after it."""
    before = kernels.enabled()
    kernels.set_enabled(True)
    yield
    kernels.set_enabled(before)


def family() -> list[HierarchicalProblem]:
    """The letter's family (2–7 levels) and feasible hierarchies."""
    problems = [random_problem(levels, seed=300 + s) for levels in (2, 3, 5, 7) for s in range(8)]
    return problems + [feasible_hierarchy(seed=600 + s) for s in range(16)]


def control_loops() -> list[list[HierarchicalProblem]]:
    """Slowly changing problems, each sequence for one kept solver."""
    rng = np.random.default_rng(11)
    return [[nudged(random_problem(4, seed=800 + s), rng, 1e-4 * k) for k in range(5)]
            for s in range(10)]  # fmt: skip


def test_the_kernels_sets_are_the_numpy_references(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every basis HiGHS answers with: the kernel's statuses and index sets equal
    ``highs_basis_statuses`` + ``KeptBasis`` bit for bit."""
    assert kernels.compiled() is not None  # (loads _lp, which imports _proofs)
    from taskstack.hlp.kernels import _proofs

    original = adaptive.highs_basis_proves_levels
    seen = Counter()

    def compared(factor, el, basic, z, v, weights, **kw):  # type: ignore[no-untyped-def]
        lb, ub = el.bounds()
        bounds = np.concatenate([lb, ub, np.zeros(1)])
        rw = el.rowwise(np.zeros(el.shape[1]))
        ok, status, rows, bc, col_pos, src, sign, free = _proofs.highs_basis_sets(
            rw.starts, rw.index, rw.values, bounds, basic.astype(np.int32), z
        )
        ref = highs_basis_statuses(el, basic, z)
        assert ref is not None
        assert np.array_equal(status, ref)
        ncol = el.shape[1]
        kept = KeptBasis(ref[:ncol], ref[ncol:])
        if el.shape[0] * el.shape[1] <= KEPT_BASIS_MAX_ENTRIES:  # (larger: never refactored)
            assert ok == kept.usable
        assert np.array_equal(rows, kept.rows) and np.array_equal(bc, kept.basic_cols)
        assert np.array_equal(sign, kept.sign) and np.array_equal(free, kept.free)
        nvar = status.size
        at = np.arange(nvar)
        want_src = np.where(status == 0, at, np.where(status == 2, at + nvar, 2 * nvar))
        assert np.array_equal(src, want_src)
        assert np.array_equal(np.flatnonzero(col_pos >= 0), bc)
        seen["bases"] += 1
        return original(factor, el, basic, z, v, weights, **kw)

    monkeypatch.setattr(adaptive, "highs_basis_proves_levels", compared)
    for p in family():
        assert Solver("wlp-adaptive", regularization="l1").solve(p).ok
    assert seen["bases"] >= 20, seen


@pytest.mark.parametrize("regularization", ["none", "l1"])
def test_every_proof_from_highs_refactored_basis_is_confirmed(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch, regularization: str
) -> None:
    """Each level proved from HiGHS's basis refactored as a kept one: its check LP, solved
    from scratch, finds no better violation than the margin allows."""
    made: set[int] = set()  # ids of the bases made from HiGHS's
    seen = Counter()
    original = highs_basis.HighsBasisFactor.proofs

    def level_by_level(self, el, basic, z, v, weights, batched=True):  # type: ignore[no-untyped-def]
        out = original(self, el, basic, z, v, weights, batched=False)
        seen["refactored" if out is not None else "refused"] += 1
        if out is not None and out[0] is not None:
            made.add(id(out[0]))
        return out

    proves = adaptive.basis_proves_level

    def confirmed(el, basic, btran, z, i, v, margins, kept=None, weights=None):  # type: ignore[no-untyped-def]
        ok = proves(el, basic, btran, z, i, v, margins, kept=kept, weights=weights)
        if ok and kept is not None and id(kept) in made:
            seen["proved"] += 1
            best = check_lp_optimum(el, i, np.asarray(v))
            assert best >= v[i] - margins[i], (i, v[i], best, margins[i])
        return ok

    monkeypatch.setattr(highs_basis.HighsBasisFactor, "proofs", level_by_level)
    monkeypatch.setattr(adaptive, "basis_proves_level", confirmed)
    for p in family():
        assert Solver("wlp-adaptive", regularization=regularization).solve(p).ok
    assert seen["proved"] >= 30 and seen["refactored"] > seen["refused"], seen


def run(problems: list[list[HierarchicalProblem]]) -> tuple[list[np.ndarray], int, int]:
    """Each sequence on one kept wlp-adaptive solver: the answers, proofs and check LPs."""
    xs, proofs, checks = [], 0, 0
    for seq in problems:
        solver = Solver("wlp-adaptive", regularization="l1")
        for p in seq:
            res = solver.solve(p)
            assert res.ok and res.x is not None, res.message
            xs.append(res.x)
        impl = solver.implementation
        proofs += impl.basis_proofs  # type: ignore[attr-defined]
        checks += impl.check_solves  # type: ignore[attr-defined]
    return xs, proofs, checks


def test_batched_level_by_level_and_without_the_refactor_agree(
    with_kernels: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same answers with the batched proofs, with every level proved one at a time, with
    the numpy path, and with HiGHS's own factor (no refactor); the first two also the same
    proofs and check LPs."""
    problems = [[p] for p in family()] + control_loops()
    batched = run(problems)
    level_by_level = functools.partial(highs_basis.highs_basis_proves_levels, batched=False)
    monkeypatch.setattr(adaptive, "highs_basis_proves_levels", level_by_level)
    by_level = run(problems)
    assert batched[1:] == by_level[1:] and batched[1] > 0
    kernels.set_enabled(False)
    numpy_path = run(problems)
    monkeypatch.setattr(adaptive, "highs_basis_proves_levels", lambda *args: None)
    highs_factor = run(problems)
    for xs in (by_level[0], numpy_path[0], highs_factor[0]):
        for a, b in zip(batched[0], xs, strict=True):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_a_point_off_the_basis_vertex_is_refused(with_kernels: None) -> None:
    """The refactored basis proves only at its own vertex: the same basis with a point moved
    off it is refused (no proof from it), the true point is not."""
    from taskstack.hlp.backends.highs import HighsLP

    el = ElasticLP(random_problem(3, seed=5))
    eps = level_weights(el, np.ones(el.p))
    lp = HighsLP(check_basis=False)
    lp.load(el.rowwise(el.weighted_costs(eps)))
    sol = lp.solve()
    basic = lp.basic_variables()
    assert sol.z is not None and basic is not None
    v = el.level_values(sol.z)
    factor = HighsBasisFactor()
    assert factor.proofs(el, basic, sol.z, v, eps) is not None
    moved = sol.z.copy()
    j = int(basic[basic >= 0][0])  # a basic column: its value is the vertex's, not a bound
    moved[j] += 1e-6
    assert factor.proofs(el, basic, moved, v, eps) is None
