"""POST /api/solve answers as `taskstack solve` (the same x, violations to the kernels'
rounding: a worker that solved before runs the compiled kernels), with limits."""

from __future__ import annotations

import io
import json
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest
from taskstack.server.api.errors import MAX_SOLVE_BODY_BYTES
from taskstack.server.cli import main as cli_main
from taskstack.tolerances import KERNEL_MATCH_RELATIVE

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"
VOLATILE = ("solve_time_s", "wall_time_s")


def cli_solve(doc, *args: str, tmp_path) -> object:
    path = tmp_path / "doc.json"
    path.write_text(json.dumps(doc))
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli_main(["solve", str(path), *args]) == 0
    return json.loads(out.getvalue())


def strip(result):
    if isinstance(result, list):
        return [strip(r) for r in result]
    return {k: v for k, v in result.items() if k not in VOLATILE}


def close(result):
    """``strip(result)`` with each list of numbers as approx (the kernels' rounding)."""
    if isinstance(result, list):
        return [close(r) for r in result]
    return {k: _approx(v) for k, v in strip(result).items()}


def _approx(value):
    if isinstance(value, float):
        return pytest.approx(value, rel=0.0, abs=KERNEL_MATCH_RELATIVE * (1.0 + abs(value)))
    if isinstance(value, list) and value and all(isinstance(v, float) for v in value):
        scale = 1.0 + max(abs(v) for v in value)
        return pytest.approx(value, rel=0.0, abs=KERNEL_MATCH_RELATIVE * scale)
    return value


DOC = {
    "n": 2,
    "bounds": {"lb": [-1, -1], "ub": [1, 1]},
    "hard": {"A": [[1, 1]], "lb": [None], "ub": [1.5]},
    "levels": [
        {"name": "L1", "A": [[1, 0]], "lb": [0.5], "ub": [0.5], "gamma": 50},
        {"name": "L2", "A": [[1, 1]], "lb": [2], "ub": [2]},
    ],
}


@pytest.mark.parametrize(
    ("method", "reg"), [("wlp", "none"), ("slp", "l1"), ("wlp-adaptive", "l1"), ("dt", "none")]
)
def test_same_results_as_the_cli(client, tmp_path, method, reg):
    r = client.post("/api/solve", params={"method": method, "regularization": reg}, json=DOC)
    assert r.status_code == 200, r.text
    expected = cli_solve(DOC, "--method", method, "--regularization", reg, tmp_path=tmp_path)
    assert strip(r.json()) == close(expected)


def test_batch_and_example_files(client, tmp_path):
    docs = [json.loads(p.read_text()) for p in sorted(EXAMPLES.glob("*.json"))]
    docs = [d for d in docs if isinstance(d, dict)] or [DOC]
    r = client.post("/api/solve", json=docs)
    assert r.status_code == 200
    assert strip(r.json()) == close(cli_solve(docs, tmp_path=tmp_path))


def test_infeasible_hard_level_is_a_result_not_an_error(client):
    doc = {"n": 1, "hard": {"A": [[1], [1]], "lb": [1, None], "ub": [None, 0]}}
    r = client.post("/api/solve", json=doc)
    assert r.status_code == 200 and r.json()["status"] == "infeasible_hard"


@pytest.mark.parametrize(
    ("doc", "field"),
    [
        ({"n": 0}, "body.n"),
        ({"n": 10**6}, "body.n"),
        ({"n": 2, "levels": [{"A": [[1]]}]}, "body.levels[0].A[0]"),
        ({"n": 2, "bogus": 1}, "body.bogus"),
        ([], "body"),
        ("text", "body"),
        ([{"n": 1}, {"n": -1}], "body[1].n"),
    ],
)
def test_invalid_documents_name_the_field(client, doc, field):
    r = client.post("/api/solve", json=doc)
    assert r.status_code == 422, r.text
    assert field in [e["field"] for e in r.json()["detail"]]


def test_limits_are_refused_with_4xx(client):
    rows = {"A": [[0.0]] * 20001, "lb": [0.0] * 20001, "ub": [0.0] * 20001}
    r = client.post("/api/solve", json={"n": 1, "levels": [rows]})
    assert r.status_code == 422 and "at most" in r.json()["message"]
    r = client.post("/api/solve", json=[{"n": 1}] * 101)
    assert r.status_code == 422
    big = b'{"n": 1, "pad": "' + b"x" * MAX_SOLVE_BODY_BYTES + b'"}'
    r = client.post("/api/solve", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413
    r = client.post("/api/solve", content=b"[1e999]", headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert client.post("/api/solve", params={"gamma": -1}, json=DOC).status_code == 422
    assert client.post("/api/solve", params={"method": "x"}, json=DOC).status_code == 422


def deep_document(levels: int) -> dict:
    """``levels`` one-row levels over 7 variables: DT's folded LP doubles per level."""
    rng = np.random.default_rng(0)
    return {"n": 7, "bounds": {"lb": [-1.0] * 7, "ub": [1.0] * 7},
            "levels": [{"A": [rng.standard_normal(7).tolist()], "lb": [None],
                        "ub": [float(rng.standard_normal())]} for _ in range(levels)]}  # fmt: skip


def test_dt_refuses_too_deep_a_fold_before_solving(client):
    deep = deep_document(14)
    r = client.post("/api/solve", params={"method": "dt", "regularization": "l1"}, json=deep)
    assert r.status_code == 422, r.text
    (err,) = r.json()["detail"]
    assert err["field"] == "body" and "DT refused" in err["msg"] and "non-zeros" in err["msg"]
    r = client.post("/api/solve", params={"method": "dt", "regularization": "l1"},
                    json=[deep_document(3), deep])  # fmt: skip
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body[1]"
    r = client.post("/api/solve", params={"method": "slp", "regularization": "l1"}, json=deep)
    assert r.status_code == 200 and r.json()["status"] == "optimal"  # other methods solve it
    r = client.post("/api/solve", params={"method": "dt"}, json=deep_document(3))
    assert r.status_code == 200 and r.json()["status"] == "optimal"


def test_body_not_labelled_json_is_still_checked(client):
    text = {"content-type": "text/plain"}
    r = client.post("/api/solve", content=b'{"n": 1, "bounds": {"lb": [NaN]}}', headers=text)
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body.bounds.lb.0"
    r = client.post("/api/solve", content=b'{"n": 1}', headers=text)
    assert r.status_code == 200 and r.json()["status"] == "optimal"
