"""``taskstack run … --headless``: exit codes, metrics JSON, plots."""

from __future__ import annotations

import json

import pytest
from taskstack.server.sim.cli import main

REQUIRED = {"steps", "ts", "method", "regularization", "step_time_us", "solve_time_us",
            "joints_actuated_mean", "levels", "hard_violation_max", "progress_final",
            "min_distance", "failures"}  # fmt: skip


def test_without_headless_points_to_serve(capsys):
    assert main(["run", "dual_arm_assembly"]) == 2
    assert "taskstack serve --preset" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("content", "suffix", "needle"),
    [
        (None, None, "neither a preset"),
        ("levels: [", ".yaml", "not valid YAML"),
        ('{"levels": []}', ".json", "invalid document"),
        ("name: x\nlevels: [{name: hard}]\n", ".yaml", "needs `robot:"),
        ("name: x\nrobot: ur10\nlevels: [{name: hard}]\n", ".yaml", "no MuJoCo scene"),
    ],
)
def test_bad_input_exits_2_with_a_message(tmp_path, capsys, content, suffix, needle):
    target = "no_such_preset"
    if content is not None:
        path = tmp_path / f"doc{suffix}"
        path.write_text(content)
        target = str(path)
    assert main(["run", target, "--headless"]) == 2
    assert needle in capsys.readouterr().err


def test_bad_duration_is_a_usage_error():
    with pytest.raises(SystemExit) as exc:
        main(["run", "didactical", "--headless", "--duration", "-1"])
    assert exc.value.code == 2


def test_headless_run_writes_metrics_and_plots(tmp_path, capsys):
    out, plots = tmp_path / "m.json", tmp_path / "plots"
    rc = main(["run", "dual_arm_assembly", "--headless", "--duration", "0.1", "--method", "wlp",
               "--regularization", "l1", "--metrics", str(out), "--plots", str(plots)])  # fmt: skip
    assert rc == 0
    m = json.loads(out.read_text())
    assert set(m) >= REQUIRED
    assert m["steps"] == 20 and m["method"] == "wlp" and m["failures"] == 0
    assert set(m["step_time_us"]) == {"median", "p99"}
    assert {lv["name"] for lv in m["levels"]} >= {"paths", "regularization"}
    assert m["min_distance"] > 0.3
    names = {p.name for p in plots.iterdir()}
    assert {"joint_velocities.png", "frame_velocities.png", "violations.png",
            "step_times.png", "progress.png", "distance.png"} <= names  # fmt: skip
    assert "real-time factor" in capsys.readouterr().out


def test_stack_file_runs(tmp_path):
    doc = tmp_path / "stack.yaml"
    doc.write_text(
        "name: hold\nrobot: iiwa\nsolver: {method: wlp, regularization: l1}\nlevels:\n"
        "  - {name: hard, tasks: [{name: v, type: joint_velocity_limit, limit: 0.5}]}\n"
        "  - {name: move, tasks: [{name: vx, type: frame_linear_velocity, frame: flange,"
        " axes: x, target: [0.05]}]}\n"
    )
    assert main(["run", str(doc), "--headless", "--duration", "0.05", "--metrics", "-"]) == 0
