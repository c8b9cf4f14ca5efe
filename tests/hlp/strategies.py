"""Hypothesis strategies over small random hierarchies (feasible hard level by construction)."""

from __future__ import annotations

from hypothesis import strategies as st
from taskstack.hlp.random_family import make_hierarchy

hierarchies = st.builds(
    make_hierarchy,
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 6),
    n_levels=st.integers(1, 5),
    integer=st.booleans(),
)
