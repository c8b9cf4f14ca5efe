"""``taskstack bench cli``: the table and CSV shape on a fake command (times never asserted)."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest
from taskstack.benchmarks import cli as bench_cli
from taskstack.benchmarks import cli_startup, common
from taskstack.server.cli import main

COLUMNS = ["case", "runs", "min_s", "median_s", "max_s", "target_s", "met", "exit", "command"]


def fake(label: str, code: str, target_s: float | None) -> cli_startup.Case:
    """A case running ``python -c code`` in place of ``taskstack``."""
    return cli_startup.Case(label, (sys.executable, "-c", code), target_s)


def test_one_run_gives_a_row_per_case_with_target_and_verdict(tmp_path: Path) -> None:
    """A judged case, an unjudged one and a failing one: one table line and CSV row each."""
    cases = [fake("quick", "pass", 60.0), fake("batch", "pass", None),
             fake("broken", "raise SystemExit(3)", 60.0)]  # fmt: skip
    timings = [cli_startup.time_case(c, runs=1) for c in cases]
    text = cli_startup.table(timings).splitlines()
    assert len(text) == 2 + len(cases)
    assert "target [s]" in text[0] and "met" in text[0]
    path = common.write_csv(tmp_path / "cli_startup.csv", [t.row() for t in timings])
    with path.open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == COLUMNS
    assert [r["case"] for r in rows] == ["quick", "batch", "broken"]
    assert [r["runs"] for r in rows] == ["1", "1", "1"]
    assert [r["met"] for r in rows] == ["met", "—", "missed"]  # a failing command never meets
    assert [r["exit"] for r in rows] == ["0", "0", "3"]
    for r in rows:
        assert float(r["min_s"]) <= float(r["median_s"]) <= float(r["max_s"])


@pytest.mark.parametrize("argv", [["--runs", "0"], ["--problems", "no/such/file.json"]])
def test_bad_options_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """A non-positive run count or a missing problem file is refused before any run."""
    assert main(["bench", "cli", *argv]) == 2
    assert "taskstack bench cli:" in capsys.readouterr().err


def test_a_benchmark_missing_its_extra_exits_2_with_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """No traceback: a line naming the missing package and the extra that installs it."""
    entry = bench_cli.Benchmark("soak", "needs a package", requires=("no_such_pkg_xyz",),
                                extra="test")  # fmt: skip
    monkeypatch.setitem(bench_cli.BENCHMARKS, "soak", entry)
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", "soak"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err == "taskstack bench soak: needs no_such_pkg_xyz (pip install 'taskstack[test]')\n"


def test_listing_the_benchmarks_imports_none() -> None:
    """``taskstack bench --help`` names every benchmark without importing its module."""
    loaded = [m for m in sys.modules if m.startswith("taskstack.benchmarks.")]
    names = {f"taskstack.benchmarks.{b.module}" for b in bench_cli.BENCHMARKS.values()}
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    now = {m for m in sys.modules if m.startswith("taskstack.benchmarks.")}
    assert (now - set(loaded)) & names == set()
