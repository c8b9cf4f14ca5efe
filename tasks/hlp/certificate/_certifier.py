"""The certifier: multipliers proving each level of an answer optimal, computed post hoc.

One HiGHS LP per level that zero multipliers do not already prove (:mod:`._highs_lp`); the
duals are projected onto the sign conditions so that :func:`verify` accepts them exactly.
Least-squares answers (hqp) take :mod:`._qp_certifier`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from taskstack.hlp.certificate._form import StackForm, certified_steps, stack_form
from taskstack.hlp.certificate._highs_lp import CertificateLP
from taskstack.hlp.certificate._qp_certifier import certify_least_squares
from taskstack.hlp.certificate._schema import (
    L2_STEP,
    LEAST_SQUARES,
    LEXICOGRAPHIC_L1,
    LP_LEVEL,
    Certificate,
    CertifyError,
    LevelCertificate,
)
from taskstack.hlp.certificate._verifier import check_level, hierarchy_of
from taskstack.hlp.problem import HierarchicalProblem, Rows, row_violation
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import RateBounds, Regularization
from taskstack.tolerances import CERT_GAP_ABS, CERT_GAP_DISTANCE, CERT_GAP_REL, CERT_STATIONARITY

_NOISE = 0.1  # |z| below this fraction of the stationarity tolerance is noise


def certify(
    problem: HierarchicalProblem,
    x: np.ndarray | Sequence[float],
    *,
    rate_bounds: RateBounds | None = None,
    regularization: Regularization | str = Regularization.NONE,
    l2_Q: np.ndarray | None = None,
    hierarchy: str = LEXICOGRAPHIC_L1,
) -> Certificate:
    """Multipliers proving each level of ``x`` optimal, computed with HiGHS post hoc.

    One elastic LP holds every level (rows unit-normalised for HiGHS, duals converted back to
    document units). For each level ``k`` that zero multipliers do not already prove (e.g.
    ``v_k(x) = 0``) it minimises ``v_k`` with the earlier levels kept at ``v_i(x)`` and reads the
    duals; the ℓ2 step minimises ``(Qx)·x`` with every level kept. The multipliers are then
    projected onto the sign conditions and ``z`` is set from stationarity. Independent of how
    x was found: for an x that is not optimal the certificate's gap says by how much a level
    could improve, and :func:`verify` fails it.

    ``hierarchy="least_squares"`` certifies hqp's claim instead: each level's ``½‖r_k‖²`` in
    turn (its last non-zero level damped by ``HQP_DAMPING·½xᵀQx`` with regularisation), one
    HiGHS LP per level for the multipliers of its linearisation (:mod:`._qp_certifier`).

    Raises:
        CertifyError: a level LP did not solve (e.g. the hard set is empty).
        ValueError: x has the wrong length or is not finite, or a row has lb > ub.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size != problem.n or not np.all(np.isfinite(x)):
        raise ValueError(f"x must be {problem.n} finite numbers")
    reg = Regularization(regularization)
    st = stack_form(problem, rate_bounds, reg, l2_Q, hierarchy)
    for rows in (st.hard, *st.levels):
        if np.any(rows.lb > rows.ub):
            raise ValueError("a row has lb > ub")
    viol = np.array([row_violation(r, x).sum() for r in st.levels])
    if hierarchy == LEAST_SQUARES:
        out = []
        for (_, obj, nblocks, _), lc in zip(certified_steps(st), certify_least_squares(st, x),
                                            strict=True):  # fmt: skip
            check = check_level(st, x, viol, obj, nblocks, lc)
            out.append(_with_values(lc, check.value, check.lower_bound))
        return Certificate(st.n, reg.value, tuple(out), hierarchy, st.damping)
    lp: CertificateLP | None = None
    out = []
    for name, obj, nblocks, nkeep in certified_steps(st):
        c = st.Q @ x if obj == L2_STEP else np.zeros(st.n)  # type: ignore[operator]
        lc = _zero(st, name, obj, nblocks, nkeep)
        if not _zero_suffices(st, viol, obj, nblocks, c):
            lp = lp or CertificateLP(st)
            own = nblocks - 1 if obj == LP_LEVEL else -1
            duals = lp.solve(own, c, viol[:nkeep])
            if duals is None:
                raise CertifyError(f"level {name!r}: its LP did not solve ({lp.status})")
            lc = _project(st, name, obj, nblocks, nkeep, c, *duals)
        check = check_level(st, x, viol, obj, nblocks, lc)
        out.append(_with_values(lc, check.value, check.lower_bound))
    return Certificate(st.n, reg.value, tuple(out))


def certify_result(
    problem: HierarchicalProblem,
    result: SolveResult,
    *,
    rate_bounds: RateBounds | None = None,
    l2_Q: np.ndarray | None = None,
) -> dict[str, Any]:
    """``result.to_json()`` with ``"certificate"`` (or null) and ``"certificate_error"``.

    What ``taskstack solve --certificate`` prints and ``POST /api/solve?certificate=true``
    returns. The certificate is null when the result is not optimal (error null) or when
    certify failed (error says why).
    """
    out = result.to_json()
    cert, err = None, None
    if result.ok and result.x is not None:
        try:
            cert = certify(problem, result.x, rate_bounds=rate_bounds,
                           regularization=result.regularization, l2_Q=l2_Q,
                           hierarchy=hierarchy_of(result.method)).to_json()  # fmt: skip
        except (CertifyError, ValueError) as e:
            err = str(e)
    out["certificate"] = cert
    out["certificate_error"] = err
    return out


def _zero_suffices(st: StackForm, viol: np.ndarray, obj: str, nblocks: int, c: np.ndarray) -> bool:
    """Whether all-zero multipliers pass ``verify`` (what ``check_level`` computes for them)."""
    if obj == L2_STEP:
        return not np.any(c)
    v = float(viol[nblocks - 1])
    return v <= CERT_GAP_ABS + CERT_GAP_REL * v + CERT_GAP_DISTANCE * float(
        st.norm_sums[nblocks - 1]
    )


def _zero(st: StackForm, name: str, obj: str, nblocks: int, nkeep: int) -> LevelCertificate:
    rows = tuple(np.zeros(st.levels[i].m) for i in range(nblocks))
    return LevelCertificate(name, obj, np.zeros(st.hard.m), np.zeros(st.n), rows,
                            np.zeros(nkeep), 0.0, 0.0)  # fmt: skip


def _with_values(lc: LevelCertificate, value: float, bound: float) -> LevelCertificate:
    return LevelCertificate(lc.name, lc.objective, lc.hard, lc.box, lc.rows, lc.keep,
                            value, bound)  # fmt: skip


def _project(
    st: StackForm,
    name: str,
    obj: str,
    nblocks: int,
    nkeep: int,
    c: np.ndarray,
    y_hard: np.ndarray,
    y_rows: list[np.ndarray],
    keep: np.ndarray,
) -> LevelCertificate:
    """HiGHS duals → a certificate satisfying the sign conditions exactly."""

    def sides(y: np.ndarray, rows: Rows) -> np.ndarray:
        y = np.where(np.isfinite(rows.lb), y, np.minimum(y, 0.0))
        return np.where(np.isfinite(rows.ub), y, np.maximum(y, 0.0))

    own = nblocks - 1 if obj == LP_LEVEL else -1
    y0 = sides(y_hard, st.hard)
    pi = np.maximum(keep[:nkeep], 0.0)
    ys = []
    for i in range(nblocks):
        y = sides(y_rows[i], st.levels[i])
        if i == own:
            y = np.clip(y, -1.0, 1.0)
        else:  # raising π costs π·v_i in the bound; clipping y would cost stationarity
            pi[i] = max(pi[i], float(np.abs(y).max(initial=0.0)))
        ys.append(y)
    # z from stationarity (exact on every finite side), then its own sign conditions. Where
    # |z| is rounding noise of Aᵀy it stays a residual: on a far bound (the random family's
    # ±1e6) a 1e-12 z would lower the bound by 1e-6.
    z, T = c.copy(), np.abs(c) + np.abs(st.hard.A).T @ np.abs(y0)
    z -= st.hard.A.T @ y0
    for i in range(nblocks):
        z -= st.levels[i].A.T @ ys[i]
        T += np.abs(st.levels[i].A).T @ np.abs(ys[i])
    z[np.abs(z) <= _NOISE * CERT_STATIONARITY * (1.0 + T)] = 0.0
    z = np.where(np.isfinite(st.lo), z, np.minimum(z, 0.0))
    z = np.where(np.isfinite(st.hi), z, np.maximum(z, 0.0))
    return LevelCertificate(name, obj, y0, z, tuple(ys), pi, 0.0, 0.0)
