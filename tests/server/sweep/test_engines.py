"""The same 2×2×2 sweep on the local pool and on a local Ray instance gives equal tables; a
rerun resumes."""

from __future__ import annotations

from pathlib import Path

from taskstack.server.sweep.cells import expand
from taskstack.server.sweep.local_pool import LocalPool
from taskstack.server.sweep.runner import run_sweep
from taskstack.server.sweep.spec import load_spec
from taskstack.server.sweep.table import read_table, without_timings, write_table
from taskstack.server.sweep.worker import DEFAULT_CELL_FUNCTION

from tests.server.sweep.specs import SMALL, write_spec


def _run(spec_path: Path, out: Path, engine_name: str) -> list[dict]:
    spec = load_spec(spec_path)
    if engine_name == "ray":
        from taskstack.server.sweep.ray_engine import RayEngine

        engine = RayEngine("local", 2, DEFAULT_CELL_FUNCTION, spec.timeout_s, chunk=3)
    else:
        engine = LocalPool(2, DEFAULT_CELL_FUNCTION, spec.timeout_s)
    try:
        report = run_sweep(spec, expand(spec), engine, out, progress=False)
    finally:
        engine.close()
    assert report.ran == 8 and report.failed == 0
    return read_table(out)


def test_local_pool_and_ray_give_equal_tables(tmp_path: Path) -> None:
    """Every cell ran ok on both engines (Ray: chunks of 3 cells) and the tables agree but for
    measured times."""
    spec = write_spec(tmp_path, SMALL)
    local = _run(spec, tmp_path / "local", "local")
    ray = _run(spec, tmp_path / "ray", "ray")
    assert len(local) == 8 and all(r["status"] == "ok" for r in local)
    assert {(r["method"], r["regularization"], r["seed"]) for r in local} == {
        (m, g, s) for m in ("wlp-adaptive", "slp") for g in ("l1", "none") for s in (0, 1)
    }
    assert without_timings(local) == without_timings(ray)
    assert all(r["steps"] == 40 and "violation_mean.paths" in r for r in local)


def test_rerun_skips_done_cells_and_runs_missing_ones(tmp_path: Path) -> None:
    """A rerun runs nothing; with two rows removed from the table it runs exactly those two."""
    spec_path = write_spec(tmp_path, SMALL)
    out = tmp_path / "out"
    first = _run(spec_path, out, "local")
    spec = load_spec(spec_path)
    cells = expand(spec)
    pool = LocalPool(1, DEFAULT_CELL_FUNCTION, spec.timeout_s)
    try:
        again = run_sweep(spec, cells, pool, out, progress=False)
        assert (again.skipped, again.ran) == (8, 0)
        removed = {first[0]["cell_id"], first[5]["cell_id"]}
        write_table([r for r in first if r["cell_id"] not in removed], out)
        third = run_sweep(spec, cells, pool, out, progress=False)
    finally:
        pool.close()
    assert (third.skipped, third.ran) == (6, 2)
    rows = read_table(out)
    assert sorted(r["cell_id"] for r in rows) == sorted(r["cell_id"] for r in first)
    assert without_timings(rows) == without_timings(first)
