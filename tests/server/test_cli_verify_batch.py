"""``taskstack verify PROBLEMS RESULTS`` over JSON arrays: one process, one report per item."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from taskstack.hlp.document import problem_to_document
from taskstack.hlp.random_family import random_problem
from taskstack.server.cli import main

SIZE = 3


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def batch(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[Path, Path, list[dict]]:
    """A batch of problems, and ``taskstack solve --certificate``'s results for it."""
    problems = tmp_path / "problems.json"
    problems.write_text(json.dumps([problem_to_document(random_problem(4, seed=s))
                                    for s in range(SIZE)]))  # fmt: skip
    code, out, _ = run(["solve", str(problems), "--certificate", "--method", "slp"], capsys)
    assert code == 0
    results = tmp_path / "results.json"
    results.write_text(out)
    return problems, results, json.loads(out)


def test_every_item_is_reported_and_all_verified_exits_0(
    batch: tuple[Path, Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    """Each item gets its own headline, in order."""
    problems, results, _ = batch
    code, out, err = run(["verify", str(problems), str(results)], capsys)
    assert code == 0, err
    heads = [line for line in out.splitlines() if line.startswith("problem ")]
    assert heads == [f"problem {i} (slp, regularization none): verified" for i in range(SIZE)]


def test_one_item_not_verified_exits_1_and_the_others_still_pass(
    batch: tuple[Path, Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    """A worse x in item 1 fails item 1 only."""
    problems, results, res = batch
    res[1]["x"] = [v + 0.25 for v in res[1]["x"]]
    results.write_text(json.dumps(res))
    code, out, _ = run(["verify", str(problems), str(results)], capsys)
    assert code == 1
    heads = [line for line in out.splitlines() if line.startswith("problem ")]
    assert [h.endswith(": verified") for h in heads] == [True, False, True]
    assert heads[1].endswith("NOT VERIFIED")


def test_mismatched_lengths_exit_2_naming_both_counts(
    batch: tuple[Path, Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    """Two results for three problems is bad input, not a failed check."""
    problems, results, res = batch
    results.write_text(json.dumps(res[:2]))
    code, out, err = run(["verify", str(problems), str(results)], capsys)
    assert code == 2 and out == ""
    assert f"{results}: a batch of 2 results for a batch of {SIZE} problems" in err


def test_one_result_for_a_batch_of_problems_exits_2(
    batch: tuple[Path, Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    """A single result object does not answer an array of problems."""
    problems, results, res = batch
    results.write_text(json.dumps(res[0]))
    code, _, err = run(["verify", str(problems), str(results)], capsys)
    assert code == 2 and f"one result for a batch of {SIZE} problems" in err


def test_a_bad_field_in_one_item_exits_2_naming_item_and_field(
    batch: tuple[Path, Path, list[dict]], capsys: pytest.CaptureFixture[str]
) -> None:
    """The message prefixes the field with the item's index."""
    problems, results, res = batch
    res[2]["certificate"]["levels"][0]["hard"] = "x"
    results.write_text(json.dumps(res))
    code, out, err = run(["verify", str(problems), str(results)], capsys)
    assert code == 2 and out == ""
    assert "[2].result.certificate.levels[0].hard: expected a list of numbers" in err
    assert "Traceback" not in err
