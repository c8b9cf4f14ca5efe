"""Taskstack: strictly hierarchical task specifications solved as one weighted LP.

The public surface::

    from taskstack import HierarchicalProblem, Solver, solve

Each name is imported on first use, so ``import taskstack`` (and every command line tool
that only needs part of the package) stays light.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from taskstack.hlp import (
        HierarchicalProblem,
        Level,
        Method,
        QPBackend,
        RateBounds,
        Regularization,
        Rows,
        Solver,
        SolveResult,
        SolverSettings,
        Status,
        Verification,
        solve,
    )
    from taskstack.hlp.certificate import Certificate, VerifyReport, certify, verify

# public name → the module defining it
_HOMES = {
    "Certificate": "taskstack.hlp.certificate",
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
    "VerifyReport": "taskstack.hlp.certificate",
    "certify": "taskstack.hlp.certificate",
    "solve": "taskstack.hlp.solver",
    "verify": "taskstack.hlp.certificate",
}

__all__ = [
    "Certificate",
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
    "VerifyReport",
    "certify",
    "solve",
    "verify",
]


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'taskstack' has no attribute {name!r}")
    value = getattr(import_module(home), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
