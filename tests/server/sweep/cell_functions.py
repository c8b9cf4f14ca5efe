"""Cell functions for the failure tests: they crash or hang on purpose, in the worker."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from taskstack.server.sweep.worker import run_cell

MARKS = "SWEEP_TEST_MARKS"  # folder where a first attempt leaves its mark


def crash_once(cell: dict[str, Any]) -> dict[str, Any]:
    """The first attempt of the cell whose seed is 0 kills its worker; every other runs."""
    mark = Path(os.environ[MARKS]) / cell["id"]
    if cell["axes"]["seed"] == 0 and not mark.exists():
        mark.write_text("crashed")
        os._exit(3)
    return run_cell(cell)


def always_crash(cell: dict[str, Any]) -> dict[str, Any]:
    """Every attempt of the cell whose seed is 0 kills its worker."""
    if cell["axes"]["seed"] == 0:
        os._exit(3)
    return run_cell(cell)


def hang(cell: dict[str, Any]) -> dict[str, Any]:
    """The cell whose seed is 0 never returns (a solve that hangs)."""
    if cell["axes"]["seed"] == 0:
        time.sleep(3600)
    return run_cell(cell)
