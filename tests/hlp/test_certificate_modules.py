"""The certificate package: its verifier loads no solver, the certifier loads on first use."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import taskstack.hlp.certificate as certificate

SOLVERS = ["highspy", "daqp", "proxsuite", "scipy.optimize", "taskstack.hlp.solver"]
MAX_LINES = 500


def loaded_after(code: str) -> list[str]:
    """The solver modules in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = (
        f"import json, sys\n{code}\nprint(json.dumps([m for m in {SOLVERS!r} if m in sys.modules]))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          check=True, timeout=120)  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_verifier_imports_no_solver() -> None:
    """Importing the verifier, by its module or the package's names, loads no LP/QP solver."""
    assert loaded_after("import taskstack.hlp.certificate._verifier") == []
    assert loaded_after("from taskstack.hlp.certificate import verify, verify_result") == []


def test_certify_loads_highs_on_first_use() -> None:
    """``certify`` is the package's name for the certifier, which brings HiGHS."""
    assert "highspy" in loaded_after("from taskstack.hlp.certificate import certify")
    assert certificate.certify.__module__ == "taskstack.hlp.certificate._certifier"
    assert set(certificate.__all__) <= set(dir(certificate))


def test_no_module_of_the_package_exceeds_500_lines() -> None:
    """Each module of the split stays within the project's size limit."""
    folder = Path(certificate.__file__).parent
    sizes = {p.name: len(p.read_text(encoding="utf-8").splitlines()) for p in folder.glob("*.py")}
    assert len(sizes) >= 4 and max(sizes.values()) <= MAX_LINES, sizes
