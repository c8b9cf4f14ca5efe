"""The mink examples run from a fresh process and show what they say: the strict stacks hold
the first level (the tools vertical) where mink's weighted QP tilts them, the left tool reaches
its end point, and the tool clearance holds."""

from __future__ import annotations

import re
from pathlib import Path

from tests.examples.running import NUMBER, run_example


def _rows(text: str, label: str) -> list[list[float]]:
    """The numbers of every table row that starts with ``label``."""
    out = []
    for line in text.splitlines():
        head, _, rest = line.partition("|")
        if head.strip() == label:
            out.append([float(x) for x in re.findall(NUMBER, rest)])
    return out


def _row_of(line: str) -> list[float] | None:
    """The numbers of a table row that starts with a number (example 1's time column)."""
    head, sep, _ = line.partition("|")
    if not sep or not re.fullmatch(rf"\s*{NUMBER}\s*", head):
        return None
    return [float(x) for x in re.findall(NUMBER, line)]


def test_example_8_holds_the_top_levels_and_the_clearance(tmp_path: Path) -> None:
    """Every printed row of the assembly run has levels 1-2 met and the 0.3 m clearance kept."""
    text = run_example("08_mink_strict_dual_iiwa.py", cwd=tmp_path)
    rows = [r for r in (_row_of(line) for line in text.splitlines()) if r is not None]
    assert len(rows) == 10  # t = 0.5 … 5 s
    for r in rows:
        vertical, left = r[1], r[2]
        assert vertical <= 1e-9 and left <= 1e-9, r
        assert r[-1] >= 0.299, r  # tool gap [m]
    assert "per call" in text


def test_example_9_weighted_trades_level_1_and_the_strict_stacks_do_not(tmp_path: Path) -> None:
    """Weighted tilts the tools and misses the left end point; both strict stacks do not."""
    text = run_example("09_mink_weighted_vs_strict.py", cwd=tmp_path)
    weighted, strict, hqp = (_rows(text, k) for k in ("weighted", "strict", "strict hqp"))
    assert len(weighted) == len(strict) == len(hqp) == 2  # the one call, the assembly run
    for w, s, h in zip(weighted, strict, hqp, strict=True):
        assert w[0] > 1e-4  # the weighted QP tilts the tools
        assert s[0] <= 1e-9 and h[0] <= 1e-9  # level 1 held exactly
    # The assembly run: strictly, the left tool (level 2) is met; weighted it is not.
    assert strict[1][1] <= 1e-9 and hqp[1][1] <= 1e-9 < weighted[1][1]
    ends = re.findall(rf"(strict hqp|strict|weighted):\s+({NUMBER}) /\s+({NUMBER})\s+({NUMBER})",
                      text)  # fmt: skip
    off_left = {label: float(left) for label, _, _, left in ends}
    assert off_left["strict"] < 1.0 and off_left["strict hqp"] < 1.0 < off_left["weighted"]
