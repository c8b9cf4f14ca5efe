"""A stack's bounds and common soft rows in one compiled call per control step.

Per task, a step paid a Python method, an attribute walk and a kernel dispatch (~1 µs each
inside the loop) for a few dozen floating-point operations. :class:`FusedFill` turns the task
types of the control loop (joint velocity, acceleration and position limits and progress
limits as bounds; world-axes frame velocity, path following, collision avoidance and progress
rate as rows) into small tables, built once per compiled stack; ``_row_kernels.stack_fill``
runs them through the per-task kernels themselves (the same operations in the same order, so
the same bits), reading the frames' origins and the joint Jacobians in Pinocchio's data in
place and making the frame Jacobians as ``getFrameJacobian`` does. Other task types (or frames
beyond the four slots) keep their own writers. The tables copy the tasks' parameters: a stack
edit compiles a new :class:`~taskstack.stack.build.CompiledStack`, hence new tables.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from taskstack.robot.robot import Robot
from taskstack.stack import collision, kernels
from taskstack.stack.angular_velocity import FrameAngularVelocityTask
from taskstack.stack.joint_acceleration_limit import JointAccelerationLimitTask
from taskstack.stack.joint_position_limit import JointPositionLimitTask
from taskstack.stack.joint_velocity_limit import JointVelocityLimitTask
from taskstack.stack.linear_velocity import FrameLinearVelocityTask
from taskstack.stack.path import PathFollowingTask
from taskstack.stack.progress_limit import ProgressLimitTask
from taskstack.stack.progress_rate import ProgressRateTask
from taskstack.stack.task import Task

FRAME_SLOTS = 4  # frames the kernel takes, one argument each (a tuple's typing is slow)
# the kernel's codes (as in _row_kernels, which imports numba: not imported here)
_SYMMETRIC, _POSITION, _PROGRESS = 0, 1, 2
_JACOBIAN, _PATH, _COLLISION, _RATE = 0, 1, 2, 3
_INT_COLUMNS, _FLOAT_COLUMNS = 9, 12


def bound_entries(task: Task, nv: int, ts: float) -> list[tuple[list[int], list[float]]] | None:
    """The task's bound entries as rows of the kernel's tables (ints, floats); None for a type
    the kernel does not know."""
    kind = type(task)
    if kind is JointVelocityLimitTask:
        return [([_SYMMETRIC, -1], [float(w), 1.0]) for w in task.limit]
    if kind is JointAccelerationLimitTask:
        return [([_SYMMETRIC, int(k)], [float(w), ts])
                for k, w in zip(task.iv, task.limit, strict=True)]  # fmt: skip
    if kind is JointPositionLimitTask:
        m, brake = task.iq.size, task.brake is not None
        k0, k1, k2 = task._brake_terms(ts) if brake else (np.zeros(2 * m),) * 3
        lim = task._limit2
        return [([_POSITION, int(task.iq[i]), int(brake)],
                 [lim[i], k0[i], k1[i], k2[i], lim[i + m], k0[i + m], k1[i + m], k2[i + m],
                  1.0 / ts]) for i in range(m)]  # fmt: skip
    if kind is ProgressLimitTask:
        return [([_PROGRESS, task.col - nv], [task.lower, task.upper])]
    return None


class FusedFill:
    """The kernel's tables for one compiled stack and the frames its soft tasks read.

    Build it with :meth:`build`. ``rest``: the soft tasks left to their own writers.
    """

    def __init__(self, robot: Robot, nv: int, ts: float,
                 bound_rows: list[tuple[list[int], list[float]]],
                 soft: Sequence[tuple[Task, int]]) -> None:  # fmt: skip
        self.robot, self.nv, self.ts = robot, nv, float(ts)
        self.bi = _table([r[0] for r in bound_rows], 3, np.intp)
        self.bf = _table([r[1] for r in bound_rows], 9, np.float64)
        frames: list[int] = []
        ints, floats, self.rest = [], [], []
        for task, r0 in soft:
            row = _soft_row(task, r0, frames)
            if row is None:
                self.rest.append(task)
            else:
                ints.append(row[0])
                floats.append(row[1])
        self.si = _table(ints, _INT_COLUMNS, np.intp)
        self.sf = _table(floats, _FLOAT_COLUMNS, np.float64)
        self.frames = tuple(frames)
        # the frames' origins and the joint Jacobians as views into the robot's data: nothing
        # to read per step; the frame Jacobians made by the kernel where it writes Pinocchio's
        # bits (checked on first use), else copied from Pinocchio
        positions = [robot.frame_position_view(f) for f in frames] or [_NO_P]
        self._positions = tuple(positions + [positions[0]] * (FRAME_SLOTS - len(positions)))
        self._joint_jacobians = robot.joint_jacobians_view()
        self._support = np.array([robot.frame_support(f) for f in frames], dtype=np.intp)
        self._support = self._support.reshape(len(frames), robot.nv)
        self._frame_jacobians = np.zeros((max(len(frames), 1), 6, robot.nv))
        self._own: bool | None = None  # found on first use (numba is imported then)
        self._buffers: tuple[np.ndarray, ...] = ()
        self._args: tuple | None = None

    @classmethod
    def build(cls, robot: Robot, nv: int, ts: float, bound_tasks: Sequence[Task],
              soft: Sequence[tuple[Task, int]]) -> FusedFill | None:  # fmt: skip
        """The tables, or None when a bound task is of a type the kernel does not know.

        Args:
            robot: the stack's robot.
            nv: joint columns of x (``layout.nv``).
            ts: the stack's control period [s] (every fill's).
            bound_tasks: the hard level's bound tasks, in the order of the bound buffer.
            soft: ``(task, first row)`` of every relaxable task in the soft buffer.
        """
        rows = []
        for task in bound_tasks:
            entries = bound_entries(task, nv, ts)
            if entries is None:
                return None
            rows.extend(entries)
        return cls(robot, nv, ts, rows, soft)

    @property
    def own_jacobians(self) -> bool:
        """Whether the kernel makes the frame Jacobians (it writes Pinocchio's bits, checked
        once at a random configuration), else :meth:`run` copies Pinocchio's."""
        if self._own is None:
            self._own = _kernel_writes_pinocchio_jacobians(self.robot, self.frames, self._support)
        return self._own

    def bind(self, cols: np.ndarray, b_lo: np.ndarray, b_hi: np.ndarray, lo: np.ndarray,
             hi: np.ndarray, A: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> None:  # fmt: skip
        """The buffers :meth:`run` writes: the bound entries' columns and ``(lo, hi)``, the
        box on x, the soft rows (all the stack's, kept)."""
        self._buffers = (cols, b_lo, b_hi, lo, hi, A, lb, ub)
        self._args = None

    def run(self, q: np.ndarray, qdot_prev: np.ndarray, s: np.ndarray, t: float) -> None:
        """Bounds, box and the known soft rows into the bound buffers at the robot's last
        update (``q`` [rad], ``qdot_prev`` [rad/s], ``s`` [–] in layout order, ``t`` [s])."""
        args = self._args
        if args is None:
            cols, b_lo, b_hi, lo, hi, A, lb, ub = self._buffers
            args = self._args = (
                self.ts, self.nv, self.bi, self.bf, cols, b_lo, b_hi, lo, hi, self.si, self.sf,
                A, lb, ub, self.own_jacobians, self._joint_jacobians, self._support,
                self._frame_jacobians, *self._positions)  # fmt: skip
        if not self._own:  # (known once the arguments are)
            Jf = self._frame_jacobians
            for k, fid in enumerate(self.frames):
                Jf[k] = self.robot.frame_jacobian(fid)
        kernels.stack_fill(q, qdot_prev, s, t, *args)


def _slot(fid: int, frames: list[int]) -> int | None:
    """The frame's slot (a new one while any is free)."""
    if fid not in frames:
        if len(frames) == FRAME_SLOTS:
            return None
        frames.append(fid)
    return frames.index(fid)


def _soft_row(task: Task, r0: int, frames: list[int]) -> tuple[list, list] | None:
    """The task's rows of the soft tables (rows from ``r0``), None for a type or a frame
    the kernel lacks."""
    kind, m = type(task), task.m
    if kind in (FrameAngularVelocityTask, FrameLinearVelocityTask):
        if task.reference != "world" or (k := _slot(task.fid, frames)) is None:
            return None
        return [_JACOBIAN, r0, m, k, 0, 0, *task._jrows], list(task.target)
    if kind is PathFollowingTask:
        if (k := _slot(task.fid, frames)) is None:
            return None
        return [_PATH, r0, m, k, 0, task.col], [*task.start, *task._direction, task.gain]
    if kind is collision.CollisionAvoidanceTask:
        if len(frames) + len({task.fa, task.fb} - set(frames)) > FRAME_SLOTS:
            return None  # both frames or neither: no slot taken in vain
        ka, kb = _slot(task.fa, frames), _slot(task.fb, frames)
        normal = [*task.zero_distance_normal]
        return ([_COLLISION, r0, m, ka, kb],
                [*normal, collision.ZERO_DISTANCE, task.d_min, task.gain])  # fmt: skip
    if kind is ProgressRateTask:
        period = -1.0 if task.period is None else float(task.period)
        return [_RATE, r0, m, 0, 0, task.col], [task.rate, period]
    return None


def _kernel_writes_pinocchio_jacobians(robot: Robot, frames: tuple[int, ...],
                                       support: np.ndarray) -> bool:  # fmt: skip
    """Whether the kernel's frame Jacobians are Pinocchio's to the bit, at a random
    configuration (in data of its own: the robot's stay as they are). Pinocchio's build may
    fuse the cross product's multiply-adds where the kernel does not."""
    if not frames:
        return True
    model = robot.model
    data = model.createData()
    q = robot.random_configuration(np.random.default_rng(0))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    ref = [pin.getFrameJacobian(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
           for f in frames]  # fmt: skip
    joints, ps = data.J.view(), [data.oMf[f].translation.copy() for f in frames]
    for a in (joints, *ps):  # the types the fill passes (compiled once)
        a.setflags(write=False)
    ps += [ps[0]] * (FRAME_SLOTS - len(ps))
    out = np.zeros((len(frames), 6, robot.nv))
    kernels.frame_jacobians(joints, support, *ps, out)
    return all(np.array_equal(a, b) for a, b in zip(out, ref, strict=True))


def _table(rows: list[list], width: int, dtype: type) -> np.ndarray:
    out = np.zeros((len(rows), width), dtype=dtype)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


_NO_P = np.zeros(3)  # the position slots of a stack without frames
_NO_P.setflags(write=False)
