"""The all-levels elastic LP of the certifier, set up once in HiGHS and re-solved per level."""

from __future__ import annotations

import os
import sys

import highspy
import numpy as np
from taskstack.hlp.certificate._form import StackForm
from taskstack.hlp.certificate._schema import CertifyError
from taskstack.hlp.problem import Rows, row_norms
from taskstack.tolerances import (
    LP_DUAL_FEASIBILITY,
    LP_PRIMAL_FEASIBILITY,
    SLP_KEEP_ABS,
    SLP_KEEP_REL,
    SLP_MAX_WIDEN,
)


class CertificateLP:
    """The all-levels elastic LP in HiGHS: columns ``[x | p, q per soft row]``, rows
    ``[hard | soft | one keep per level]``, every non-zero row unit-normalised."""

    def __init__(self, st: StackForm) -> None:
        n = st.n
        self.n = n
        self.status = ""
        soft = Rows.stack(list(st.levels), n)
        self.m_levels = np.array([r.m for r in st.levels], dtype=int)
        self.level_of = np.repeat(np.arange(len(st.levels)), self.m_levels)
        hn = row_norms(st.hard.A)
        self.hard_scale = np.where(hn > 0.0, hn, 1.0)
        sn = row_norms(soft.A)
        self.soft_scale = np.where(sn > 0.0, sn, 1.0)  # all-zero row: slack cost 1
        has_p, has_q = np.isfinite(soft.lb), np.isfinite(soft.ub)
        ms, mh, p = soft.m, st.hard.m, len(st.levels)
        self.p_col = np.full(ms, -1)
        self.q_col = np.full(ms, -1)
        ncol = n
        for j in range(ms):
            if has_p[j]:
                self.p_col[j], ncol = ncol, ncol + 1
            if has_q[j]:
                self.q_col[j], ncol = ncol, ncol + 1
        self.ncol = ncol
        self.nrow = mh + ms + p
        self.mh, self.ms = mh, ms
        M = np.zeros((self.nrow, ncol))
        M[:mh, :n] = st.hard.A / self.hard_scale[:, None]
        M[mh : mh + ms, :n] = soft.A / self.soft_scale[:, None]
        rows_j = mh + np.arange(ms)
        M[rows_j[has_p], self.p_col[has_p]] = 1.0
        M[rows_j[has_q], self.q_col[has_q]] = -1.0
        keep_rows = mh + ms + self.level_of
        M[keep_rows[has_p], self.p_col[has_p]] = self.soft_scale[has_p]
        M[keep_rows[has_q], self.q_col[has_q]] = self.soft_scale[has_q]
        self.keep_row0 = mh + ms
        rlb = np.concatenate([st.hard.lb / self.hard_scale, soft.lb / self.soft_scale,
                              np.full(p, -np.inf)])  # fmt: skip
        rub = np.concatenate([st.hard.ub / self.hard_scale, soft.ub / self.soft_scale,
                              np.full(p, np.inf)])  # fmt: skip
        clb = np.concatenate([st.lo, np.zeros(ncol - n)])
        cub = np.concatenate([st.hi, np.full(ncol - n, np.inf)])
        mask = M != 0.0
        starts = np.zeros(self.nrow, dtype=np.int32)
        if self.nrow > 1:
            np.cumsum(mask.sum(axis=1)[:-1], out=starts[1:])
        index = np.nonzero(mask)[1].astype(np.int32)
        self.h = quiet_highs()
        status = self.h.passModel(
            ncol, self.nrow, int(index.size), 2, 1, 0.0,
            np.zeros(ncol), clb, cub, rlb, rub, starts, index, M[mask],
            np.zeros(ncol, dtype=np.int32),
        )  # fmt: skip
        if status == highspy.HighsStatus.kError:
            raise CertifyError("HiGHS rejected the certificate LP")
        self.cols = np.arange(ncol, dtype=np.int32)
        self.keep_idx = np.arange(self.keep_row0, self.nrow, dtype=np.int32)

    def solve(
        self, own: int, c_x: np.ndarray, kept: np.ndarray
    ) -> tuple[np.ndarray, list[np.ndarray], np.ndarray] | None:
        """Minimise level ``own``'s violation (or ``c_x·x`` when own < 0) with the first
        ``len(kept)`` levels kept at ``kept``; return (y_hard, y per level, π) in doc units."""
        cost = np.zeros(self.ncol)
        cost[: self.n] = c_x
        if own >= 0:
            sel = self.level_of == own
            for cols in (self.p_col[sel], self.q_col[sel]):
                ok = cols >= 0
                cost[cols[ok]] = self.soft_scale[sel][ok]
        self.h.changeColsCost(self.ncol, self.cols, cost)
        p = self.nrow - self.keep_row0
        widen = 0.0
        while True:
            ub = np.full(p, np.inf)
            ub[: kept.size] = kept + widen * (SLP_KEEP_ABS + SLP_KEEP_REL * np.abs(kept))
            self.h.changeRowsBounds(p, self.keep_idx, np.full(p, -np.inf), ub)
            if self._run():
                break
            # A hot start can fail, and a keep of exactly v_i(x) can be a hair too tight:
            # any keep gives valid multipliers (dual feasibility does not involve the bounds).
            self.h.clearSolver()
            if self._run():
                break
            widen = 1.0 if widen == 0.0 else 10.0 * widen
            if widen > SLP_MAX_WIDEN:
                return None
        sol = self.h.getSolution()
        rd = np.asarray(sol.row_dual)
        y_hard = rd[: self.mh] / self.hard_scale
        y_soft = rd[self.mh : self.mh + self.ms] / self.soft_scale
        y_rows = np.split(y_soft, np.cumsum(self.m_levels)[:-1])
        keep = -rd[self.keep_row0 :]  # a ≤ row's dual is ≤ 0 in a minimisation
        return y_hard, y_rows, keep

    def _run(self) -> bool:
        self.h.run()
        status = self.h.getModelStatus()
        self.status = self.h.modelStatusToString(status)
        return status == highspy.HighsModelStatus.kOptimal


_BANNER_SILENCED = False


def quiet_highs() -> highspy.Highs:
    """A quiet HiGHS object; the first of a process prints a banner on fd 1 (the CLI's JSON)."""
    global _BANNER_SILENCED
    if not _BANNER_SILENCED:
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            with open(os.devnull, "w") as null:
                os.dup2(null.fileno(), 1)
                h = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        _BANNER_SILENCED = True
    else:
        h = highspy.Highs()
    for name, value in {
        "output_flag": False,
        "presolve": "off",  # keeps the basis between levels
        "threads": 1,
        "primal_feasibility_tolerance": LP_PRIMAL_FEASIBILITY,
        "dual_feasibility_tolerance": LP_DUAL_FEASIBILITY,
    }.items():
        h.setOptionValue(name, value)
    return h
