"""Hierarchical LP core: SLP, WLP, adaptive WLP, duality-trick LP, HQP baseline."""

from tasks.hlp.problem import HierarchicalProblem, Level, Rows
from tasks.hlp.result import SolveResult, Status, Verification
from tasks.hlp.settings import Method, RateBounds, Regularization
from tasks.hlp.solver import Solver, solve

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
