"""Taskstack benchmarks: accuracy (letter Table I), DT vs SLP (Fig. 3), hot-started loop.

Run ``python -m benchmarks accuracy|dt|hotstart --help`` (or ``taskstack bench …``).
"""
