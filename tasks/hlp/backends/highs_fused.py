"""What a kept HiGHS LP does for a caller whose kernel loads and checks it (:class:`FusedLoad`).

The fused wlp step (:mod:`taskstack.hlp.methods.wlp_fused`) writes the next model's costs and
bounds into the LP's own buffers and checks the kept basis there, in one compiled call; these
methods hand it the buffers and record what it did as :meth:`HighsLP.load` and
:meth:`HighsLP.solve` would have.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from taskstack.hlp.backends.kept_basis import CheckedBasis, KeptBasis
from taskstack.hlp.model import BackendSolution
from taskstack.tolerances import KEPT_BASIS_MAX_ENTRIES


class FusedLoad:
    """:class:`taskstack.hlp.backends.highs.HighsLP`'s side of the fused wlp step."""

    def kept_check_target(
        self, shape: tuple[int, int], csr: tuple[np.ndarray, np.ndarray, np.ndarray]
    ) -> tuple[KeptBasis, np.ndarray, np.ndarray] | None:
        """The basis the next :meth:`load` of a model with this ``shape`` and row-wise pattern
        ``csr`` (the same arrays) would check, the cost buffer and the ``[lb | ub | 0]`` buffer
        to write its numbers into; None when that load would not check (then load as usual).
        Then :meth:`adopt_checked` (the basis held) or :meth:`adopt_refused` (it did not)."""
        lp: Any = self
        own = lp._model
        if (not lp.check_basis or own is None or lp._shape != shape
                or own.starts is not csr[0] or own.index is not csr[1]
                or own.values is not csr[2] or lp.pause.pending()
                or shape[0] * shape[1] > KEPT_BASIS_MAX_ENTRIES):  # fmt: skip
            return None
        if lp._lazy:  # the pivots' basis (usable by construction)
            return (lp._kept, own.c, lp._lbub) if lp._kept.usable else None
        basis = lp.basis()
        if not basis.valid:
            return None
        if lp._kept is None:
            lp._kept = lp._kept_form(basis)
        return (lp._kept, own.c, lp._lbub) if lp._kept.usable else None

    def _loaded(self) -> bool:
        """What :meth:`load` and the start of :meth:`solve` record for a model the caller's
        kernel wrote (numbers in range: it checked them); True when the solve counts."""
        lp: Any = self
        lp._in_range = True
        lp._synced = lp._rejected = False
        lp._A = lp._factor = None
        lp.pause.new_call()
        lp._try_check = True
        return bool(lp.pause.counts())

    def adopt_checked(self, checked: CheckedBasis) -> None:
        """The caller's kernel loaded the model into :meth:`kept_check_target`'s buffers and
        found the kept basis optimal (``checked``): recorded as a load and a solve the check
        answered (HiGHS is neither given the model nor run)."""
        self._loaded()
        lp: Any = self
        lp._factor = checked

    def adopt_refused(self, deadline: float | None) -> BackendSolution | None:
        """The caller's kernel loaded the model into :meth:`kept_check_target`'s buffers and
        the kept basis failed its check: what :meth:`solve` does next — the pivots from it,
        within what is left until ``deadline`` (a ``perf_counter`` instant; None: the default
        limit). None when they do not end at an optimal basis: then load the model and solve
        as usual — the call goes on, to HiGHS at once, as :meth:`solve` would."""
        lp: Any = self
        counts = self._loaded()
        t0 = time.perf_counter()
        budget = float("inf") if deadline is None else deadline - t0
        pivoted = lp._pivot(t0, budget) if budget > 0.0 else None
        if pivoted is None:  # as solve goes on after failed pivots: the call stays open
            lp._try_check = False
            lp.pause.missed(counts)
            lp._call_open = True
        return pivoted
