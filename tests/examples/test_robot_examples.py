"""The robot examples (didactical switches headless, pink strict levels, a custom stack over
REST on a real ``taskstack serve``) run from a fresh process and print what they say."""

from __future__ import annotations

import re
from pathlib import Path

from tests.examples.running import NUMBER, after, run_example, served

MET = 1e-9


def test_didactical_switches_the_winning_task_per_segment(tmp_path: Path) -> None:
    """Four segments in the timeline's orders; each top level wins where the limits allow it, the
    tie ends at its least ℓ1 violation 0.6 and the level below it met; no solve failed."""
    text = run_example("03_didactical_headless.py", cwd=tmp_path)
    assert re.search(r"1100 steps of 0.005 s, wlp\+l1, 0 failed solves", text)
    segments = re.split(r"^\nsegment \d: ", text, flags=re.M)[1:]
    orders = [re.search(r"order (.*?);", s).group(1) for s in segments]
    assert orders == ["S1 > S2 > S3", "S2 > S1 > S3", "S1_S2_tie > S3", "vy_zero > vx_stretch"]
    pairs = zip(segments, orders, strict=True)
    end = [{n: after(s, n)[0][1] for n in o.split(" > ")} for s, o in pairs]  # at each end
    assert "S1 first met" in segments[0] and end[0]["S1"] < 0.01 < end[0]["S2"]
    assert end[1]["S2"] <= MET and end[1]["S1"] > 0.5  # the switch: S2 wins
    assert abs(end[2]["S1_S2_tie"] - 0.6) <= 1e-6 and end[2]["S3"] <= MET
    assert end[3]["vy_zero"] <= MET and end[3]["vx_stretch"] > 0.5  # toward the singularity
    vx, vy = (float(v) for v in re.findall(rf"vx = ({NUMBER}), vy = ({NUMBER})", segments[1])[0])
    assert abs(vx + 0.1) <= 1e-6 and abs(vy + 0.1) <= 1e-6  # S2's target, exactly


def test_pink_strict_levels_hold_the_tool_vertical(tmp_path: Path) -> None:
    """Strictly the tool stays vertical (level 1 met every call); pink's weighted QP tilts it by
    degrees to end closer to the target."""
    text = run_example("04_pink_strict_levels.py", cwd=tmp_path)
    weighted, strict = after(text, "weighted")[0], after(text, "strict")[0]  # the mean table
    assert strict[0] <= MET < 1e-3 < weighted[0]
    ends = {label: v for label, *v in re.findall(rf"^\s+(weighted|strict):\s+({NUMBER})\s+"
                                                   rf"({NUMBER})", text, flags=re.M)}  # fmt: skip
    tilt_w, mm_w = map(float, ends["weighted"])
    tilt_s, mm_s = map(float, ends["strict"])
    assert tilt_w > 1.0 and tilt_s < 0.01  # [deg]
    assert mm_w < mm_s  # [mm] the tilt bought the weighted tool some distance


def test_rest_example_against_a_real_server(tmp_path: Path) -> None:
    """Against ``taskstack serve``: each edit adds one version, the typo is refused naming the
    field, the 3 s run keeps safety and the left reach met and the clearance, the right reach
    yields; ``POST /api/solve`` answers the raw document."""
    with served() as url:
        text = run_example("02_rest_custom_stack.py", "--url", url, cwd=tmp_path)
    versions = [int(v) for v in re.findall(r"-> '\S+' version (\d+)", text)]
    assert len(versions) == 4 and versions == list(range(versions[0], versions[0] + 4))
    assert "'my_stack'" in text and "right_reach']" in text
    assert re.search(r"a refused edit: 422 \S*frame_position\.frame: unknown frame 'right_toll'",
                     text)  # fmt: skip
    solved = re.search(r"after 600 steps \(t = 3.00 s\), stack version \d+: (\d+) solved", text)
    assert solved and int(solved.group(1)) >= 300  # the live loop's time budget may cut some
    (safety,), (left,), (right,) = (after(text, n)[0] for n in ("safety", "left_reach",
                                                                 "right_reach"))  # fmt: skip
    assert safety <= MET and left <= 1e-6 and right > 0.1
    (distance,) = (
        float(d) for d in re.findall(rf"distance left_tool–right_tool: ({NUMBER})", text)
    )
    assert 0.3 - 1e-3 <= distance < 0.35  # the right tool stopped at the clearance
    assert "POST /api/solve: status optimal, x = [0.5, 1.0], verification verified" in text
    assert abs(after(text, "x0 + x1 = 2")[-1][0] - 0.5) <= 1e-9
