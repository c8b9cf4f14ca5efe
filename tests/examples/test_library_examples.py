"""The library examples (quick start, methods compared, infeasible stack, certificates) run
from a fresh process and print what their docstrings say."""

from __future__ import annotations

import re
from pathlib import Path

from tests.examples.running import NUMBER, after, run_example

LP_CONFIGS = ["slp-l1", "wlp-l1", "wlp-adaptive-l1", "wlp-adaptive-l2", "dt-l1"]


def test_quick_start_keeps_the_top_levels_and_hot_starts(tmp_path: Path) -> None:
    """Both calls: optimal and verified, levels 1-2 met, ``sum = 2`` off by the budget's 0.5."""
    text = run_example("01_quick_start.py", cwd=tmp_path)
    assert text.count("status optimal, verification verified") == 2
    violations = re.findall(rf"^  (?!x = )(\S.*?)\s+violation ({NUMBER})$", text, flags=re.M)
    assert [name for name, _ in violations[:4]] == ["x0 = target", "x1 >= 0.5", "sum = 2",
                                                    "regularization"]  # fmt: skip
    for call in (violations[:4], violations[4:]):
        v = [float(x) for _, x in call]
        assert v[0] <= 1e-6 and v[1] <= 1e-6 and abs(v[2] - 0.5) <= 1e-6
    xs = [[float(x) for x in re.findall(NUMBER, m)] for m in re.findall(r"x = \[(.*?)\]", text)]
    assert [x[0] for x in xs] == [0.8, 0.3]
    assert all(abs(sum(x) - 1.5) <= 1e-5 and x[1] >= 0.5 - 1e-6 for x in xs)
    assert after(text, "compiled LPs")[0][0] == 1  # the second call refreshed the same LP


def test_methods_compared_table_and_plot(tmp_path: Path) -> None:
    """The LP methods match SLP level by level (L3 = 1, L4 = 3: the median), hqp's L4 is 4 (the
    mean); ℓ1 answers are sparse, ℓ2 ones dense; the plot is a PNG at ``--out``."""
    out = tmp_path / "plots" / "methods.png"
    text = run_example("05_compare_methods.py", "--out", str(out), cwd=tmp_path)
    rows = {label: after(text, label)[0] for label in [*LP_CONFIGS, "hqp-l2"]}
    for label, (l1, l2, l3, l4, nonzero, ms) in rows.items():
        assert l1 <= 1e-4 and l2 <= 1e-4 and abs(l3 - 1.0) <= 1e-4, label
        assert abs(l4 - (4.0 if label == "hqp-l2" else 3.0)) <= 1e-4, label
        assert (nonzero == 30) == label.endswith("l2"), label
        assert ms > 0.0
    same = dict(re.findall(r"^(\S+)\s.*\s(yes|no)\s+\d+\s+\S+$", text, flags=re.M))
    assert same == {**dict.fromkeys(LP_CONFIGS, "yes"), "hqp-l2": "no"}
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_infeasible_stack_names_the_irreducible_rows(tmp_path: Path) -> None:
    """Each infeasible case lists exactly its irreducible set; the released stack solves."""
    text = run_example("06_infeasible_stack.py", cwd=tmp_path)
    cases = re.split(r"^\d\. ", text, flags=re.M)[1:]
    assert [c.splitlines()[0].rsplit("status ", 1)[1] for c in cases] == [
        "infeasible_hard", "infeasible_hard", "optimal"]  # fmt: skip
    listed = [set(re.findall(r"^\s+((?:hard|bounds|rate_bounds)\[\d\])", c, flags=re.M))
              for c in cases]  # fmt: skip
    assert listed[0] == {"hard[0]", "hard[1]", "bounds[0]", "bounds[1]"}
    assert listed[1] == {"hard[0]", "hard[1]", "rate_bounds[0]", "rate_bounds[1]"}
    assert "joint 2 locked" in cases[0] and "push: x0 + x1 + x2 >= 2.5" in cases[0]
    assert "in step" not in cases[0] + cases[1]  # the satisfiable rows are not blamed
    (reach,) = after(cases[2], "reach: x0 + 2 x1 + 3 x2 = 1  violation")
    assert abs(reach[0] - 3.5) <= 1e-6


def test_certificates_pass_and_fail_naming_the_level(tmp_path: Path) -> None:
    """The adaptive answer verifies at every level; the moved x fails from L1 on; fixed-γ WLP
    fails at L2 only, and the report names it."""
    text = run_example("07_certificates.py", cwd=tmp_path)
    reports = re.split(r"^\n?\d\. ", text, flags=re.M)[1:]
    assert [r.splitlines()[0].split(": ")[-1] for r in reports] == [
        "VERIFIED", "NOT VERIFIED", "NOT VERIFIED"]  # fmt: skip
    marks = [
        re.findall(r"^\s+(ok|FAIL)\s+(\S+)\s+(?:\S+\s+)?value", r, flags=re.M) for r in reports
    ]
    assert all(mark == "ok" for mark, _ in marks[0]) and len(marks[0]) == 6
    assert marks[1][0] == ("FAIL", "L1")
    assert [name for mark, name in marks[2] if mark == "FAIL"] == ["L2"]
    assert "level 'L2': duality gap" in reports[2]
    adaptive, weighted = after(text, "wlp-adaptive")[-1], after(text, "wlp γ = 2")[-1]
    assert weighted[1] > adaptive[1] + 0.1  # L2: what the weighted answer gave away
