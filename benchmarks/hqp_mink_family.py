"""Random stacks of mink tasks on the dual iiwa for hqp, with the hard cases on purpose.

Every stack holds at least one of: a ``ComTask`` (Jacobian entries like −8e-19 beside O(1)
ones), an ``AxisAlignTask`` (3 rows of rank 2), one frame at two levels with two targets, a
pose split into a position level above an orientation level (one target); the other levels
are frame, posture, relative-frame or axis tasks with random costs and masks, limits are
mink's ``ConfigurationLimit`` and a ``VelocityLimit`` on some joints. The answer is
``StrictIK(..., method="hqp", regularization="none")`` (through
:mod:`taskstack.integrations.mink`); the problem it is judged on is built here from mink's
public calls only (``compute_jacobian``, ``compute_error``, ``cost``, ``gain``,
``compute_qp_inequalities``), and judged by :func:`taskstack.hlp.lexls_judge.judge` with the
reference's point as a candidate. Used by ``bench hqp-accuracy`` and
tests/integrations/test_mink_hqp.py.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cache
from typing import Any

import mink
import mujoco
import numpy as np
from taskstack import HierarchicalProblem, Level, Rows
from taskstack.hlp.lexls_judge import judge
from taskstack.hlp.lexls_reference import lexls_reference
from taskstack.hlp.settings import SolverSettings
from taskstack.hlp.solver import Solver
from taskstack.integrations.mink import StrictIK
from taskstack.robot.models import dual_iiwa_path

SITES = ("left_tool", "right_tool", "left_flange", "right_flange")
HARD_CASES = ("com", "axis", "same frame", "pose split")


@cache
def _model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(dual_iiwa_path()))


@dataclass(frozen=True)
class MinkCase:
    """One stack: the configuration, the levels of mink tasks, the limits, ``dt`` [s]."""

    configuration: Any
    levels: tuple[tuple[Any, ...], ...]
    limits: tuple[Any, ...]
    dt: float
    cases: tuple[str, ...]  # the hard cases it holds


def _cost(rng: np.random.Generator, k: int) -> np.ndarray:
    c = rng.uniform(0.1, 3.0, k) if rng.random() < 0.5 else np.ones(k)
    if rng.random() < 0.3:  # a cost mask
        c[rng.random(k) < 0.4] = 0.0
        if not c.any():
            c[rng.integers(k)] = 1.0
    return c


def _target(rng: np.random.Generator, cfg: Any, site: str) -> Any:
    pose = cfg.get_transform_frame_to_world(site, "site")
    return pose @ mink.SE3.exp(float(rng.uniform(0.005, 0.4)) * rng.standard_normal(6))


def _frame(rng: np.random.Generator, cfg: Any, site: str, pos: Any, ori: Any, target=None):
    t = mink.FrameTask(site, "site", position_cost=pos, orientation_cost=ori,
                       gain=float(rng.uniform(0.1, 1.0)))  # fmt: skip
    t.set_target(_target(rng, cfg, site) if target is None else target)
    return t


def _single(rng: np.random.Generator, cfg: Any, kind: str) -> list[list[Any]]:
    """The levels (one task each) of one menu entry: a hard case spans two levels."""
    gain = float(rng.uniform(0.1, 1.0))
    site = SITES[int(rng.integers(len(SITES)))]
    if kind == "com":
        t = mink.ComTask(cost=_cost(rng, 3), gain=gain)
        t.set_target(rng.uniform(-0.5, 0.5, 3) + np.array([0.0, 0.15, 0.5]))
        return [[t]]
    if kind == "axis":
        t = mink.AxisAlignTask(site, "site", axis=rng.standard_normal(3), gain=gain)
        t.set_target(rng.standard_normal(3))
        return [[t]]
    if kind == "same frame":  # one frame, two targets, two levels
        c1, c2 = _cost(rng, 6), _cost(rng, 6)
        return [[_frame(rng, cfg, site, c1[:3], c1[3:])], [_frame(rng, cfg, site, c2[:3], c2[3:])]]
    if kind == "pose split":  # one target: position above orientation
        target = _target(rng, cfg, site)
        return [[_frame(rng, cfg, site, np.ones(3), np.zeros(3), target)],
                [_frame(rng, cfg, site, np.zeros(3), np.ones(3), target)]]  # fmt: skip
    if kind == "frame":
        c = _cost(rng, 6)
        return [[_frame(rng, cfg, site, c[:3], c[3:])]]
    if kind == "posture":
        t = mink.PostureTask(_model(), cost=_cost(rng, _model().nv), gain=gain)
        lo, hi = _model().jnt_range[:, 0], _model().jnt_range[:, 1]
        t.set_target(rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo)))
        return [[t]]
    c = _cost(rng, 6)
    t = mink.RelativeFrameTask("left_tool", "site", "right_tool", "site",
                               position_cost=c[:3], orientation_cost=c[3:], gain=gain)  # fmt: skip
    t.set_target(mink.SE3.exp(0.3 * rng.standard_normal(6)))
    return [[t]]


def mink_case(seed: int) -> MinkCase:
    """A random configuration and 2–6 levels of mink tasks, one hard case at least."""
    rng = np.random.default_rng(seed)
    m = _model()
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    mid, half = 0.5 * (lo + hi), 0.4 * (hi - lo)
    cfg = mink.Configuration(m)
    cfg.update(rng.uniform(mid - half, mid + half))
    menu = (*HARD_CASES, "frame", "frame", "posture", "relative", "axis")
    kinds = [HARD_CASES[int(rng.integers(len(HARD_CASES)))]]
    kinds += [menu[int(i)] for i in rng.integers(0, len(menu), int(rng.integers(1, 4)))]
    kinds = [kinds[int(i)] for i in rng.permutation(len(kinds))]
    levels: list[list[Any]] = []
    for kind in kinds:
        levels += _single(rng, cfg, kind)
    if rng.random() < 0.5:
        levels.append([mink.PostureTask(m, cost=np.ones(m.nv), gain=0.5)])
        levels[-1][0].set_target(mid)
    limited = {m.joint(j).name: float(rng.uniform(0.3, 2.0)) for j in range(m.njnt)
               if rng.random() < 0.7}  # fmt: skip
    limits = (mink.ConfigurationLimit(m, gain=float(rng.uniform(0.5, 1.0))),
              mink.VelocityLimit(m, limited))  # fmt: skip
    dt = float(rng.choice([0.005, 0.01, 0.02]))
    cases = tuple(k for k in kinds if k in HARD_CASES)
    return MinkCase(cfg, tuple(tuple(lv) for lv in levels), limits, dt, cases)


def mink_problem(case: MinkCase) -> HierarchicalProblem:
    """The hierarchy over Δq from mink's own calls (nothing of the adapter): rows ``J Δq =
    −gain·e`` of non-zero cost per level, ``G Δq ≤ h`` of every active limit hard."""
    cfg, lv = case.configuration, []
    for k, tasks in enumerate(case.levels):
        A, b = [], []
        for t in tasks:
            keep = np.broadcast_to(np.asarray(t.cost), (t.k,)) != 0.0
            A.append(t.compute_jacobian(cfg)[keep])
            b.append(-t.gain * t.compute_error(cfg)[keep])
        lv.append(Level(f"L{k}", Rows(np.vstack(A), np.concatenate(b), np.concatenate(b))))
    cons = [lim.compute_qp_inequalities(cfg, case.dt) for lim in case.limits]
    cons = [c for c in cons if not c.inactive]
    G = np.vstack([c.G for c in cons])
    h = np.concatenate([c.h for c in cons])
    return HierarchicalProblem(
        n=cfg.model.nv, levels=tuple(lv), hard=Rows(G, np.full(h.size, -np.inf), h)
    )


@dataclass(frozen=True)
class MinkVerdict:
    """``verdict``: correct / wrong (an explicit dominating point) / failed (no answer)."""

    verdict: str
    verification: str | None
    seconds: float  # the adapter's solve


def judge_case(case: MinkCase, qp_backend: str) -> MinkVerdict:
    """Solve ``case`` by hqp on ``qp_backend`` through the mink adapter and judge it."""
    solver = Solver(settings=SolverSettings("hqp", "none", qp_backend=qp_backend))
    ik = StrictIK([list(lv) for lv in case.levels], limits=list(case.limits), solver=solver)
    t0 = time.perf_counter()
    sol = ik.solve(case.configuration, case.dt)
    seconds = time.perf_counter() - t0
    ver = sol.result.verification
    ver_s = ver.value if ver is not None else None
    if sol.dq is None:
        return MinkVerdict("failed", ver_s, seconds)
    problem = mink_problem(case)
    ref = lexls_reference(problem)
    verdict = judge(problem, sol.dq, [ref.x if ref.ok else None])
    return MinkVerdict(verdict, ver_s, seconds)
