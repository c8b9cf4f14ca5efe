"""Taskstack: strictly hierarchical task specifications solved as one weighted LP.

The public surface::

    from taskstack import HierarchicalProblem, Solver, solve
"""

from taskstack.hlp import (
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
from taskstack.hlp.certificate import Certificate, VerifyReport, certify, verify

__all__ = [
    "Certificate",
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
    "VerifyReport",
    "certify",
    "solve",
    "verify",
]
