"""Hierarchical LP core: SLP, WLP, adaptive WLP, duality-trick LP, HQP baseline.

Names are imported on first use: ``taskstack.hlp.problem`` or the verifier load without the
solvers (HiGHS, DAQP, ProxSuite, SciPy) behind :class:`Solver`.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
    from taskstack.hlp.result import SolveResult, Status, Verification
    from taskstack.hlp.settings import Method, QPBackend, RateBounds, Regularization, SolverSettings
    from taskstack.hlp.solver import Solver, solve

# public name → the module defining it
_HOMES = {
    "HierarchicalProblem": "taskstack.hlp.problem",
    "Level": "taskstack.hlp.problem",
    "Method": "taskstack.hlp.settings",
    "QPBackend": "taskstack.hlp.settings",
    "RateBounds": "taskstack.hlp.settings",
    "Regularization": "taskstack.hlp.settings",
    "Rows": "taskstack.hlp.problem",
    "SolveResult": "taskstack.hlp.result",
    "Solver": "taskstack.hlp.solver",
    "SolverSettings": "taskstack.hlp.settings",
    "Status": "taskstack.hlp.result",
    "Verification": "taskstack.hlp.result",
    "solve": "taskstack.hlp.solver",
}

__all__ = [
    "HierarchicalProblem",
    "Level",
    "Method",
    "QPBackend",
    "RateBounds",
    "Regularization",
    "Rows",
    "SolveResult",
    "Solver",
    "SolverSettings",
    "Status",
    "Verification",
    "solve",
]


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'taskstack.hlp' has no attribute {name!r}")
    value = getattr(import_module(home), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
