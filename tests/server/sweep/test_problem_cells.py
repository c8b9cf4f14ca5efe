"""Problem cells: the letter's family as ``taskstack bench accuracy`` draws it, and documents."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from taskstack.benchmarks.accuracy import problem_rng
from taskstack.hlp.random_family import random_problem
from taskstack.server.sweep.cells import expand
from taskstack.server.sweep.local_pool import LocalPool
from taskstack.server.sweep.problem_cell import cell_problem, run_problem_cell
from taskstack.server.sweep.runner import run_sweep
from taskstack.server.sweep.spec import parse_spec
from taskstack.server.sweep.summary import summary_markdown
from taskstack.server.sweep.worker import DEFAULT_CELL_FUNCTION

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
FAMILY = {"kind": "problems", "family": {"levels": [2, 5], "problems": 3},
          "axes": {"method": ["slp", "wlp-adaptive", "wlp"], "gamma": None}}  # fmt: skip


def test_family_cells_are_the_accuracy_benchmarks_problems() -> None:
    """Cell (levels, index) holds the benchmark's problem for the same seed, array for array."""
    cells = expand(parse_spec({**FAMILY, "seed": 7}))
    assert len(cells) == 2 * 3 * 3
    for cell in cells[:6]:
        lv, i = cell.axes["levels"], cell.axes["problem"]
        got, _ = cell_problem(cell.payload())
        want = random_problem(lv, seed=problem_rng(7, lv, i))
        assert np.array_equal(got.hard.A, want.hard.A)
        assert all(np.array_equal(a.rows.A, b.rows.A) and np.array_equal(a.rows.ub, b.rows.ub)
                   for a, b in zip(got.levels, want.levels, strict=True))  # fmt: skip


def test_slp_matches_itself_and_adaptive_matches_slp() -> None:
    """SLP's rows match (its own reference); the adaptive WLP matches SLP on these problems."""
    rows = [run_problem_cell(c.payload()) for c in expand(parse_spec(FAMILY))]
    slp = [r for r in rows if r["method"] == "slp"]
    adaptive = [r for r in rows if r["method"] == "wlp-adaptive"]
    assert all(r["matched"] is True and r["first_mismatch"] is None for r in slp)
    assert all(r["matched"] for r in adaptive)
    assert all(r["solve_status"] == "optimal" and r["wall_time_ms"] > 0 for r in rows)


def test_documents_sweep_runs_each_document_and_summarises_accuracy(tmp_path: Path) -> None:
    """A problem document file gives a cell per method; the summary has the Table I view."""
    spec = parse_spec({"kind": "problems", "documents": ["random_4_levels.json"],
                       "axes": {"method": ["slp", "dt"]}}, base=EXAMPLES)  # fmt: skip
    cells = expand(spec)
    assert [c.axes["target"] for c in cells] == ["random_4_levels.json#0"] * 2
    family = parse_spec(FAMILY)
    pool = LocalPool(1, DEFAULT_CELL_FUNCTION, spec.timeout_s)
    try:
        report = run_sweep(spec, cells, pool, tmp_path / "docs", progress=False)
        run_sweep(family, expand(family), pool, tmp_path / "family", progress=False)
    finally:
        pool.close()
    assert report.failed == 0
    text = (tmp_path / "family" / "summary.md").read_text()
    assert "| levels | slp | wlp | wlp-adaptive |" in text
    assert "| 2 | 1.0000 (3) |" in text and "| 5 | 1.0000 (3) |" in text
    assert "Table I" not in summary_markdown([], title="empty")
