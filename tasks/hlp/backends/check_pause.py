"""When a kept HiGHS LP skips its kept-basis check (:class:`CheckPause`).

In a transient the check of the last basis would mostly fail, and HiGHS run every call stays
in the caches; so a call whose check failed pauses the check until a few calls in a row
started at an optimal basis again (docs/ARCHITECTURE.md, the kept basis).
"""

from __future__ import annotations

KEPT_BASIS_RESUME_AFTER = 3  # calls in a row that start at an optimal basis end a pause


class CheckPause:
    """When :class:`HighsLP` skips its kept-basis check (see its docstring): after a call whose
    counted check failed, until ``resume_after`` calls in a row had their counted HiGHS runs
    take 0 iterations. A solve counts when it is the first of its call, or always with
    ``any_solve``."""

    def __init__(self, *, any_solve: bool = False) -> None:
        self.any_solve = any_solve
        self.resume_after = KEPT_BASIS_RESUME_AFTER
        self.paused = False
        self._first = True  # the next solve is the first of this call
        self._missed = False  # a counted check failed this call
        self._runs = self._pivots = 0  # counted HiGHS runs of this call, their iterations
        self._calm = 0  # calls in a row at an optimal basis, while paused

    def new_call(self) -> bool:
        """Start a call (a load); True when its solves skip the check."""
        if self.paused:  # the previous calls decide
            self._calm = self._calm + 1 if self._runs and not self._pivots else 0
            self.paused = self._calm < self.resume_after
        else:
            self.paused = self._missed
        self._first, self._missed, self._runs, self._pivots = True, False, 0, 0
        return self.paused

    def pending(self) -> bool:
        """What :meth:`new_call` would return now, without starting the call."""
        if self.paused:
            calm = self._calm + 1 if self._runs and not self._pivots else 0
            return calm < self.resume_after
        return self._missed

    def counts(self) -> bool:
        """Start a solve; True when it counts."""
        counts, self._first = self._first or self.any_solve, False
        return counts

    def missed(self, counts: bool) -> None:
        self._missed = self._missed or counts

    def ran(self, iterations: int) -> None:
        self._runs += 1
        self._pivots += iterations
