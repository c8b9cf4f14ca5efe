"""`taskstack solve`: JSON out for valid input (exit 0), a named field for bad input (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from taskstack.hlp.document import problem_to_document
from taskstack.hlp.random_family import random_problem
from taskstack.hlp.solver import solve
from taskstack.server.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("method", ["slp", "wlp", "wlp-adaptive", "dt", "hqp"])
def test_solve_one_document(method: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["solve", str(EXAMPLES / "two_variables.json"), "--method", method], capsys)
    assert code == 0
    res = json.loads(out)
    for key in ("status", "x", "violations", "method", "solves", "solve_time_s"):
        assert key in res
    assert res["status"] == "optimal" and res["method"] == method
    assert res["x"][0] == pytest.approx(0.5, abs=1e-6)


def test_solve_a_batch(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    problems = [random_problem(3, seed=s) for s in range(3)]
    path = tmp_path / "batch.json"
    path.write_text(json.dumps([problem_to_document(p) for p in problems]))
    code, out, _ = run(["solve", str(path), "--method", "wlp-adaptive", "--regularization", "l1"],
                       capsys)  # fmt: skip
    assert code == 0
    results = json.loads(out)
    assert len(results) == 3
    for p, r in zip(problems, results, strict=True):
        ref = solve(p, method="slp", regularization="l1")
        assert r["violations"] == pytest.approx(list(ref.violations), abs=1e-5, rel=1e-5)


def test_infeasible_problem_is_a_status_not_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = {"n": 1, "hard": {"A": [[1], [1]], "lb": [1, None], "ub": [None, 0]},
           "levels": [{"A": [[1]], "lb": [0], "ub": [0]}]}  # fmt: skip
    path = tmp_path / "inf.json"
    path.write_text(json.dumps(doc))
    code, out, _ = run(["solve", str(path)], capsys)
    res = json.loads(out)
    assert code == 0 and res["status"] == "infeasible_hard" and res["x"] is None
    assert set(res["infeasible_rows"]) == {"hard[0]", "hard[1]"}


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("{not json", "invalid JSON"),
        ('{"n": 2, "levels": [{"A": [[1, 2, 3]]}]}', "levels[0].A[0]"),
        ('[{"n": 1}, {"n": -1}]', "[1].n"),
        ('{"n": 1, "levels": [{"A": [[NaN]]}]}', "levels[0].A[0][0]"),
    ],
)
def test_invalid_input_exits_2_naming_the_field(
    content: str, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content)
    code, out, err = run(["solve", str(path)], capsys)
    assert code == 2 and out == ""
    assert expected in err and "Traceback" not in err


def test_missing_file_and_bad_options_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(["solve", "/nonexistent.json"], capsys)[0] == 2
    for bad in (["--method", "qp"], ["--gamma", "-1"], ["--gamma", "nan"]):
        with pytest.raises(SystemExit) as exc:
            main(["solve", str(EXAMPLES / "two_variables.json"), *bad])
        assert exc.value.code == 2


def test_console_script_prints_clean_json() -> None:
    """The HiGHS banner must not reach stdout."""
    proc = subprocess.run(
        [sys.executable, "-m", "taskstack.server.cli", "solve",
         str(EXAMPLES / "two_variables.json")],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert json.loads(proc.stdout)["status"] == "optimal"


def test_dt_refusal_is_a_usage_error(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    from tests.hlp.dt_cases import one_row_levels

    path = tmp_path / "deep.json"
    path.write_text(json.dumps(problem_to_document(one_row_levels(14))))
    code, out, err = run(["solve", str(path), "--method", "dt", "--regularization", "l1"], capsys)
    assert code == 2 and out == ""
    assert "--method dt: DT refused" in err and "non-zeros" in err
    code, out, _ = run(["solve", str(path), "--method", "slp", "--regularization", "l1"], capsys)
    assert code == 0 and json.loads(out)["status"] == "optimal"
