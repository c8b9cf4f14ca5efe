"""Hierarchical LP core: SLP, WLP, adaptive WLP, duality-trick LP, HQP baseline."""

from taskstack.hlp.problem import HierarchicalProblem, Level, Rows
from taskstack.hlp.result import SolveResult, Status, Verification
from taskstack.hlp.settings import Method, RateBounds, Regularization
from taskstack.hlp.solver import Solver, solve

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
