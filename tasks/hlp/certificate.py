"""Checkable certificates of lexicographic optimality.

An answer ``x*`` of a hierarchy is lexicographically optimal iff, for every LP level ``k``
(the relaxable levels, then ``x = 0`` with ℓ1 regularisation),

    v_k(x*) = min { v_k(x) : x ∈ H, v_i(x) ≤ v_i(x*) for i < k },

``H`` the hard set: hard rows ``lb_0 ≤ A_0 x ≤ ub_0`` and the box ``l ≤ x ≤ u`` (the problem's
box intersected with the rate box). A *certificate* holds, per level, multipliers of the
elastic form of that LP (document units, slack cost 1 per unit of violation):

    min  Σ_j t_kj
    s.t. lb_0 ≤ A_0 x ≤ ub_0,   l ≤ x ≤ u,
         a_ij·x + t_ij ≥ lb_ij,  a_ij·x − t_ij ≤ ub_ij,  t_ij ≥ 0      (i ≤ k, each row j)
         Σ_j t_ij ≤ v_i(x*)                                            (i < k, the keeps)

Multipliers are signed, one per row or variable: ``y > 0`` acts on a lower side, ``y < 0`` on
an upper side (``y_0`` hard rows, ``y_i`` rows of level ``i``, ``z`` the box), ``π_i ≥ 0`` the
keeps. They are *dual feasible* when

* signs: ``y > 0`` only where that row's (or box's) lower side is finite, ``y < 0`` only where
  the upper side is; ``|y_kj| ≤ 1`` (the level's own rows), ``|y_ij| ≤ π_i`` (kept levels);
* stationarity in x: ``A_0ᵀ y_0 + Σ_{i≤k} A_iᵀ y_i + z = c`` (``c = 0`` for an LP level).

Then for every feasible x (weak duality; ``y⁺ = max(y, 0)``, ``y⁻ = max(−y, 0)``)

    v_k(x) ≥ D_k = Σ_rows (lb·y⁺ − ub·y⁻) + Σ_box (l·z⁺ − u·z⁻) − Σ_{i<k} π_i v_i(x*),

so ``v_k(x*) − D_k ≤ tol`` proves the level optimal to within ``tol``. All-zero rows,
equalities (``lb = ub``: y of either sign) and one-sided rows need no special case.

ℓ2 regularisation ``½ xᵀQx`` (Q ⪰ 0) is certified the same way with every LP level kept:
convexity gives ``½ xᵀQx ≥ ½ x*ᵀQx* + c·(x − x*)`` with ``c = Qx*``, so a dual of
``min c·x`` over the kept set with bound ``D`` proves ``½ xᵀQx ≥ ½ x*ᵀQx* − (c·x* − D)``:
the first-order (KKT) condition of the QP over the lexicographic optimum set.

``certify`` computes the multipliers post hoc (one HiGHS LP per violated level, hot-started
from the previous level) and projects them onto the sign conditions exactly; ``verify``
checks primal feasibility, signs, stationarity and gap from the numbers alone with the
``CERT_*`` tolerances of :mod:`taskstack.tolerances`. What a pass proves, up to the stationarity
residual: every x that satisfies the hard rows and the box with a margin δ (a distance, δ =
``CERT_GAP_DISTANCE``) and has ``v_i(x) ≤ v_i(x*) − δ N_i`` for ``i < k`` (``N_i = Σ_j ‖a_ij‖``)
has ``v_k(x) ≥ v_k(x*) − (CERT_GAP_ABS + CERT_GAP_REL·S_k + δ N_k)``: the margin adds
``δ·(Σ|y_0,r|‖a_0,r‖ + Σ|z_i| + Σ π_i N_i)`` to the bound, which the gap tolerance spends.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import highspy
import numpy as np
from taskstack.hlp.problem import HierarchicalProblem, Rows, row_norms, row_violation
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import RateBounds, Regularization
from taskstack.tolerances import (
    CERT_GAP_ABS,
    CERT_GAP_DISTANCE,
    CERT_GAP_REL,
    CERT_PRIMAL,
    CERT_PSD,
    CERT_SIGN,
    CERT_STATIONARITY,
    LP_DUAL_FEASIBILITY,
    LP_PRIMAL_FEASIBILITY,
    SLP_KEEP_ABS,
    SLP_KEEP_REL,
    SLP_MAX_WIDEN,
)

FORMAT = "taskstack-lexicographic-dual/1"
REGULARIZATION_LEVEL = "regularization"  # the name SolveResult gives the appended level
_NOISE = 0.1  # certify: |z| below this fraction of the stationarity tolerance is noise
LP_LEVEL = "l1"  # objective of an LP level: its ℓ1 violation
L2_STEP = "l2"  # objective of the ℓ2 step: ½ xᵀQx (certified through c = Qx*)


class CertificateError(ValueError):
    """A certificate or result that cannot be checked; each entry is ``field: reason``."""

    def __init__(self, errors: list[str]) -> None:
        super().__init__("; ".join(errors))
        self.errors = errors


class CertifyError(RuntimeError):
    """``certify`` could not compute a level's multipliers (its LP did not solve)."""


@dataclass(frozen=True, eq=False)
class LevelCertificate:
    """Multipliers proving one level optimal (see the module docstring for the LP).

    Attributes:
        name: the level's name (``"regularization"`` for the appended level).
        objective: ``"l1"`` (an LP level) or ``"l2"`` (the ℓ2 step).
        hard: ``y_0``, one per hard row.
        box: ``z``, one per variable (the box intersected with the rate box).
        rows: ``y_i`` for the LP levels ``i ≤ k`` (ℓ2 step: every LP level), one per row.
        keep: ``π_i ≥ 0`` for ``i < k`` (ℓ2 step: every LP level).
        value: what certify saw at ``x``: ``v_k(x)`` or ``½ xᵀQx`` (informational; verify
            recomputes it).
        lower_bound: the proved bound ``D_k`` (informational; verify recomputes it).
    """

    name: str
    objective: str
    hard: np.ndarray
    box: np.ndarray
    rows: tuple[np.ndarray, ...]
    keep: np.ndarray
    value: float
    lower_bound: float

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "objective": self.objective,
            "value": float(self.value),
            "lower_bound": float(self.lower_bound),
            "hard": _floats(self.hard),
            "box": _floats(self.box),
            "rows": [_floats(r) for r in self.rows],
            "keep": _floats(self.keep),
        }


@dataclass(frozen=True, eq=False)
class Certificate:
    """One :class:`LevelCertificate` per LP level, then one for the ℓ2 step if any."""

    n: int
    regularization: str
    levels: tuple[LevelCertificate, ...]

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "n": self.n,
            "regularization": self.regularization,
            "levels": [lc.to_json() for lc in self.levels],
        }

    @staticmethod
    def from_json(data: object, *, where: str = "certificate") -> Certificate:
        """Parse :meth:`to_json` output.

        Raises:
            CertificateError: naming each bad field (``certificate.levels[1].rows[0][2]: ...``).
        """
        errors: list[str] = []
        if not isinstance(data, Mapping):
            raise CertificateError([f"{where}: expected an object, got {_kind(data)}"])
        if data.get("format") != FORMAT:
            errors.append(f"{where}.format: expected {FORMAT!r}, got {data.get('format')!r}")
        n = data.get("n")
        if not isinstance(n, int) or isinstance(n, bool) or n < 0:
            errors.append(f"{where}.n: expected an integer ≥ 0, got {n!r}")
        reg = data.get("regularization")
        if reg not in {r.value for r in Regularization}:
            errors.append(f"{where}.regularization: expected none, l1 or l2, got {reg!r}")
        raw = data.get("levels")
        if not isinstance(raw, list):
            errors.append(f"{where}.levels: expected a list, got {_kind(raw)}")
            raw = []
        levels = []
        for k, lv in enumerate(raw):
            parsed = _level_from_json(lv, f"{where}.levels[{k}]", errors)
            if parsed is not None:
                levels.append(parsed)
        if errors:
            raise CertificateError(errors)
        return Certificate(int(n), str(reg), tuple(levels))  # type: ignore[arg-type]


@dataclass(frozen=True)
class LevelCheck:
    """What ``verify`` found for one level (``value``/``lower_bound`` in the level's units)."""

    name: str
    objective: str
    value: float  # v_k(x), or ½ xᵀQx for the ℓ2 step
    lower_bound: float  # proved: no point of the kept set does better
    gap: float  # value − lower_bound
    gap_tol: float  # CERT_GAP_ABS + CERT_GAP_REL · S_k
    stationarity: float  # scaled ‖·‖∞ (see CERT_STATIONARITY)
    sign_violation: float  # largest violation of a sign condition (exact: must be 0)
    ok: bool
    messages: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "objective": self.objective,
            "value": _num(self.value),
            "lower_bound": _num(self.lower_bound),
            "gap": _num(self.gap),
            "gap_tol": _num(self.gap_tol),
            "stationarity": _num(self.stationarity),
            "sign_violation": _num(self.sign_violation),
            "ok": self.ok,
            "messages": list(self.messages),
        }


@dataclass(frozen=True)
class VerifyReport:
    """Outcome of ``verify``: ``ok`` iff x is feasible and every level's certificate holds."""

    ok: bool
    hard_violation: float  # scaled (see CERT_PRIMAL); 0 when feasible
    box_violation: float  # scaled (see CERT_PRIMAL); 0 when feasible
    levels: tuple[LevelCheck, ...]
    messages: tuple[str, ...]  # every failure, naming the level and what failed

    def to_json(self) -> dict[str, Any]:
        return {
            "ok": self.ok,
            "hard_violation": _num(self.hard_violation),
            "box_violation": _num(self.box_violation),
            "levels": [lc.to_json() for lc in self.levels],
            "messages": list(self.messages),
        }

    def format(self) -> str:
        """A per-level text report (what ``taskstack verify`` prints)."""
        lines = [
            f"  hard rows    violation {self.hard_violation:.2e} ≤ {CERT_PRIMAL:.0e}  "
            f"box {self.box_violation:.2e} ≤ {CERT_PRIMAL:.0e}"
        ]
        for lc in self.levels:
            mark = "ok  " if lc.ok else "FAIL"
            lines.append(
                f"  {mark} {lc.name:<16} value {lc.value:<13.6g} bound {lc.lower_bound:<13.6g} "
                f"gap {lc.gap:9.2e} ≤ {lc.gap_tol:.1e}  stationarity {lc.stationarity:.1e}  "
                f"signs {'ok' if lc.sign_violation <= CERT_SIGN else f'{lc.sign_violation:.1e}'}"
            )
        lines += [f"  {m}" for m in self.messages]
        return "\n".join(lines)


# --- the problem as the certificate sees it ------------------------------------------------


class _Stack(NamedTuple):
    """The hierarchy in certificate form: hard rows, merged box, LP levels, optional Q."""

    n: int
    hard: Rows
    lo: np.ndarray  # box ∩ rate box
    hi: np.ndarray
    names: tuple[str, ...]  # LP levels
    levels: tuple[Rows, ...]
    Q: np.ndarray | None  # ℓ2 step
    soft: Rows  # every LP level's rows, stacked in level order
    start: np.ndarray  # level i's rows are soft[start[i]:start[i + 1]]
    hard_norms: np.ndarray  # ‖a_r‖ of each hard row
    norm_sums: np.ndarray  # N_i = Σ_j ‖a_ij‖ per LP level
    # Over [hard rows | box | soft rows]: which sides exist, and the bounds (0 where missing).
    has_lb: np.ndarray
    has_ub: np.ndarray
    lb0: np.ndarray
    ub0: np.ndarray


def _stack(
    problem: HierarchicalProblem,
    rate_bounds: RateBounds | None,
    regularization: Regularization | str,
    l2_Q: np.ndarray | None,
) -> _Stack:
    reg = Regularization(regularization)
    n = problem.n
    lo, hi = np.asarray(problem.x_lb, float), np.asarray(problem.x_ub, float)
    if rate_bounds is not None:
        rlo, rhi = rate_bounds.box()
        lo, hi = np.maximum(lo, rlo), np.minimum(hi, rhi)
    names = [lv.name for lv in problem.levels]
    levels = [lv.rows for lv in problem.levels]
    if reg == Regularization.L1:
        names.append(REGULARIZATION_LEVEL)
        levels.append(Rows(np.eye(n), np.zeros(n), np.zeros(n)))
    Q = None
    if reg == Regularization.L2:
        Q = np.eye(n) if l2_Q is None else np.asarray(l2_Q, dtype=float).reshape(n, n)
    soft = Rows.stack(levels, n)
    m = np.array([r.m for r in levels], dtype=int)
    start = np.concatenate([[0], np.cumsum(m)]).astype(int)
    norms = row_norms(soft.A)
    norm_sums = np.add.reduceat(norms, start[:-1]) if soft.m else np.zeros(len(levels))
    norm_sums = np.where(m > 0, norm_sums, 0.0)  # reduceat repeats an entry for empty levels
    lb = np.concatenate([problem.hard.lb, lo, soft.lb])
    ub = np.concatenate([problem.hard.ub, hi, soft.ub])
    has_lb, has_ub = np.isfinite(lb), np.isfinite(ub)
    return _Stack(n, problem.hard, lo, hi, tuple(names), tuple(levels), Q, soft, start,
                  row_norms(problem.hard.A), norm_sums, has_lb, has_ub,
                  np.where(has_lb, lb, 0.0), np.where(has_ub, ub, 0.0))  # fmt: skip


def _entries(st: _Stack) -> list[tuple[str, str, int, int]]:
    """(name, objective, row blocks, keeps) of each certified step, in order."""
    p = len(st.levels)
    out = [(st.names[k], LP_LEVEL, k + 1, k) for k in range(p)]
    if st.Q is not None:
        out.append((REGULARIZATION_LEVEL, L2_STEP, p, p))
    return out


# --- checking ------------------------------------------------------------------------------


def _evaluate(
    st: _Stack,
    x: np.ndarray,
    viol: np.ndarray,
    objective: str,
    nblocks: int,
    lc: LevelCertificate,
) -> LevelCheck:
    """Check one level's multipliers at x (``viol``: every LP level's v_i(x))."""
    own = nblocks - 1 if objective == LP_LEVEL else -1
    nkeep = len(lc.keep)
    c = st.Q @ x if objective == L2_STEP else np.zeros(st.n)  # type: ignore[operator]
    end = int(st.start[nblocks])
    A = st.soft.A[:end]
    y = np.concatenate(lc.rows) if lc.rows else np.zeros(0)
    msgs: list[str] = []

    # Signs (exact), over [hard | box | rows]. Caps: 1 on the level's own rows, π_i on a
    # kept level's; a multiplier on a missing side (lb or ub infinite) is a violation.
    mh, n = st.hard.m, st.n
    k = mh + n + end
    yall = np.concatenate([lc.hard, lc.box, y])
    pos, neg = np.maximum(yall, 0.0), np.maximum(-yall, 0.0)
    side = np.where(st.has_lb[:k], 0.0, pos) + np.where(st.has_ub[:k], 0.0, neg)
    caps = np.append(lc.keep, 1.0)[np.minimum(np.arange(nblocks), nkeep)]
    side[mh + n :] = np.maximum(
        side[mh + n :], np.abs(y) - np.repeat(caps, np.diff(st.start[: nblocks + 1]))
    )
    worst, where = 0.0, ""
    if k and (m := float(side.max())) > 0.0:
        worst, j = m, int(side.argmax())
        if j < mh:
            where = f"hard[{j}]"
        elif j < mh + n:
            where = f"box[{j - mh}]"
        else:
            j -= mh + n
            i = int(np.searchsorted(st.start, j, side="right")) - 1
            where = f"rows[{i}][{j - st.start[i]}] (level {st.names[i]!r})"
    if nkeep and (m := float(-lc.keep.min())) > worst:
        worst, where = m, f"keep[{int(lc.keep.argmin())}]"
    if worst > CERT_SIGN:
        msgs.append(
            f"level {lc.name!r}: sign condition violated by {worst:.3g} at {where} (a multiplier "
            "on a missing side, |y| above its cap 1 or π_i, or π < 0)"
        )

    # Stationarity, relative to the terms summed per variable.
    s = st.hard.A.T @ lc.hard + A.T @ y + lc.box - c
    T = np.abs(st.hard.A).T @ np.abs(lc.hard) + np.abs(A).T @ np.abs(y) + np.abs(lc.box) + np.abs(c)
    scaled = np.abs(s) / (1.0 + T)
    stat = float(scaled.max(initial=0.0))
    if not stat <= CERT_STATIONARITY:
        msgs.append(
            f"level {lc.name!r}: stationarity residual {stat:.3g} > {CERT_STATIONARITY:.0e} "
            f"at x[{int(scaled.argmax())}]"
        )

    # Dual bound and gap: D = Σ (lb·y⁺ − ub·y⁻) − Σ π_i v_i(x); a missing side adds nothing
    # (its multiplier is a sign violation instead).
    terms = st.lb0[:k] * pos - st.ub0[:k] * neg
    keep_terms = lc.keep * viol[:nkeep]
    value = float(viol[own]) if objective == LP_LEVEL else float(c @ x)
    D = float(terms.sum() - keep_terms.sum())
    S = abs(value) + float(np.abs(terms).sum() + np.abs(keep_terms).sum())
    # What a margin δ on the hard rows, the box and the keeps adds to the bound (see
    # CERT_GAP_DISTANCE): the gap is allowed to be what such a margin would close; and
    # x itself may sit δ from the level's optimum.
    W = float(np.abs(lc.hard) @ st.hard_norms + np.abs(lc.box).sum()
              + lc.keep @ st.norm_sums[:nkeep])  # fmt: skip
    W += float(st.norm_sums[own]) if objective == LP_LEVEL else float(np.linalg.norm(c))
    gap = value - D
    gap_tol = CERT_GAP_ABS + CERT_GAP_REL * S + CERT_GAP_DISTANCE * W
    if not gap <= gap_tol:
        msgs.append(
            f"level {lc.name!r}: duality gap {gap:.3g} > {gap_tol:.3g}: value {value:.9g} "
            f"is not proved minimal (proved bound {D:.9g})"
        )
    if objective == L2_STEP:  # report the QP's own terms: ½ xᵀQx and its proved bound
        half = 0.5 * value
        value, D = half, half - gap
    ok = not msgs
    return LevelCheck(lc.name, objective, value, D, gap, gap_tol, stat, worst, ok, tuple(msgs))


def _primal(st: _Stack, x: np.ndarray) -> tuple[float, float, list[str]]:
    """Scaled hard-row and box violations of x (see CERT_PRIMAL)."""
    msgs = []
    h = st.hard
    nrm = row_norms(h.A)
    safe = np.where(nrm > 0.0, nrm, 1.0)
    with np.errstate(invalid="ignore"):
        bound = np.fmax(np.where(np.isfinite(h.lb), np.abs(h.lb), 0.0),
                        np.where(np.isfinite(h.ub), np.abs(h.ub), 0.0))  # fmt: skip
    hv = row_violation(h, x) / safe / np.maximum(1.0, bound / safe)
    hard = float(hv.max(initial=0.0))
    if not hard <= CERT_PRIMAL:
        msgs.append(f"x violates hard[{int(hv.argmax())}] by {hard:.3g} (scaled) > {CERT_PRIMAL}")
    bv = np.maximum(st.lo - x, 0.0) / np.maximum(1.0, np.where(np.isfinite(st.lo), abs(st.lo), 0))
    bv = np.maximum(
        bv,
        np.maximum(x - st.hi, 0.0) / np.maximum(1.0, np.where(np.isfinite(st.hi), abs(st.hi), 0)),
    )
    box = float(bv.max(initial=0.0))
    if not box <= CERT_PRIMAL:
        msgs.append(
            f"x violates the box (bounds ∩ rate bounds) at x[{int(bv.argmax())}] by {box:.3g} "
            f"(scaled) > {CERT_PRIMAL}"
        )
    return hard, box, msgs


def _check_shapes(st: _Stack, cert: Certificate) -> None:
    errors = []
    where = "certificate"
    if cert.n != st.n:
        errors.append(f"{where}.n: {cert.n}, the problem has n = {st.n}")
    entries = _entries(st)
    if len(cert.levels) != len(entries):
        names = ", ".join(e[0] for e in entries) or "none"
        errors.append(f"{where}.levels: {len(cert.levels)} entries, the problem has "
                      f"{len(entries)} ({names})")  # fmt: skip
        raise CertificateError(errors)
    for k, ((name, obj, nblocks, nkeep), lc) in enumerate(zip(entries, cert.levels, strict=True)):
        w = f"{where}.levels[{k}]"
        if lc.name != name:
            errors.append(f"{w}.name: {lc.name!r}, the problem's level {k} is {name!r}")
        if lc.objective != obj:
            errors.append(f"{w}.objective: {lc.objective!r}, expected {obj!r}")
        if lc.hard.size != st.hard.m:
            errors.append(
                f"{w}.hard: {lc.hard.size} entries, the problem has {st.hard.m} hard rows"
            )
        if lc.box.size != st.n:
            errors.append(f"{w}.box: {lc.box.size} entries, n = {st.n}")
        if len(lc.rows) != nblocks:
            errors.append(f"{w}.rows: {len(lc.rows)} blocks, expected {nblocks}")
        else:
            for i, y in enumerate(lc.rows):
                if y.size != st.levels[i].m:
                    errors.append(f"{w}.rows[{i}]: {y.size} entries, level {st.names[i]!r} has "
                                  f"{st.levels[i].m} rows")  # fmt: skip
        if lc.keep.size != nkeep:
            errors.append(f"{w}.keep: {lc.keep.size} entries, expected {nkeep}")
        arrays = [lc.hard, lc.box, lc.keep, *lc.rows]
        if not all(np.all(np.isfinite(a)) for a in arrays):
            errors.append(f"{w}: a multiplier is not a finite number")
    if errors:
        raise CertificateError(errors)


def verify(
    problem: HierarchicalProblem,
    x: np.ndarray | Sequence[float],
    certificate: Certificate | Mapping[str, Any],
    *,
    rate_bounds: RateBounds | None = None,
    regularization: Regularization | str | None = None,
    l2_Q: np.ndarray | None = None,
) -> VerifyReport:
    """Check that ``certificate`` proves ``x`` lexicographically optimal for ``problem``.

    Everything is recomputed from the problem's numbers, ``x`` and the multipliers:
    primal feasibility of x (hard rows, box ∩ rate box; ``CERT_PRIMAL``), and per level the
    sign conditions (exact), stationarity (``CERT_STATIONARITY``) and the duality gap
    ``v_k(x) − D_k`` (``CERT_GAP_ABS + CERT_GAP_REL·S_k``); see the module docstring.

    Args:
        problem: the hierarchy, as solved.
        x: the answer.
        certificate: from :func:`certify` (or its JSON).
        rate_bounds: the rate bounds of the solve, if any.
        regularization: of the solve; None takes the certificate's (which fixes the levels).
        l2_Q: ``Q`` of the ℓ2 term (identity when None).

    Returns:
        A report; ``ok`` iff everything holds. Its messages name each level and check failed.

    Raises:
        CertificateError: the certificate does not fit the problem (shapes, names,
            regularisation) or x has the wrong length or is not finite.
    """
    cert = (
        certificate if isinstance(certificate, Certificate) else Certificate.from_json(certificate)
    )
    reg = cert.regularization if regularization is None else Regularization(regularization).value
    if reg != cert.regularization:
        raise CertificateError(
            [f"certificate.regularization: {cert.regularization!r}, the solve used {reg!r}"]
        )
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size != problem.n:
        raise CertificateError([f"x: {x.size} entries, n = {problem.n}"])
    if not np.all(np.isfinite(x)):
        raise CertificateError(["x: not all finite"])
    st = _stack(problem, rate_bounds, reg, l2_Q)
    _check_shapes(st, cert)
    hard, box, msgs = _primal(st, x)
    viol = np.array([row_violation(r, x).sum() for r in st.levels])
    checks = []
    for (_, obj, nblocks, _), lc in zip(_entries(st), cert.levels, strict=True):
        checks.append(_evaluate(st, x, viol, obj, nblocks, lc))
        msgs += checks[-1].messages
    if st.Q is not None:
        Qs = 0.5 * (st.Q + st.Q.T)
        ev = np.linalg.eigvalsh(Qs) if st.n else np.zeros(0)
        scale = max(1.0, float(np.abs(ev).max(initial=0.0)))
        if ev.size and ev.min() < -CERT_PSD * scale:
            msgs.append(f"level {REGULARIZATION_LEVEL!r}: Q is not positive semidefinite "
                        f"(λ_min = {ev.min():.3g}): the ℓ2 step is not certified")  # fmt: skip
    return VerifyReport(not msgs, hard, box, tuple(checks), tuple(msgs))


def verify_result(
    problem: HierarchicalProblem,
    result: SolveResult | Mapping[str, Any],
    *,
    certificate: Certificate | Mapping[str, Any] | None = None,
    rate_bounds: RateBounds | None = None,
    l2_Q: np.ndarray | None = None,
) -> VerifyReport:
    """``verify`` for a solve's answer: a ``SolveResult`` or its JSON (``result.to_json()``).

    The certificate is ``certificate``, else the result JSON's ``"certificate"``; the
    regularisation is the result's. A result that is not optimal has nothing to verify: the
    report fails saying so.

    Raises:
        CertificateError: no certificate, or fields that do not fit (named, e.g.
            ``result.certificate.levels[0].hard``).
    """
    if isinstance(result, SolveResult):
        status, x, reg = result.status.value, result.x, result.regularization
        if certificate is None:
            raise CertificateError(["certificate: none given (a SolveResult carries none)"])
    else:
        if not isinstance(result, Mapping):
            raise CertificateError([f"result: expected an object, got {_kind(result)}"])
        status, x, reg = result.get("status"), result.get("x"), result.get("regularization")
        if reg not in {r.value for r in Regularization}:
            raise CertificateError([f"result.regularization: expected none, l1 or l2, "
                                    f"got {reg!r}"])  # fmt: skip
        if status == "optimal" and certificate is None:
            if result.get("certificate") is None:
                raise CertificateError(["result.certificate: missing or null (solve with "
                                        "--certificate / certificate=true)"])  # fmt: skip
            certificate = Certificate.from_json(result["certificate"], where="result.certificate")
    if status != "optimal":
        msg = f"status {status!r}: no optimal x, nothing to verify"
        return VerifyReport(False, math.nan, math.nan, (), (msg,))
    if not isinstance(x, (list, tuple, np.ndarray)) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in x
    ):
        raise CertificateError(["result.x: expected a list of numbers"])
    assert certificate is not None
    return verify(problem, np.asarray(x, float), certificate, rate_bounds=rate_bounds,
                  regularization=reg, l2_Q=l2_Q)  # fmt: skip


# --- computing -----------------------------------------------------------------------------


def certify(
    problem: HierarchicalProblem,
    x: np.ndarray | Sequence[float],
    *,
    rate_bounds: RateBounds | None = None,
    regularization: Regularization | str = Regularization.NONE,
    l2_Q: np.ndarray | None = None,
) -> Certificate:
    """Multipliers proving each level of ``x`` optimal, computed with HiGHS post hoc.

    One elastic LP holds every level (rows unit-normalised for HiGHS, duals converted back to
    document units). For each level ``k`` that zero multipliers do not already prove (e.g.
    ``v_k(x) = 0``) it minimises ``v_k`` with the earlier levels kept at ``v_i(x)`` and reads the
    duals; the ℓ2 step minimises ``(Qx)·x`` with every level kept. The multipliers are then
    projected onto the sign conditions and ``z`` is set from stationarity. Independent of how
    x was found: for an x that is not optimal the certificate's gap says by how much a level
    could improve, and :func:`verify` fails it.

    Raises:
        CertifyError: a level LP did not solve (e.g. the hard set is empty).
        ValueError: x has the wrong length or is not finite, or a row has lb > ub.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size != problem.n or not np.all(np.isfinite(x)):
        raise ValueError(f"x must be {problem.n} finite numbers")
    reg = Regularization(regularization)
    st = _stack(problem, rate_bounds, reg, l2_Q)
    for rows in (st.hard, *st.levels):
        if np.any(rows.lb > rows.ub):
            raise ValueError("a row has lb > ub")
    viol = np.array([row_violation(r, x).sum() for r in st.levels])
    lp: _ElasticLP | None = None
    out = []
    for name, obj, nblocks, nkeep in _entries(st):
        c = st.Q @ x if obj == L2_STEP else np.zeros(st.n)  # type: ignore[operator]
        lc = _zero(st, name, obj, nblocks, nkeep)
        if not _zero_suffices(st, viol, obj, nblocks, c):
            lp = lp or _ElasticLP(st)
            own = nblocks - 1 if obj == LP_LEVEL else -1
            duals = lp.solve(own, c, viol[:nkeep])
            if duals is None:
                raise CertifyError(f"level {name!r}: its LP did not solve ({lp.status})")
            lc = _project(st, name, obj, nblocks, nkeep, c, *duals)
        check = _evaluate(st, x, viol, obj, nblocks, lc)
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
                           regularization=result.regularization, l2_Q=l2_Q).to_json()  # fmt: skip
        except (CertifyError, ValueError) as e:
            err = str(e)
    out["certificate"] = cert
    out["certificate_error"] = err
    return out


def _zero_suffices(st: _Stack, viol: np.ndarray, obj: str, nblocks: int, c: np.ndarray) -> bool:
    """Whether all-zero multipliers pass ``verify`` (what ``_evaluate`` computes for them)."""
    if obj == L2_STEP:
        return not np.any(c)
    v = float(viol[nblocks - 1])
    return v <= CERT_GAP_ABS + CERT_GAP_REL * v + CERT_GAP_DISTANCE * float(
        st.norm_sums[nblocks - 1]
    )


def _zero(st: _Stack, name: str, obj: str, nblocks: int, nkeep: int) -> LevelCertificate:
    rows = tuple(np.zeros(st.levels[i].m) for i in range(nblocks))
    return LevelCertificate(name, obj, np.zeros(st.hard.m), np.zeros(st.n), rows,
                            np.zeros(nkeep), 0.0, 0.0)  # fmt: skip


def _with_values(lc: LevelCertificate, value: float, bound: float) -> LevelCertificate:
    return LevelCertificate(lc.name, lc.objective, lc.hard, lc.box, lc.rows, lc.keep,
                            value, bound)  # fmt: skip


def _project(
    st: _Stack,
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


class _ElasticLP:
    """The all-levels elastic LP in HiGHS: columns ``[x | p, q per soft row]``, rows
    ``[hard | soft | one keep per level]``, every non-zero row unit-normalised."""

    def __init__(self, st: _Stack) -> None:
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
        self.h = _new_highs()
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


def _new_highs() -> highspy.Highs:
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


# --- JSON helpers --------------------------------------------------------------------------


def _floats(a: np.ndarray) -> list[float]:
    return [float(v) + 0.0 for v in a]  # + 0.0: no "-0.0" in the JSON


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _kind(v: object) -> str:
    return "null" if v is None else type(v).__name__


def _vector(v: object, where: str, errors: list[str]) -> np.ndarray | None:
    if not isinstance(v, list):
        errors.append(f"{where}: expected a list of numbers, got {_kind(v)}")
        return None
    for j, e in enumerate(v):
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not math.isfinite(e):
            errors.append(f"{where}[{j}]: not a finite number ({e!r})")
            return None
    return np.asarray(v, dtype=float).reshape(-1)


def _level_from_json(lv: object, where: str, errors: list[str]) -> LevelCertificate | None:
    if not isinstance(lv, Mapping):
        errors.append(f"{where}: expected an object, got {_kind(lv)}")
        return None
    before = len(errors)
    name = lv.get("name")
    if not isinstance(name, str):
        errors.append(f"{where}.name: expected a string, got {_kind(name)}")
    obj = lv.get("objective")
    if obj not in (LP_LEVEL, L2_STEP):
        errors.append(f"{where}.objective: expected 'l1' or 'l2', got {obj!r}")
    vecs = {key: _vector(lv.get(key), f"{where}.{key}", errors) for key in ("hard", "box", "keep")}
    raw_rows = lv.get("rows")
    rows: list[np.ndarray] = []
    if not isinstance(raw_rows, list):
        errors.append(f"{where}.rows: expected a list of lists, got {_kind(raw_rows)}")
    else:
        for i, r in enumerate(raw_rows):
            y = _vector(r, f"{where}.rows[{i}]", errors)
            if y is not None:
                rows.append(y)
    nums = {}
    for key in ("value", "lower_bound"):
        v = lv.get(key, math.nan)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            errors.append(f"{where}.{key}: expected a number, got {_kind(v)}")
        nums[key] = float(v) if isinstance(v, (int, float)) else math.nan
    if len(errors) > before:
        return None
    return LevelCertificate(str(name), str(obj), vecs["hard"], vecs["box"], tuple(rows),  # type: ignore[arg-type]
                            vecs["keep"], nums["value"], nums["lower_bound"])  # type: ignore[arg-type]  # fmt: skip
