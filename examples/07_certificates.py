"""Example 7: optimality certificates — computed once, checked from the numbers alone.

A random stack (seeded): 6 variables in [−1, 1], five levels of three equality rows, ℓ1
regularisation last. ``certify(problem, x)`` computes, per level, LP dual multipliers that
prove no point keeping the higher levels has a smaller violation; ``verify(problem, x,
certificate)`` checks them — signs exactly, stationarity and duality gap to tolerances — with no
solver (here from the certificate's JSON, as ``taskstack verify`` does). Three answers:

1. ``wlp-adaptive``'s: every level passes;
2. the same x moved by 1e-3 (still inside the box): it fails from L1 on, each level named;
3. fixed-γ ``wlp`` with γ = 2 (weights too close for this stack): level L2 is not minimal,
   and the report says by how much (its gap: value − proved bound).

Run: ``.venv/bin/python examples/07_certificates.py``
"""

from __future__ import annotations

import json

import numpy as np
from taskstack import HierarchicalProblem, Level, Rows, Solver, VerifyReport, certify, verify

SEED = 4


def random_stack(seed: int, n: int = 6, levels: int = 5, rows: int = 3) -> HierarchicalProblem:
    rng = np.random.default_rng(seed)
    stack = []
    for k in range(levels):
        A, target = rng.standard_normal((rows, n)), rng.uniform(-1.0, 1.0, rows)
        stack.append(Level(f"L{k + 1}", Rows(A, target, target)))
    return HierarchicalProblem.build(n, stack, x_lb=-np.ones(n), x_ub=np.ones(n))


def checked(label: str, problem: HierarchicalProblem, x: np.ndarray) -> VerifyReport:
    """Certify ``x``, send the certificate through JSON, verify it; print the report."""
    certificate = certify(problem, x, regularization="l1")
    document = json.loads(json.dumps(certificate.to_json()))  # what a file would hold
    report = verify(problem, x, document, regularization="l1")
    print(f"{label}: {'VERIFIED' if report.ok else 'NOT VERIFIED'}")
    print(report.format())
    return report


problem = random_stack(SEED)
adaptive = Solver("wlp-adaptive", regularization="l1").solve(problem)
checked("1. wlp-adaptive", problem, adaptive.x)

rng = np.random.default_rng(0)
moved = np.clip(adaptive.x + 1e-3 * rng.standard_normal(problem.n), -1.0, 1.0)
checked("\n2. wlp-adaptive's x moved by 1e-3", problem, moved)

weighted = Solver("wlp", regularization="l1", gamma=2.0).solve(problem)
checked("\n3. wlp, fixed γ = 2", problem, weighted.x)
print("\nviolation per level:", " ".join(problem.level_names))
for label, x in (("wlp-adaptive", adaptive.x), ("wlp γ = 2", weighted.x)):
    print(f"  {label:<13}", " ".join(f"{v:.4f}" for v in problem.violations(x)))
