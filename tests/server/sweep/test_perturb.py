"""The seed's perturbation: paired across methods, inside the joint ranges, σ as documented."""

from __future__ import annotations

import numpy as np
from taskstack.server.sweep.cells import expand
from taskstack.server.sweep.perturb import cell_preset, robot_of
from taskstack.server.sweep.spec import parse_spec

from tests.server.sweep.specs import SMALL


def _presets(data: dict) -> list:
    return [(c.axes, cell_preset(c.job, c.axes)) for c in expand(parse_spec(data))]


def test_every_method_of_a_seed_meets_the_same_scene() -> None:
    """Start state and targets depend on the seed only; two seeds differ."""
    by_seed: dict[int, set[str]] = {}
    for axes, preset in _presets(SMALL):
        key = preset.initial_state.model_dump_json() + preset.stack.model_dump_json(
            exclude={"solver"})  # fmt: skip
        by_seed.setdefault(axes["seed"], set()).add(key)
    assert [len(v) for v in by_seed.values()] == [1, 1]
    assert by_seed[0] != by_seed[1]


def test_start_state_stays_inside_the_ranges_shrunk_by_the_margin() -> None:
    """A σ far wider than the ranges: every joint clipped inside [q_min + m, q_max − m]."""
    data = {**SMALL, "seeds": 5, "axes": {"method": "slp"},
            "perturb": {"start_q_sigma": 3.0, "start_margin": 0.1}}  # fmt: skip
    robot = robot_of("dual_iiwa")
    for _, preset in _presets(data):
        q = preset.initial_state.q
        for name in robot.joint_names:
            i = robot.joint_velocity_index(name)
            assert robot.q_min[i] + 0.1 - 1e-12 <= q[name] <= robot.q_max[i] - 0.1 + 1e-12


def test_target_offsets_have_the_spec_sigma() -> None:
    """Path ends move by N(0, σ²) per coordinate (sample std within 15 %), starts stay."""
    data = {**SMALL, "seeds": 200, "axes": {"method": "slp"},
            "perturb": {"target_sigma": 0.05}}  # fmt: skip
    base = _presets({**data, "seeds": 1, "perturb": {}})[0][1]
    ends0 = {t.name: np.array(t.end) for lvl in base.stack.levels for t in lvl.tasks
             if t.type == "path_following"}  # fmt: skip
    offsets = []
    for _, preset in _presets(data):
        for lvl in preset.stack.levels:
            for t in lvl.tasks:
                if t.type == "path_following":
                    offsets.append(np.array(t.end) - ends0[t.name])
                    start0 = next(u.start for lv in base.stack.levels for u in lv.tasks
                                  if u.name == t.name)  # fmt: skip
                    assert list(t.start) == list(start0)
    std = np.std(np.array(offsets))
    assert abs(std - 0.05) <= 0.15 * 0.05
