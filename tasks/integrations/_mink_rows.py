"""The strict mink adapter's rows without mink's per-task Python: one compiled call per solve.

mink evaluates each task with a few numpy and MuJoCo calls (``compute_error``,
``compute_jacobian``, each limit's ``compute_qp_inequalities``); in a control loop that cost
more than the strict solve itself. :class:`FastRows` covers the exact types ``FrameTask``,
``PostureTask``, ``ConfigurationLimit``, ``VelocityLimit``, ``CollisionAvoidanceLimit`` (up to
mink's broadphase threshold of pairs) and ``Configuration.check_limits`` (hinge and slide
joints): per call it reads the targets, gains and cost masks, calls MuJoCo's Jacobian once per
frame and ``mj_geomDistance`` once per pair (the kinematics are the caller's
``Configuration.update``'s) and lets
:func:`taskstack.integrations._mink_kernels.mink_rows` write every covered row into the stack's
kept buffers, so the solver gets the same problem object each call. Any other task, limit or
constraint keeps mink's own path, written into its block of the same buffers. mink stays the
reference (``tests/integrations/test_mink_fast_rows.py``).
"""

from __future__ import annotations

import inspect
from typing import Any

import mink
import mujoco
import numpy as np
from mink import constants as mink_constants
from mink.exceptions import TargetNotSet
from taskstack import HierarchicalProblem
from taskstack.integrations._levels import LevelStack, _check_dt, _Frame, cost_vector

# MuJoCo's pose arrays in the kernel's order (frame kind 0, 1, 2)
_KINDS = ("site", "body", "geom")
_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
# the kernel's items
_FRAME, _FRAME_TASK, _POSTURE, _CONFIG, _VELOCITY, _CHECK, _COLLISION = range(7)


def _kept(plan: tuple[Any, ...], k: int) -> list[int]:
    """The rows a task's cost plan keeps (``_LevelStack._plan``: all, a slice, indices)."""
    keep = plan[2]
    if keep is None:
        return list(range(k))
    if isinstance(keep, slice):
        return list(range(keep.start, keep.stop))
    return [int(i) for i in keep]


class FastRows:
    """The kept row plan of one :class:`LevelStack` of mink objects on one ``MjData``.

    Args:
        stack: the strict stack (its tasks, limits, cost plans and kept frame).
        configuration: the mink configuration whose model and data the rows are read from.
    """

    def __init__(self, stack: LevelStack, configuration: Any) -> None:
        model, data = configuration.model, configuration.data
        self.stack, self.data = stack, data
        self._model = model
        one_dof = model.nq == model.nv and all(int(t) in _ONE_DOF for t in model.jnt_type)
        self._soft: list[tuple[str, Any]] = []  # per task: ("frame" | "posture" | "mink", task)
        frames: dict[tuple[str, int], int] = {}
        self._task_frame: list[int] = []  # frame index of each frame task
        for task in stack._tasks:
            kind = "mink"
            if type(task) is mink.FrameTask and task.frame_type in _KINDS:
                fid = _frame_id(model, task.frame_name, task.frame_type)
                if fid is not None:
                    kind = "frame"
                    f = frames.setdefault((task.frame_type, fid), len(frames))
                    self._task_frame.append(f)
            elif type(task) is mink.PostureTask and one_dof and task.k == model.nv:
                kind = "posture"
            self._soft.append((kind, task))
        self._hard: list[tuple[str, Any]] = []
        pairs: list[tuple[int, int, float]] = []  # (geom 1, geom 2, detection distance)
        for limit in stack.active_limits(configuration):
            kind = _limit_kind(limit, one_dof)
            if kind == "collision":
                dmax = float(limit.collision_detection_distance)
                pairs += [(int(g1), int(g2), dmax) for g1, g2 in limit.geom_id_pairs]
            self._hard.append((kind, limit))
        self.covered = any(k != "mink" for k, _ in self._soft + self._hard)
        # Configuration.check_limits, in the kernel: its limited joints (no ball joint here)
        self._checks = one_dof
        self._limited = [j for j in range(model.njnt) if model.jnt_limited[j]]
        self._check_tol = float(
            inspect.signature(mink.Configuration.check_limits).parameters["tol"].default
        )
        nv = model.nv
        self._frames = list(frames)
        nf = len(frames)
        self._jac = np.zeros((nf + len(pairs), 6, nv))  # frames, then collision pairs
        self._body = np.zeros((nf, 6, nv))  # the kernel's scratch
        self._vecs = np.zeros((8 + nf + len(pairs), 7))
        self._mats = np.zeros((14, 6, 6))
        self._jacs = [(mink_constants.FRAME_TO_JAC_FUNC[ft], self._jac[f, :3], self._jac[f, 3:],
                       fid) for (ft, fid), f in frames.items()]  # fmt: skip
        body = model.geom_bodyid
        self._pairs = []  # per pair: its geoms, bodies, distance, from/to, Jacobians
        for c, (g1, g2, dmax) in enumerate(pairs, start=nf):
            v, J = self._vecs[8 + c], self._jac[c]
            self._pairs.append((g1, g2, int(body[g1]), int(body[g2]), dmax, v[1:7], v[1:4],
                                v[4:7], J[:3], J[3:], v[0:1]))  # fmt: skip
        self._poses = tuple(getattr(data, mink_constants.FRAME_TO_POS_ATTR[k] if j == 0 else
                                    mink_constants.FRAME_TO_XMAT_ATTR[k])
                            for k in _KINDS for j in (0, 1))  # fmt: skip
        self._q = data.qpos  # a view: Configuration.update writes into it
        frame_tasks = [t for k, t in self._soft if k == "frame"]
        postures = [t for k, t in self._soft if k == "posture"]
        self._frame_tasks, self._postures = frame_tasks, postures
        self._targets = np.zeros((len(frame_tasks), 7))
        self._gains = np.zeros(len(frame_tasks) + len(postures))
        self._posture = np.zeros((len(postures), model.nq))
        self._covered = [t for k, t in self._soft if k != "mink"]
        self._plans: list[Any] = [None] * len(self._covered)  # the cost plans the layout holds
        self._layout_frame: _Frame | None = None  # the frame the kernel's layout is for
        self._plan = np.zeros((0, 5), dtype=np.int64)
        self._index = np.zeros(0, dtype=np.int64)
        self._consts = np.zeros(0)
        self._scaled: list[tuple[slice, np.ndarray]] = []
        self._blocks: list[int] = []  # the covered limits' hard blocks in that layout

    def fill(
        self, configuration: Any, dt: float, safety_break: bool | None = None
    ) -> HierarchicalProblem:
        """:meth:`LevelStack._fill`: the rows at ``configuration`` in the stack's kept frame.

        Args:
            configuration: the mink configuration (kinematics up to date).
            dt: [s] the limits' period.
            safety_break: run ``configuration.check_limits(safety_break=...)`` as mink does
                (the kernel checks, mink's check runs when a joint is out of range); None: no
                check.
        """
        _check_dt(dt)
        stack = self.stack
        stack._terms.clear()
        targets, gains, plans = self._targets, self._gains, stack._plans
        i = 0
        for i, task in enumerate(self._frame_tasks):
            pose = task.transform_target_to_world
            if pose is None:
                raise TargetNotSet(type(task).__name__)
            targets[i] = pose.wxyz_xyz
            gains[i] = task.gain
        n_ft = len(self._frame_tasks)
        for j, task in enumerate(self._postures):
            if task.target_q is None:
                raise TargetNotSet(type(task).__name__)
            self._posture[j] = task.target_q
            gains[n_ft + j] = task.gain
        dirty = False
        for j, task in enumerate(self._covered):  # a cost mask changed: a new layout
            c = task.cost
            plan = plans.get(id(task))
            if plan is None or plan[0] != c.tobytes() or plan[1]:
                plan = stack._plan(task, cost_vector(c, task.k), False)
            if plan is not self._plans[j]:
                self._plans[j], dirty = plan, True
        soft, sizes = self._soft_other(configuration)
        eq, hard, hard_sizes, blocks = self._hard_other(configuration, dt)
        sizes = (*sizes, *hard_sizes)
        frame = stack._frame
        if frame is None or frame.sizes != sizes:
            frame = stack._frame = _Frame(stack, sizes, len(eq), self._model.nv)
        if dirty or frame is not self._layout_frame or blocks != self._blocks:
            self._lay_out(frame, blocks)
        A, b, Ah, lb, ub = frame._A, frame._b, frame._Ah, frame._lb_h, frame._ub_h
        for t, J, r, keep, scale in soft:
            sl = frame._soft[t]
            A[sl] = J if keep is None else J[keep]
            b[sl] = r if keep is None else r[keep]
            if scale is not None:
                A[sl] *= scale[:, None]
                b[sl] *= scale
        for k, (G, h) in enumerate(eq):
            sl = frame._hard[k]
            Ah[sl], lb[sl], ub[sl] = G, h, h
        for k, G, h in hard:
            sl = frame._hard[k]
            Ah[sl], ub[sl] = G, h
        model, data = self._model, self.data
        for fn, jp, jr, fid in self._jacs:
            fn(model, data, jp, jr, fid)
        for g1, g2, b1, b2, dmax, fromto, p1, p2, J1, J2, dist in self._pairs:
            d = mujoco.mj_geomDistance(model, data, g1, g2, dmax, fromto)
            dist[0] = d
            if abs(d - dmax) >= 1e-12:  # within the detection distance (as mink)
                mujoco.mj_jac(model, data, J2, None, p2, b2)
                mujoco.mj_jac(model, data, J1, None, p1, b1)
        outside = self._kernel(self._q, self._poses, self._jac, self._plan, self._index,
                               self._consts, targets, gains, self._posture, dt, A, b, Ah, ub,
                               self._vecs, self._mats, self._body)  # fmt: skip
        for sl, scale in self._scaled:
            A[sl] *= scale[:, None]
            b[sl] *= scale
        if safety_break is not None and (outside or not self._checks):
            configuration.check_limits(safety_break=safety_break)
        return frame.problem

    def _soft_other(self, configuration: Any) -> tuple[list[Any], list[int]]:
        """The uncovered tasks' rows (mink's path) and every task's kept row count."""
        stack, out, sizes = self.stack, [], []
        j = 0
        for t, (kind, task) in enumerate(self._soft):
            if kind != "mink":
                m = self._plans[j][4]
                sizes.append(task.k if m is None else m)
                j += 1
                continue
            J, b, c, weighted = stack._task_term(task, configuration)
            plan = stack._plans.get(id(task))
            if plan is None or plan[1] != weighted or plan[0] != c.tobytes():
                plan = stack._plan(task, c, weighted)
            m = b.shape[0] if plan[4] is None else plan[4]
            out.append((t, J, b, plan[2], plan[3]))
            sizes.append(m)
        return out, sizes

    def _hard_other(
        self, configuration: Any, dt: float
    ) -> tuple[list[Any], list[Any], list[int], list[int]]:
        """The constraints' and uncovered limits' rows (mink's path), every hard block's row
        count (an inactive limit has no block) and the covered limits' block numbers."""
        stack = self.stack
        eq = [stack._constraint_rows(task, configuration) for task in stack.constraints]
        sizes = [G.shape[0] for G, _ in eq]
        hard, blocks = [], []
        for kind, limit in self._hard:
            if kind != "mink":
                blocks.append(len(sizes))
                sizes.append(_limit_rows(kind, limit))
                continue
            rows = stack._limit_rows(limit, configuration, dt)
            if rows is not None:
                hard.append((len(sizes), *rows))
                sizes.append(rows[0].shape[0])
        return eq, hard, sizes, blocks

    def _lay_out(self, frame: _Frame, blocks: list[int]) -> None:
        """The kernel's items for this frame's rows and the tasks' cost plans."""
        plan: list[list[int]] = [[_FRAME, f, _KINDS.index(ft), fid, 0]
                                 for f, (ft, fid) in enumerate(self._frames)]  # fmt: skip
        index: list[int] = []
        consts: list[float] = []
        self._scaled = []
        ft = j = 0
        for t, (kind, task) in enumerate(self._soft):
            if kind == "mink":
                continue
            cost_plan = self._plans[j]
            j += 1
            rows = _kept(cost_plan, task.k)
            sl = frame._soft[t]
            if kind == "frame":
                plan.append([_FRAME_TASK, self._task_frame[ft], sl.start, len(rows), len(index)])
                ft += 1
            else:
                plan.append([_POSTURE, 0, sl.start, len(rows), len(index)])
            index += rows
            if cost_plan[3] is not None:
                self._scaled.append((sl, cost_plan[3]))
        pair = len(self._frames)  # the collision pairs' rows of jac follow the frames'
        for (kind, limit), k in zip(((k, x) for k, x in self._hard if k != "mink"), blocks,
                                    strict=True):  # fmt: skip
            sl = frame._hard[k]
            if kind == "collision":
                plan.append([_COLLISION, len(consts), sl.start, limit.max_num_contacts,
                             len(index)])  # fmt: skip
                index += list(range(pair, pair + limit.max_num_contacts))
                pair += limit.max_num_contacts
                consts += [float(limit.collision_detection_distance),
                           float(limit.minimum_distance_from_collisions), float(limit.gain),
                           float(limit.bound_relaxation)]  # fmt: skip
                continue
            dofs = [int(i) for i in limit.indices]
            if kind == "config":
                plan.append([_CONFIG, len(consts), sl.start, len(dofs), len(index)])
                consts += [float(limit.gain), *limit.lower[dofs], *limit.upper[dofs]]
            else:
                plan.append([_VELOCITY, len(consts), sl.start, len(dofs), len(index)])
                consts += [float(v) for v in limit.limit]
            index += dofs
        if self._checks and self._limited:
            lim, model = self._limited, self._model
            plan.append([_CHECK, len(consts), 0, len(lim), len(index)])
            index += [int(a) for a in model.jnt_qposadr[lim]]
            consts += [self._check_tol, *model.jnt_range[lim, 0], *model.jnt_range[lim, 1]]
        self._plan = np.array(plan, dtype=np.int64).reshape(-1, 5)
        self._index = np.array(index, dtype=np.int64)
        self._consts = np.array(consts, dtype=float)
        self._layout_frame, self._blocks = frame, blocks
        from taskstack.integrations._mink_kernels import mink_rows

        self._kernel = mink_rows


def _limit_kind(limit: Any, one_dof: bool) -> str:
    """How a limit's rows are made: by the kernel (its kind) or by mink (``"mink"``)."""
    if type(limit) is mink.CollisionAvoidanceLimit:
        n = limit.max_num_contacts  # mink's broadphase (many pairs) gives the same rows
        small = not limit.broadphase or n < limit.broadphase_min_pairs
        return "collision" if n > 0 and small else "mink"
    if getattr(limit, "projection_matrix", None) is None:
        return "mink"
    if type(limit) is mink.ConfigurationLimit and one_dof:
        return "config"
    return "velocity" if type(limit) is mink.VelocityLimit else "mink"


def _limit_rows(kind: str, limit: Any) -> int:
    """Rows of a covered limit: a collision limit's pairs, a joint limit's 2 per dof."""
    if kind == "collision":
        return int(limit.max_num_contacts)
    return 2 * int(limit.projection_matrix.shape[0])


def _frame_id(model: mujoco.MjModel, name: str | int, frame_type: str) -> int | None:
    """The frame's MuJoCo id, or None when it does not resolve (mink's path then raises)."""
    if isinstance(name, str):
        fid = mujoco.mj_name2id(model, mink_constants.FRAME_TO_ENUM[frame_type], name)
        return None if fid < 0 else int(fid)
    count = getattr(model, mink_constants.FRAME_TO_COUNT_ATTR[frame_type])
    return int(name) if 0 <= int(name) < count else None
