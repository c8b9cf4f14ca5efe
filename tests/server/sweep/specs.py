"""Small specs for the sweep tests (0.2 s runs of the dual-arm preset)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

SMALL: dict[str, Any] = {
    "name": "small",
    "targets": ["dual_arm_assembly"],
    "axes": {"method": ["wlp-adaptive", "slp"], "regularization": ["l1", "none"],
             "duration": 0.2},
    "seeds": 2,
    "perturb": {"start_q_sigma": 0.03, "target_sigma": 0.01},
}  # fmt: skip


def write_spec(folder: Path, data: dict[str, Any], name: str = "spec.yaml") -> Path:
    """``data`` as a YAML spec file in ``folder``."""
    path = folder / name
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path
