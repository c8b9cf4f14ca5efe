"""Certificates of lexicographic optimality as data: the types and their JSON form.

A :class:`Certificate` holds, per level, the multipliers of that level's elastic LP (or, for
lexicographic least squares, of its QP); this module parses and writes them (``FORMAT``) and
names each bad field. It imports numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from taskstack.hlp.settings import Regularization

FORMAT = "taskstack-lexicographic-dual/1"
REGULARIZATION_LEVEL = "regularization"  # the name SolveResult gives the appended level
LP_LEVEL = "l1"  # objective of an LP level: its ℓ1 violation
L2_STEP = "l2"  # objective of the ℓ2 step: ½ xᵀQx (certified through c = Qx*)
LS_LEVEL = "ls"  # objective of a least-squares level: ½‖r_k(x)‖² (+ ½δ xᵀQx when damped)
LEXICOGRAPHIC_L1 = "l1"  # hierarchy of the LP methods: each level's ℓ1 violation in turn
LEAST_SQUARES = "least_squares"  # hierarchy of hqp: each level's ½‖r_k‖² in turn
HIERARCHIES = (LEXICOGRAPHIC_L1, LEAST_SQUARES)
OBJECTIVES = (LP_LEVEL, L2_STEP, LS_LEVEL)


class CertificateError(ValueError):
    """A certificate or result that cannot be checked; each entry is ``field: reason``."""

    def __init__(self, errors: list[str]) -> None:
        super().__init__("; ".join(errors))
        self.errors = errors


class CertifyError(RuntimeError):
    """``certify`` could not compute a level's multipliers (its LP did not solve)."""


@dataclass(frozen=True, eq=False)
class LevelCertificate:
    """Multipliers proving one level optimal (see :class:`Certificate` for the LP).

    Attributes:
        name: the level's name (``"regularization"`` for the appended level).
        objective: ``"l1"`` (an LP level), ``"l2"`` (the ℓ2 step) or ``"ls"`` (a
            least-squares level).
        hard: ``y_0``, one per hard row.
        box: ``z``, one per variable (the box intersected with the rate box).
        rows: ``y_i`` for the levels ``i ≤ k`` (ℓ2 step: every level), one per row; a
            least-squares level's ``y_i`` (``i < k``) act on the kept rows of level ``i``.
        keep: ``π_i ≥ 0`` for ``i < k`` (ℓ2 step: every LP level); empty for least squares,
            whose kept levels are rows.
        value: what certify saw at ``x``: ``v_k(x)``, ``½ xᵀQx`` or ``½‖r_k(x)‖²``
            (informational; verify recomputes it).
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
            "hard": json_floats(self.hard),
            "box": json_floats(self.box),
            "rows": [json_floats(r) for r in self.rows],
            "keep": json_floats(self.keep),
        }


@dataclass(frozen=True, eq=False)
class Certificate:
    """One :class:`LevelCertificate` per LP level, then one for the ℓ2 step if any.

    An answer ``x*`` of a hierarchy is lexicographically optimal iff, for every LP level ``k``
    (the relaxable levels, then ``x = 0`` with ℓ1 regularisation),

        v_k(x*) = min { v_k(x) : x ∈ H, v_i(x) ≤ v_i(x*) for i < k },

    ``H`` the hard set: hard rows ``lb_0 ≤ A_0 x ≤ ub_0`` and the box ``l ≤ x ≤ u`` (the
    problem's box intersected with the rate box). A certificate holds, per level, multipliers
    of the elastic form of that LP (document units, slack cost 1 per unit of violation):

        min  Σ_j t_kj
        s.t. lb_0 ≤ A_0 x ≤ ub_0,   l ≤ x ≤ u,
             a_ij·x + t_ij ≥ lb_ij,  a_ij·x − t_ij ≤ ub_ij,  t_ij ≥ 0    (i ≤ k, each row j)
             Σ_j t_ij ≤ v_i(x*)                                          (i < k, the keeps)

    Multipliers are signed, one per row or variable: ``y > 0`` acts on a lower side, ``y < 0``
    on an upper side (``y_0`` hard rows, ``y_i`` rows of level ``i``, ``z`` the box),
    ``π_i ≥ 0`` the keeps. They are *dual feasible* when

    * signs: ``y > 0`` only where that row's (or box's) lower side is finite, ``y < 0`` only
      where the upper side is; ``|y_kj| ≤ 1`` (the level's own rows), ``|y_ij| ≤ π_i`` (kept
      levels);
    * stationarity in x: ``A_0ᵀ y_0 + Σ_{i≤k} A_iᵀ y_i + z = c`` (``c = 0`` for an LP level).

    Then for every feasible x (weak duality; ``y⁺ = max(y, 0)``, ``y⁻ = max(−y, 0)``)

        v_k(x) ≥ D_k = Σ_rows (lb·y⁺ − ub·y⁻) + Σ_box (l·z⁺ − u·z⁻) − Σ_{i<k} π_i v_i(x*),

    so ``v_k(x*) − D_k ≤ tol`` proves the level optimal to within ``tol``. All-zero rows,
    equalities (``lb = ub``: y of either sign) and one-sided rows need no special case.

    ℓ2 regularisation ``½ xᵀQx`` (Q ⪰ 0) is certified the same way with every LP level kept:
    convexity gives ``½ xᵀQx ≥ ½ x*ᵀQx* + c·(x − x*)`` with ``c = Qx*``, so a dual of
    ``min c·x`` over the kept set with bound ``D`` proves ``½ xᵀQx ≥ ½ x*ᵀQx* − (c·x* − D)``:
    this is the Wolfe dual of the QP over the lexicographic optimum set at the dual point
    ``x*``, whose value ``−½ x*ᵀQx* + D`` is ≤ ½ xᵀQx for *every* x of that set (a bound, not
    only a first-order check).

    **Least squares** (``hierarchy = "least_squares"``, hqp): level k is the QP

        P_k:  min ½‖v‖² (+ ½δ xᵀQx on the damped level)   over (x, v)
              s.t. lb_k ≤ A_k x − v ≤ ub_k,   x ∈ F_k,
        F_k = {hard rows, box, lb_i + v_i* ≤ A_i x ≤ ub_i + v_i* for i < k},

    ``v_i* = A_i x* − clip(A_i x*, lb_i, ub_i)`` the residuals of the answer (unique by strict
    convexity in v, so F_k is exactly level i's optimal set). For x ∈ F_k the best v is the
    residual r_k(x), so P_k's value at x is ``½‖r_k(x)‖²``. With the same signed multipliers
    (y over every row of F_k and level k's own rows, z the box) and ``c = δQx*`` (0 when not
    damped), the Lagrangian ``½‖v‖² + ½δxᵀQx − Σ y·(row) + Σ (lb·y⁺ − ub·y⁻)`` is a lower
    bound on the objective over the feasible set; minimising it over v gives ``v = −y_k`` (so
    ``y_k = −r_k(x*)`` at the optimum) and over x (convexity of ½δxᵀQx at x*) requires

        A_0ᵀ y_0 + Σ_{i≤k} A_iᵀ y_i + z = c,

    leaving the dual bound, valid for *every* x ∈ F_k,

        ½‖r_k(x)‖² (+ ½δxᵀQx) ≥ D_k = Σ (lb·y⁺ − ub·y⁻) − ½‖y_k‖² − ½ x*·c,

    the sums over hard rows, box, kept rows (bounds shifted by v_i*) and level k's rows. No
    cap on |y| (a quadratic objective has none) and no π (kept levels are rows). hqp's
    Tikhonov damping (regularisation l1 or l2) sits on its last level with a non-zero row:
    ``damping = δ``; with no such level the ℓ2 step ``min ½xᵀQx`` over F is certified instead.
    """

    n: int
    regularization: str
    levels: tuple[LevelCertificate, ...]
    hierarchy: str = LEXICOGRAPHIC_L1
    damping: float = 0.0  # δ of a least-squares certificate's damped level

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "n": self.n,
            "regularization": self.regularization,
            "hierarchy": self.hierarchy,
            "damping": float(self.damping),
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
            raise CertificateError([f"{where}: expected an object, got {kind(data)}"])
        if data.get("format") != FORMAT:
            errors.append(f"{where}.format: expected {FORMAT!r}, got {data.get('format')!r}")
        n = data.get("n")
        if not isinstance(n, int) or isinstance(n, bool) or n < 0:
            errors.append(f"{where}.n: expected an integer ≥ 0, got {n!r}")
        reg = data.get("regularization")
        if reg not in {r.value for r in Regularization}:
            errors.append(f"{where}.regularization: expected none, l1 or l2, got {reg!r}")
        hierarchy = data.get("hierarchy", LEXICOGRAPHIC_L1)  # absent: an LP certificate
        if hierarchy not in HIERARCHIES:
            errors.append(f"{where}.hierarchy: expected one of {HIERARCHIES}, got {hierarchy!r}")
        damping = data.get("damping", 0.0)
        if (isinstance(damping, bool) or not isinstance(damping, (int, float))
                or not math.isfinite(damping) or damping < 0.0):  # fmt: skip
            errors.append(f"{where}.damping: expected a number ≥ 0, got {damping!r}")
        raw = data.get("levels")
        if not isinstance(raw, list):
            errors.append(f"{where}.levels: expected a list, got {kind(raw)}")
            raw = []
        levels = []
        for k, lv in enumerate(raw):
            parsed = level_from_json(lv, f"{where}.levels[{k}]", errors)
            if parsed is not None:
                levels.append(parsed)
        if errors:
            raise CertificateError(errors)
        return Certificate(int(n), str(reg), tuple(levels), str(hierarchy),  # type: ignore[arg-type]
                           float(damping))  # type: ignore[arg-type]  # fmt: skip


def json_floats(a: np.ndarray) -> list[float]:
    return [float(v) + 0.0 for v in a]  # + 0.0: no "-0.0" in the JSON


def json_number(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def kind(v: object) -> str:
    return "null" if v is None else type(v).__name__


def parse_vector(v: object, where: str, errors: list[str]) -> np.ndarray | None:
    if not isinstance(v, list):
        errors.append(f"{where}: expected a list of numbers, got {kind(v)}")
        return None
    for j, e in enumerate(v):
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not math.isfinite(e):
            errors.append(f"{where}[{j}]: not a finite number ({e!r})")
            return None
    return np.asarray(v, dtype=float).reshape(-1)


def level_from_json(lv: object, where: str, errors: list[str]) -> LevelCertificate | None:
    if not isinstance(lv, Mapping):
        errors.append(f"{where}: expected an object, got {kind(lv)}")
        return None
    before = len(errors)
    name = lv.get("name")
    if not isinstance(name, str):
        errors.append(f"{where}.name: expected a string, got {kind(name)}")
    obj = lv.get("objective")
    if obj not in OBJECTIVES:
        errors.append(f"{where}.objective: expected one of {OBJECTIVES}, got {obj!r}")
    vecs = {k: parse_vector(lv.get(k), f"{where}.{k}", errors) for k in ("hard", "box", "keep")}
    raw_rows = lv.get("rows")
    rows: list[np.ndarray] = []
    if not isinstance(raw_rows, list):
        errors.append(f"{where}.rows: expected a list of lists, got {kind(raw_rows)}")
    else:
        for i, r in enumerate(raw_rows):
            y = parse_vector(r, f"{where}.rows[{i}]", errors)
            if y is not None:
                rows.append(y)
    nums = {}
    for key in ("value", "lower_bound"):
        v = lv.get(key, math.nan)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            errors.append(f"{where}.{key}: expected a number, got {kind(v)}")
        nums[key] = float(v) if isinstance(v, (int, float)) else math.nan
    if len(errors) > before:
        return None
    return LevelCertificate(str(name), str(obj), vecs["hard"], vecs["box"], tuple(rows),  # type: ignore[arg-type]
                            vecs["keep"], nums["value"], nums["lower_bound"])  # type: ignore[arg-type]  # fmt: skip
