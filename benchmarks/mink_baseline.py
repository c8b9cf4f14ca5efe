"""``mink.solve_ik`` on the dual iiwa14: the weighted-QP baseline a user would pick instead.

The scene mirrors the ``dual_arm_assembly`` preset with mink objects, on the same MJCF
(``tasks/robot/models/dual_iiwa.xml``, 15 joints) and from the preset's start pose:

* two tool ``FrameTask`` s (sites ``left_tool`` / ``right_tool``; position cost 1 [1/m],
  orientation cost 1 [1/rad]) whose targets move along the preset's paths ``A → B`` at its
  progress rates (0.25 and 0.5 1/s, then stay at ``B``), the tool pointing straight down;
* a ``PostureTask`` to the start pose (cost 1e-2 [1/rad]);
* limits ``ConfigurationLimit`` + ``VelocityLimit`` (50 °/s, every joint) and, with
  ``collision=True``, a ``CollisionAvoidanceLimit`` between two spheres of radius 0.15 m added
  at the tool tips in a copy of the model (``contype = conaffinity = 1``; the repository's
  geoms do not collide) — the preset's 0.3 m tool clearance.

Closed loop: each step sets the targets, calls ``mink.solve_ik(configuration, tasks, dt,
solver="daqp", limits=limits)`` and integrates its velocity over ``dt = 0.005`` s.

Timings of :func:`time_mink_solve_ik` (``time.perf_counter``, µs per step, warm-up steps
excluded): **call** = the whole ``mink.solve_ik`` call (``check_limits``, ``build_ik``: every
task's residual and every limit's rows, the dense QP; qpsolvers' DAQP interface; ``/dt``).
Then, on the same configuration, the same QP is rebuilt and solved once more to split it:
**build** = ``mink.build_ik``; **qp** = ``qpsolvers.solve_problem(problem, "daqp")``;
**daqp** = its ``solve_time`` (inside ``daqp.solve`` only). Integrating the configuration and
setting targets are outside every timing.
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
from taskstack.robot.models import VELOCITY_LIMIT, dual_iiwa_path

TS = 0.005  # [s] the preset's control period
CLEARANCE = 0.3  # [m] the preset's tool clearance d_min (two spheres of radius d_min / 2)
POSTURE_COST = 1e-2  # [1/rad]
FRAME_COST = 1.0  # [1/m] and [1/rad]
PRESET = "dual_arm_assembly"


def dual_iiwa_model(clearance: float | None = None) -> mujoco.MjModel:
    """The dual-iiwa MJCF; with ``clearance``, two colliding spheres at the tool tips.

    Args:
        clearance: distance [m] the tool tips must keep (sphere radius ``clearance / 2``,
            geoms ``left_clearance`` / ``right_clearance``, ``contype = conaffinity = 1``, group
            3). None: the file as it is (no geom collides).
    """
    spec = mujoco.MjSpec.from_file(str(dual_iiwa_path()))
    if clearance is not None:
        for side in ("left", "right"):
            site = spec.site(f"{side}_tool")
            spec.body(f"{side}_link7").add_geom(
                name=f"{side}_clearance",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[clearance / 2.0, 0.0, 0.0],
                pos=site.pos,
                contype=1,
                conaffinity=1,
                group=3,
                rgba=[0.2, 0.6, 1.0, 0.15],
            )
    return spec.compile()


def preset_start(model: mujoco.MjModel) -> np.ndarray:
    """The preset's start configuration in the model's ``qpos`` order (tool tips at ``A``)."""
    from taskstack.presets import load_preset

    q0 = load_preset(PRESET).initial_state.q
    q = np.zeros(model.nq)
    for j in range(model.njnt):
        q[model.jnt_qposadr[j]] = q0[model.joint(j).name]
    return q


def preset_paths() -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
    """``side → (A, B, rate)``: the preset's tool paths [m] and progress rates [1/s]."""
    from taskstack.presets import load_preset

    tasks = {t.name: t for lv in load_preset(PRESET).stack.levels for t in lv.tasks}
    out = {}
    for side in ("left", "right"):
        path = tasks[f"{side}_path"]
        rate = float(tasks[f"{side}_progress_rate"].rate)  # type: ignore[attr-defined]
        out[side] = (np.array(path.start), np.array(path.end), rate)  # type: ignore[attr-defined]
    return out


@dataclass
class Scene:
    """The mink objects of the dual-iiwa scene (see the module docstring)."""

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
        self.call: list[float] = []  # [µs] per timed step (module docstring)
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
        the per-step samples ``call_us``, ``build_us``, ``qp_us``, ``solver_us`` (see the
        module docstring for what each includes).
    """
    loop = MinkLoop(dt=dt, collision=collision, solver=solver, warmup=warmup, scene=scene)
    loop.run(warmup + steps)
    return loop.summary()


if __name__ == "__main__":
    for col in (False, True):
        r = time_mink_solve_ik(collision=col)
        print({k: v for k, v in r.items() if not isinstance(v, list) or k in ("tasks", "limits")})
