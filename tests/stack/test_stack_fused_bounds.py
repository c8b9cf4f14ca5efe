"""The fused fill reads and writes only inside its arrays (numba's bounds checks on)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def test_every_presets_fill_stays_inside_its_arrays(tmp_path: Path) -> None:
    """Each preset's stack filled a few steps with numba's bounds checks on (a fresh cache):
    no index out of bounds, also for a stack whose fused tasks use no frame."""
    code = (
        "from dataclasses import replace\n"
        "from taskstack.presets import list_presets, load_preset\n"
        "from taskstack.stack.build import compile_stack\n"
        "for name in list_presets():\n"
        "    preset = load_preset(name)\n"
        "    robot = preset.make_robot()\n"
        "    stack = compile_stack(preset.stack, robot)\n"
        "    state = preset.initial_state_for(robot)\n"
        "    for k in range(3):\n"
        "        stack.fill(replace(state, t=0.01 * k))\n"
        "print('ok')\n"
    )
    env = {**os.environ, "NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(tmp_path),
           "TASKSTACK_KERNELS": "numba"}  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, env=env, check=False)  # fmt: skip
    assert done.returncode == 0 and done.stdout.strip().endswith("ok"), done.stderr[-2000:]
