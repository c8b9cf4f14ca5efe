"""Each ``taskstack`` subcommand imports only what it needs; public names load on first use."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import taskstack
from taskstack.server.cli import COMMANDS, main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TWO = str(EXAMPLES / "two_variables.json")
SOLVERS = ("highspy", "daqp", "proxsuite", "scipy.optimize", "taskstack.hlp.solver")
NUMERICAL = ("numpy", "scipy", "pydantic", "highspy", "taskstack.hlp")


def loaded_after(code: str, watched: tuple[str, ...]) -> list[str]:
    """The ``watched`` modules in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport sys\nprint(json.dumps([m for m in {watched!r} if m in sys.modules]))"
    done = subprocess.run([sys.executable, "-c", "import json\n" + probe], capture_output=True,
                          text=True, check=True, timeout=120)  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_help_imports_no_numerical_package() -> None:
    """``taskstack --help`` (and the bench listing) loads neither numpy nor the solver."""
    code = (
        "import contextlib, io\nfrom taskstack.server.cli import main\n"
        "for argv in (['--help'], ['bench', '--help']):\n"
        "    with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):\n"
        "        main(argv)"
    )
    assert loaded_after(code, NUMERICAL) == []


def test_a_wlp_solve_imports_no_scipy_optimize() -> None:
    """A default ``wlp`` solve loads HiGHS but not scipy.optimize (hqp's repair, on first use)."""
    code = (
        "from taskstack import HierarchicalProblem, Level, Rows, Solver\n"
        "p = HierarchicalProblem.build(2, [Level('a', Rows([[1, 0]], [0.5], [0.5]))])\n"
        "assert Solver('wlp').solve(p).ok"
    )
    assert loaded_after(code, ("scipy.optimize", "highspy")) == ["highspy"]


def test_verify_imports_no_solver(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``taskstack verify`` checks a certified result with numpy alone."""
    assert main(["solve", TWO, "--certificate"]) == 0
    result = tmp_path / "result.json"
    result.write_text(capsys.readouterr().out)
    code = (
        "import contextlib, io\nfrom taskstack.server.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main(['verify', {TWO!r}, {str(result)!r}]) == 0"
    )
    assert loaded_after(code, SOLVERS) == []


def test_import_taskstack_is_light_and_every_public_name_resolves() -> None:
    """``import taskstack`` loads no submodule; each name of ``__all__`` imports on access."""
    assert loaded_after("import taskstack", NUMERICAL) == []
    for name in taskstack.__all__:
        assert getattr(taskstack, name) is not None
        assert name in dir(taskstack)
    from taskstack import HierarchicalProblem, Solver, certify, verify

    assert Solver.__module__ == "taskstack.hlp.solver"
    assert HierarchicalProblem.__module__ == "taskstack.hlp.problem"
    assert {certify.__name__, verify.__name__} == {"certify", "verify"}
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        _ = taskstack.Nope  # type: ignore[attr-defined]


OWN_OPTION = {"solve": "--certificate", "run": "--headless", "serve": "--viser-port",
              "verify": "--json", "replay": "--metrics", "sweep": "--workers"}  # fmt: skip


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_subcommand_help_lists_its_own_arguments(
    command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """The lazily filled parser adds a subcommand's arguments before printing its help."""
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: taskstack {command}") and OWN_OPTION[command] in out
