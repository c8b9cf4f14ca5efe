"""What the loop process loads before its first step: the imports the solver defers.

The solver defers slow imports to their first use so that ``taskstack --help`` and one-shot
solves stay light: SciPy's optimisation and LAPACK wrappers (the ℓ2 step's polish, hqp's
repair, the kept-basis check) and the compiled kernels. In a live loop that first use falls
between two steps — importing ``scipy.optimize`` alone lasts dozens of control periods.
:func:`warm_up` pays these costs at start-up instead, before the heap is settled.
"""

from __future__ import annotations

import importlib

from taskstack.hlp import kernels
from taskstack.stack import kernels as stack_kernels

DEFERRED_IMPORTS = ("scipy.optimize", "scipy.linalg.lapack")


def warm_up() -> None:
    """Import every module in ``DEFERRED_IMPORTS`` and load the compiled kernels (the
    solver's and the stack rows')."""
    for name in DEFERRED_IMPORTS:
        importlib.import_module(name)
    kernels.warm_up()
    stack_kernels.warm_up()


__all__ = ["DEFERRED_IMPORTS", "warm_up"]
