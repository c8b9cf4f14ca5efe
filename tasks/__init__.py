"""Taskstack: strictly hierarchical task specifications solved as one weighted LP.

The public surface::

    from tasks import HierarchicalProblem, Solver, solve
"""

from tasks.hlp import (
    HierarchicalProblem,
    Level,
    Method,
    RateBounds,
    Regularization,
    Rows,
    Solver,
    SolveResult,
    Status,
    Verification,
    solve,
)

__all__ = [
    "HierarchicalProblem",
    "Level",
    "Method",
    "RateBounds",
    "Regularization",
    "Rows",
    "SolveResult",
    "Solver",
    "Status",
    "Verification",
    "solve",
]
