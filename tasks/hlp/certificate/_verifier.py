"""The verifier: check a certificate from the problem's numbers, x and the multipliers alone.

It imports numpy only (no LP or QP solver), so checking many results starts fast.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from taskstack.hlp.certificate._form import StackForm, certified_steps, damping_of, stack_form
from taskstack.hlp.certificate._least_squares import check_least_squares
from taskstack.hlp.certificate._schema import (
    L2_STEP,
    LEAST_SQUARES,
    LEXICOGRAPHIC_L1,
    LP_LEVEL,
    LS_LEVEL,
    REGULARIZATION_LEVEL,
    Certificate,
    CertificateError,
    LevelCertificate,
    json_number,
    kind,
)
from taskstack.hlp.problem import HierarchicalProblem, row_norms, row_violation
from taskstack.hlp.result import SolveResult
from taskstack.hlp.settings import Method, RateBounds, Regularization
from taskstack.tolerances import (
    CERT_GAP_ABS,
    CERT_GAP_DISTANCE,
    CERT_GAP_REL,
    CERT_PRIMAL,
    CERT_PSD,
    CERT_SIGN,
    CERT_STATIONARITY,
)

_OBJECTIVE_LABELS = {LP_LEVEL: "ℓ1", L2_STEP: "½xᵀQx", LS_LEVEL: "½‖r‖²"}  # what `value` is


@dataclass(frozen=True)
class LevelCheck:
    """What ``verify`` found for one level (``value``/``lower_bound`` in the level's units)."""

    name: str
    objective: str
    value: float  # v_k(x), ½‖r_k(x)‖² (+ ½δxᵀQx damped) for least squares, ½ xᵀQx (ℓ2 step)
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
            "value": json_number(self.value),
            "lower_bound": json_number(self.lower_bound),
            "gap": json_number(self.gap),
            "gap_tol": json_number(self.gap_tol),
            "stationarity": json_number(self.stationarity),
            "sign_violation": json_number(self.sign_violation),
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
            "hard_violation": json_number(self.hard_violation),
            "box_violation": json_number(self.box_violation),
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
            what = _OBJECTIVE_LABELS.get(lc.objective, lc.objective)
            lines.append(
                f"  {mark} {lc.name:<16} {what:<6} value {lc.value:<13.6g} "
                f"bound {lc.lower_bound:<13.6g} "
                f"gap {lc.gap:9.2e} ≤ {lc.gap_tol:.1e}  stationarity {lc.stationarity:.1e}  "
                f"signs {'ok' if lc.sign_violation <= CERT_SIGN else f'{lc.sign_violation:.1e}'}"
            )
        lines += [f"  {m}" for m in self.messages]
        return "\n".join(lines)


def check_level(
    st: StackForm,
    x: np.ndarray,
    viol: np.ndarray,
    objective: str,
    nblocks: int,
    lc: LevelCertificate,
) -> LevelCheck:
    """Check one level's multipliers at x (``viol``: every LP level's v_i(x))."""
    if st.hierarchy == LEAST_SQUARES:
        value, D, gap, gap_tol, stat, worst, _, msgs = check_least_squares(
            st, x, objective, nblocks, lc
        )
        return LevelCheck(lc.name, objective, value, D, gap, gap_tol, stat, worst, not msgs,
                          tuple(msgs))  # fmt: skip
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


def primal_violations(st: StackForm, x: np.ndarray) -> tuple[float, float, list[str]]:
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


def check_shapes(st: StackForm, cert: Certificate) -> None:
    errors = []
    where = "certificate"
    if cert.n != st.n:
        errors.append(f"{where}.n: {cert.n}, the problem has n = {st.n}")
    entries = certified_steps(st)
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
    hierarchy: str | None = None,
) -> VerifyReport:
    """Check that ``certificate`` proves ``x`` lexicographically optimal for ``problem``.

    Everything is recomputed from the problem's numbers, ``x`` and the multipliers:
    primal feasibility of x (hard rows, box ∩ rate box; ``CERT_PRIMAL``), and per level the
    sign conditions (exact), stationarity (``CERT_STATIONARITY``) and the duality gap
    ``v_k(x) − D_k`` (``CERT_GAP_ABS + CERT_GAP_REL·S_k``); see :class:`Certificate`.

    What a pass proves, up to the stationarity residual: every x that satisfies the hard rows
    and the box with a margin δ (a distance, δ = ``CERT_GAP_DISTANCE``) and has
    ``v_i(x) ≤ v_i(x*) − δ N_i`` for ``i < k`` (``N_i = Σ_j ‖a_ij‖``) has
    ``v_k(x) ≥ v_k(x*) − (CERT_GAP_ABS + CERT_GAP_REL·S_k + δ N_k)``: the margin adds
    ``δ·(Σ|y_0,r|‖a_0,r‖ + Σ|z_i| + Σ π_i N_i)`` to the bound, which the gap tolerance spends.

    Args:
        problem: the hierarchy, as solved.
        x: the answer.
        certificate: from :func:`certify` (or its JSON).
        rate_bounds: the rate bounds of the solve, if any.
        regularization: of the solve; None takes the certificate's (which fixes the levels).
        l2_Q: ``Q`` of the ℓ2 term (identity when None).
        hierarchy: ``"l1"`` (the LP methods) or ``"least_squares"`` (hqp; its damping δ is
            ``HQP_DAMPING`` with regularisation); None takes the certificate's.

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
    kind = cert.hierarchy if hierarchy is None else hierarchy
    if kind != cert.hierarchy:
        raise CertificateError(
            [f"certificate.hierarchy: {cert.hierarchy!r}, the solve's is {kind!r}"]
        )
    if cert.damping != (delta := damping_of(kind, reg)):
        raise CertificateError([f"certificate.damping: {cert.damping!r}, the {kind} solve with "
                                f"regularization {reg} damps by {delta!r}"])  # fmt: skip
    x = np.asarray(x, dtype=float).reshape(-1)
    if x.size != problem.n:
        raise CertificateError([f"x: {x.size} entries, n = {problem.n}"])
    if not np.all(np.isfinite(x)):
        raise CertificateError(["x: not all finite"])
    st = stack_form(problem, rate_bounds, reg, l2_Q, kind)
    check_shapes(st, cert)
    hard, box, msgs = primal_violations(st, x)
    viol = np.array([row_violation(r, x).sum() for r in st.levels])
    checks = []
    for (_, obj, nblocks, _), lc in zip(certified_steps(st), cert.levels, strict=True):
        checks.append(check_level(st, x, viol, obj, nblocks, lc))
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
        method = result.method
        if certificate is None:
            raise CertificateError(["certificate: none given (a SolveResult carries none)"])
    else:
        if not isinstance(result, Mapping):
            raise CertificateError([f"result: expected an object, got {kind(result)}"])
        status, x, reg = result.get("status"), result.get("x"), result.get("regularization")
        method = result.get("method")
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
                  regularization=reg, l2_Q=l2_Q, hierarchy=hierarchy_of(method))  # fmt: skip


def hierarchy_of(method: object) -> str:
    """What a method's answer claims: lexicographic least squares (hqp) or ℓ1 (the others)."""
    return LEAST_SQUARES if method == Method.HQP.value else LEXICOGRAPHIC_L1
