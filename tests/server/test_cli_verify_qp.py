"""`taskstack solve --method hqp --certificate`, then `taskstack verify`: QP levels, batches."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from taskstack.hlp.document import problem_to_document
from taskstack.hlp.random_family import hard_lexls_problem
from taskstack.server.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TWO = str(EXAMPLES / "two_variables.json")


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("reg", ["none", "l1", "l2"])
def test_hqp_certificate_verifies_and_prints_each_level(
    reg: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Every level's ½‖r‖² value, proved bound and gap are printed; exit 0."""
    code, out, _ = run(["solve", TWO, "--method", "hqp", "--regularization", reg,
                        "--certificate"], capsys)  # fmt: skip
    assert code == 0
    res = json.loads(out)
    assert res["certificate_error"] is None and res["certificate"]["hierarchy"] == "least_squares"
    path = tmp_path / "result.json"
    path.write_text(out)
    code, out, err = run(["verify", TWO, str(path)], capsys)
    assert code == 0, out + err
    assert "verified" in out and "NOT" not in out and "½‖r‖²" in out
    for lv in res["certificate"]["levels"]:
        assert lv["name"] in out
    assert out.count(" bound ") == len(res["certificate"]["levels"])


def test_a_tampered_hqp_answer_is_not_verified(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Moving x after certification fails with exit 1 and names a level or the hard set."""
    _, out, _ = run(["solve", TWO, "--method", "hqp", "--certificate"], capsys)
    res = json.loads(out)
    res["x"] = [v + 0.05 for v in res["x"]]
    path = tmp_path / "result.json"
    path.write_text(json.dumps(res))
    code, out, _ = run(["verify", TWO, str(path)], capsys)
    assert code == 1 and "NOT VERIFIED" in out and ("level '" in out or "x violates" in out)


def test_an_hqp_batch_verifies_as_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A batch of hard least-squares problems: one report per item, QP levels included."""
    docs = [problem_to_document(hard_lexls_problem(s, max_n=6)) for s in (830_001, 830_002)]
    problems = tmp_path / "batch.json"
    problems.write_text(json.dumps(docs))
    code, out, _ = run(["solve", str(problems), "--method", "hqp", "--certificate"], capsys)
    assert code == 0
    path = tmp_path / "results.json"
    path.write_text(out)
    results = json.loads(out)
    code, out, _ = run(["verify", str(problems), str(path), "--json"], capsys)
    reports = json.loads(out)
    assert len(reports) == 2
    for rep, res in zip(reports, results, strict=True):
        assert [lv["objective"] for lv in rep["levels"]] == ["ls"] * len(res["levels"])
        assert all(lv["gap"] <= lv["gap_tol"] for lv in rep["levels"]) == rep["ok"]
    assert code == (0 if all(r["ok"] for r in reports) else 1)


def test_an_lp_certificate_for_an_hqp_result_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The result's method fixes the claim: an ℓ1 certificate cannot stand for hqp's answer."""
    _, out, _ = run(["solve", TWO, "--method", "slp", "--certificate"], capsys)
    res = json.loads(out)
    res["method"] = "hqp"
    path = tmp_path / "result.json"
    path.write_text(json.dumps(res))
    code, _, err = run(["verify", TWO, str(path)], capsys)
    assert code == 2 and "certificate.hierarchy" in err
