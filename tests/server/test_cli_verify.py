"""`taskstack solve --certificate` and `taskstack verify`: exit 0 verified, 1 not, 2 bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from taskstack.hlp.document import problem_to_document
from taskstack.hlp.random_family import random_problem
from taskstack.server.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TWO = str(EXAMPLES / "two_variables.json")


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def solved(tmp_path: Path, capsys: pytest.CaptureFixture[str], problem: str = TWO,
           *extra: str) -> tuple[Path, dict | list]:  # fmt: skip
    code, out, _ = run(["solve", problem, "--certificate", *extra], capsys)
    assert code == 0
    path = tmp_path / "result.json"
    path.write_text(out)
    return path, json.loads(out)


@pytest.mark.parametrize("method", ["slp", "wlp-adaptive", "dt"])
@pytest.mark.parametrize("reg", ["none", "l1"])
def test_solve_certificate_then_verify_exits_0(
    method: str, reg: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, res = solved(tmp_path, capsys, TWO, "--method", method, "--regularization", reg)
    assert isinstance(res, dict) and res["certificate"]["format"].startswith("taskstack")
    assert res["certificate_error"] is None
    code, out, err = run(["verify", TWO, str(path)], capsys)
    assert code == 0, out + err
    assert "verified" in out and "NOT" not in out
    for name in res["levels"]:
        assert name in out


def test_a_batch_verifies_and_prints_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problems = tmp_path / "batch.json"
    problems.write_text(json.dumps([problem_to_document(random_problem(4, seed=s))
                                    for s in range(3)]))  # fmt: skip
    path, res = solved(tmp_path, capsys, str(problems), "--method", "slp")
    assert isinstance(res, list) and len(res) == 3
    code, out, _ = run(["verify", str(problems), str(path), "--json"], capsys)
    assert code == 0
    reports = json.loads(out)
    assert [r["ok"] for r in reports] == [True] * 3
    assert all(len(r["levels"]) == 3 for r in reports)


def test_a_tampered_multiplier_exits_1_naming_the_level(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, res = solved(tmp_path, capsys, TWO, "--method", "slp")
    assert isinstance(res, dict)
    res["certificate"]["levels"][1]["rows"][1][0] += 0.5  # level 'sum = 2', its own row
    path.write_text(json.dumps(res))
    code, out, _ = run(["verify", TWO, str(path)], capsys)
    assert code == 1
    assert "NOT VERIFIED" in out and "level 'sum = 2'" in out


def test_a_tampered_x_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path, res = solved(tmp_path, capsys, TWO, "--method", "wlp-adaptive")
    assert isinstance(res, dict)
    res["x"][0] += 0.1  # level 'x0 = 0.5' gets worse
    path.write_text(json.dumps(res))
    code, out, _ = run(["verify", TWO, str(path)], capsys)
    assert code == 1 and "level 'x0 = 0.5': duality gap" in out


def test_a_result_that_is_not_optimal_exits_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = tmp_path / "inf.json"
    doc.write_text(json.dumps({"n": 1, "hard": {"A": [[1], [1]], "lb": [1, None], "ub": [None, 0]},
                               "levels": [{"A": [[1]], "lb": [0], "ub": [0]}]}))  # fmt: skip
    path, res = solved(tmp_path, capsys, str(doc))
    assert isinstance(res, dict) and res["certificate"] is None
    code, out, _ = run(["verify", str(doc), str(path)], capsys)
    assert code == 1 and "infeasible_hard" in out


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda r: r.pop("certificate"), "result.certificate: missing"),
        (lambda r: r["certificate"]["levels"][0].update(box=[0.0]), "levels[0].box: 1 entries"),
        (
            lambda r: r["certificate"]["levels"][2]["rows"][0].__setitem__(0, "x"),
            "result.certificate.levels[2].rows[0][0]: not a finite number",
        ),
        (lambda r: r.update(regularization="l1"), "certificate.regularization"),
        (lambda r: r.update(x=[0.5]), "x: 1 entries, n = 2"),
    ],
)
def test_bad_input_exits_2_naming_the_field(
    edit, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, res = solved(tmp_path, capsys, TWO, "--method", "slp")
    edit(res)
    path.write_text(json.dumps(res))
    code, out, err = run(["verify", TWO, str(path)], capsys)
    assert code == 2 and out == ""
    assert expected in err and "Traceback" not in err


def test_mismatched_batch_and_unreadable_files_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path, res = solved(tmp_path, capsys, TWO)
    batch = tmp_path / "batch.json"
    batch.write_text(json.dumps([res, res]))
    code, _, err = run(["verify", TWO, str(batch)], capsys)
    assert code == 2 and "a batch of 2 results for one problem" in err
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    code, _, err = run(["verify", TWO, str(bad)], capsys)
    assert code == 2 and "RESULT" in err and "invalid JSON" in err
    code, _, err = run(["verify", str(tmp_path / "missing.json"), str(path)], capsys)
    assert code == 2 and "cannot read FILE" in err
