"""``mink.solve_ik`` on the dual iiwa14: the weighted-QP baseline a user would pick instead.

The ``dual_arm_assembly`` preset written with mink objects (:func:`make_scene`: tool frame
tasks following the preset's paths, a posture task, the preset's limits) on the same MJCF and
from the same start pose, run closed loop at the preset's period. :func:`time_mink_solve_ik`
times each ``mink.solve_ik`` call and splits it into building the QP and solving it, so the
strict stack of ``bench mink`` and ``bench step`` is compared with what a mink user runs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from importlib.metadata import version
from typing import Any

import mink
import mujoco
import numpy as np
import qpsolvers
from taskstack.presets.dual_arm import dual_iiwa_model, preset_paths, preset_start
from taskstack.robot.models import VELOCITY_LIMIT

TS = 0.005  # [s] the preset's control period
CLEARANCE = 0.3  # [m] the preset's tool clearance d_min (two spheres of radius d_min / 2)
POSTURE_COST = 1e-2  # [1/rad]
FRAME_COST = 1.0  # [1/m] and [1/rad]


@dataclass
class Scene:
    """The mink objects of the dual-iiwa scene (:func:`make_scene`)."""

    model: mujoco.MjModel
    configuration: mink.Configuration
    q0: np.ndarray
    frames: dict[str, mink.FrameTask]  # pose tasks (position + orientation), for the baseline
    orientations: dict[str, mink.FrameTask]  # the same split: orientation-only ...
    positions: dict[str, mink.FrameTask]  # ... and position-only frame tasks
    posture: mink.PostureTask
    limits: list[mink.Limit]
    paths: dict[str, tuple[np.ndarray, np.ndarray, float]] = field(default_factory=preset_paths)
    down: dict[str, mink.SE3] = field(default_factory=dict)  # start pose rotations

    def targets(self, t: float) -> dict[str, np.ndarray]:
        """Target tool-tip positions at time ``t`` [s]: along the paths, then at ``B``."""
        return {side: a + min(1.0, rate * t) * (b - a) for side, (a, b, rate) in self.paths.items()}

    def set_targets(self, t: float) -> None:
        """Every frame task's target at time ``t``: the path point, the tool pointing down."""
        for side, p in self.targets(t).items():
            pose = mink.SE3.from_rotation_and_translation(self.down[side].rotation(), p)
            for task in (self.frames[side], self.orientations[side], self.positions[side]):
                task.set_target(pose)

    def reset(self) -> None:
        """Back to the start pose, targets at ``t = 0``."""
        self.configuration.update(self.q0)
        self.set_targets(0.0)

    @property
    def baseline_tasks(self) -> list[mink.Task]:
        """What a mink user writes: two tool frame tasks and a posture task."""
        return [self.frames["left"], self.frames["right"], self.posture]


def make_scene(*, collision: bool = False, velocity_limit: float = VELOCITY_LIMIT) -> Scene:
    """The dual-iiwa scene at the preset's start pose (targets at ``t = 0``).

    The ``dual_arm_assembly`` preset with mink objects, on the same MJCF
    (``tasks/robot/models/dual_iiwa.xml``, 15 joints): two tool ``FrameTask`` s (sites
    ``left_tool`` / ``right_tool``; position cost 1 [1/m], orientation cost 1 [1/rad]) whose
    targets move along the preset's paths ``A → B`` at its progress rates (then stay at ``B``),
    the tool pointing straight down; a ``PostureTask`` to the start pose (cost 1e-2 [1/rad]);
    ``ConfigurationLimit`` + ``VelocityLimit`` on every joint and, with ``collision``, a
    ``CollisionAvoidanceLimit`` between two spheres of radius 0.15 m at the tool tips (the
    preset's 0.3 m tool clearance; :func:`taskstack.presets.dual_arm.dual_iiwa_model`).

    Args:
        collision: add the tool-clearance spheres and a ``CollisionAvoidanceLimit`` on them.
        velocity_limit: [rad/s] of every joint (``VelocityLimit``).
    """
    model = dual_iiwa_model(CLEARANCE if collision else None)
    cfg = mink.Configuration(model)
    q0 = preset_start(model)
    cfg.update(q0)

    def frame(side: str, pos: float, ori: float) -> mink.FrameTask:
        return mink.FrameTask(f"{side}_tool", "site", position_cost=pos, orientation_cost=ori)

    sides = ("left", "right")
    posture = mink.PostureTask(model, cost=POSTURE_COST)
    posture.set_target(q0)
    joints = [model.joint(j).name for j in range(model.njnt)]
    limits: list[mink.Limit] = [
        mink.ConfigurationLimit(model),
        mink.VelocityLimit(model, dict.fromkeys(joints, velocity_limit)),
    ]
    if collision:
        limits.append(
            mink.CollisionAvoidanceLimit(
                model,
                [(["left_clearance"], ["right_clearance"])],
                minimum_distance_from_collisions=0.0,
                collision_detection_distance=0.05,
            )
        )
    scene = Scene(
        model=model,
        configuration=cfg,
        q0=q0,
        frames={s: frame(s, FRAME_COST, FRAME_COST) for s in sides},
        orientations={s: frame(s, 0.0, FRAME_COST) for s in sides},
        positions={s: frame(s, FRAME_COST, 0.0) for s in sides},
        posture=posture,
        limits=limits,
        down={s: cfg.get_transform_frame_to_world(f"{s}_tool", "site") for s in sides},
    )
    scene.set_targets(0.0)
    return scene


class MinkLoop:
    """The closed loop of :func:`time_mink_solve_ik`, a few steps at a time (``bench step``
    runs it between its configurations' turns, so that the machine's drift hits both alike).

    Args:
        dt: control period [s].
        collision: with the tool-clearance ``CollisionAvoidanceLimit``.
        solver: qpsolvers backend of ``mink.solve_ik``.
        warmup: untimed steps first (imports, caches).
        scene: a scene to use (reset first); default :func:`make_scene`.
    """

    def __init__(
        self,
        *,
        dt: float = TS,
        collision: bool = False,
        solver: str = "daqp",
        warmup: int = 20,
        scene: Scene | None = None,
    ) -> None:
        self.scene = scene if scene is not None else make_scene(collision=collision)
        self.scene.reset()
        self.dt, self.collision, self.solver, self.warmup = dt, collision, solver, warmup
        self.k = 0  # steps run
        self.call: list[float] = []  # [µs] per timed step (time_mink_solve_ik)
        self.build: list[float] = []
        self.qp: list[float] = []
        self.inside: list[float] = []
        self.failures = 0

    def run(self, steps: int) -> None:
        """``steps`` more closed-loop steps (the first ``warmup`` of all untimed)."""
        sc, dt, solver = self.scene, self.dt, self.solver
        cfg, tasks, limits = sc.configuration, sc.baseline_tasks, sc.limits
        for _ in range(steps):
            sc.set_targets(self.k * dt)
            t0 = time.perf_counter()
            try:
                v = mink.solve_ik(cfg, tasks, dt, solver=solver, limits=limits)
            except mink.NoSolutionFound:
                v = None
            t1 = time.perf_counter()
            problem = mink.build_ik(cfg, tasks, dt, limits=limits)
            t2 = time.perf_counter()
            sol = qpsolvers.solve_problem(problem, solver=solver)
            t3 = time.perf_counter()
            if self.k >= self.warmup:
                self.call.append((t1 - t0) * 1e6)
                self.build.append((t2 - t1) * 1e6)
                self.qp.append((t3 - t2) * 1e6)
                self.inside.append(float(getattr(sol, "solve_time", float("nan"))) * 1e6)
                self.failures += v is None
            if v is not None:
                cfg.integrate_inplace(v, dt)
            self.k += 1

    def summary(self) -> dict[str, Any]:
        """What :func:`time_mink_solve_ik` returns, over the timed steps so far."""
        sc = self.scene
        return {
            "tool": f"mink {version('mink')}",
            "solver": self.solver,
            "collision": self.collision,
            "steps": len(self.call),
            "dt": self.dt,
            "nv": int(sc.model.nv),
            "tasks": [type(t).__name__ for t in sc.baseline_tasks],
            "limits": [type(lim).__name__ for lim in sc.limits],
            "median_us": float(np.median(self.call)),
            "p99_us": float(np.percentile(self.call, 99)),
            "mean_us": float(np.mean(self.call)),
            "median_build_us": float(np.median(self.build)),
            "median_qp_us": float(np.median(self.qp)),
            "median_solver_us": float(np.median(self.inside)),
            "failures": self.failures,
            "call_us": self.call,
            "build_us": self.build,
            "qp_us": self.qp,
            "solver_us": self.inside,
        }


def time_mink_solve_ik(
    steps: int = 1000,
    *,
    dt: float = TS,
    collision: bool = False,
    solver: str = "daqp",
    warmup: int = 20,
    scene: Scene | None = None,
) -> dict[str, Any]:
    """Time ``mink.solve_ik`` per call on the dual-iiwa scene, closed loop.

    Each step sets the targets, calls ``mink.solve_ik(configuration, tasks, dt, solver,
    limits=limits)`` and integrates its velocity over ``dt``. Timings (``time.perf_counter``,
    µs per step, warm-up steps excluded): **call** = the whole ``mink.solve_ik`` call
    (``check_limits``, ``build_ik``: every task's residual and every limit's rows, the dense
    QP; qpsolvers' interface; ``/dt``). Then the same QP is rebuilt and solved once more on
    the same configuration to split it: **build** = ``mink.build_ik``; **qp** =
    ``qpsolvers.solve_problem(problem, solver)``; **solver** = its ``solve_time`` (inside
    ``daqp.solve`` only). Integrating and setting targets are outside every timing.

    Args:
        steps: timed control steps (after ``warmup`` untimed ones).
        dt: control period [s].
        collision: with the tool-clearance ``CollisionAvoidanceLimit``.
        solver: qpsolvers backend of ``mink.solve_ik``.
        warmup: untimed steps first (imports, caches).
        scene: a scene to use (reset first); default :func:`make_scene`.

    Returns:
        A dict: ``median_us``, ``p99_us``, ``mean_us`` (the whole call), ``median_build_us``,
        ``median_qp_us``, ``median_solver_us`` (inside DAQP), ``failures``, the settings and
        the per-step samples ``call_us``, ``build_us``, ``qp_us``, ``solver_us`` (what each
        includes: above).
    """
    loop = MinkLoop(dt=dt, collision=collision, solver=solver, warmup=warmup, scene=scene)
    loop.run(warmup + steps)
    return loop.summary()


if __name__ == "__main__":
    for col in (False, True):
        r = time_mink_solve_ik(collision=col)
        print({k: v for k, v in r.items() if not isinstance(v, list) or k in ("tasks", "limits")})
