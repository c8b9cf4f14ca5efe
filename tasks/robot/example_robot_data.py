"""The example-robot-data arms: where the wheel installs them, and their scenes at first use.

UR5 and Franka Panda scenes are converted from example-robot-data's URDFs
(:mod:`taskstack.robot.urdf_to_mjcf`; the wheel is a dependency, nothing is downloaded). Their
meshes are referenced by absolute path, which differs per installation, so the scenes are not
kept in ``models/``: :func:`generated_model_path` writes each one at first use into a cache
directory (:func:`cache_dir`), in a sub-directory named after a hash of its text. Files are never
rewritten, so concurrent processes and checkouts sharing the cache cannot see each other's
version. Sites: ``flange`` (UR5 ``tool0``; Panda ``panda_link8``, 0.107 past joint 7) and
``tool`` (UR5 ``tool0``, no tool mounted; Panda ``panda_hand_tcp``, 0.1034 past the flange
along its z, rotated −π/4 about z, between the finger tips, fingers welded open at 0.04 m).
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

from taskstack.robot.urdf_to_mjcf import UrdfArm, urdf_to_mjcf

# Robots of Robot.from_example_robot_data (kinematics only): name → URDF path inside
# <share>/example-robot-data/robots/.
EXAMPLE_ROBOTS = {
    "panda": "panda_description/urdf/panda.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
}

# Arms with a MuJoCo scene (converted at first use).
EXAMPLE_ARMS: dict[str, UrdfArm] = {
    "ur5": UrdfArm(
        urdf=EXAMPLE_ROBOTS["ur5"],
        title="Universal Robots UR5 (example-robot-data ur5_robot.urdf). Units: m, rad, kg, s.",
        root="base_link",
        flange="tool0",
        tool="tool0",
        kv=(400.0, 400.0, 300.0, 100.0, 100.0, 50.0),
        dark=("wrist_1_link", "wrist_2_link", "wrist_3_link"),
    ),
    "panda": UrdfArm(
        urdf=EXAMPLE_ROBOTS["panda"],
        title="Franka Emika Panda, fingers welded open (example-robot-data panda.urdf). "
        "Units: m, rad, kg, s.",
        root="panda_link0",
        flange="panda_link8",
        tool="panda_hand_tcp",
        kv=(300.0, 300.0, 200.0, 200.0, 50.0, 50.0, 30.0),
        frozen=(("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04)),
        dark=("panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_link7"),
    ),
}


def example_robot_data_dir() -> Path:
    """``<prefix>/share/example-robot-data/robots`` of the installed example-robot-data wheel.

    Raises:
        FileNotFoundError: example-robot-data is not installed.
    """
    candidates = [Path(p) for p in sys.path if p] + [Path(sys.prefix) / "lib"]
    for base in candidates:
        d = base / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if d.is_dir():
            return d
    raise FileNotFoundError("example-robot-data is not installed (no cmeel.prefix/share found)")


def example_arm_xml(name: str, robots_dir: Path | None = None) -> str:
    """MJCF text of an example-robot-data arm (:data:`EXAMPLE_ARMS`), meshes by absolute path.

    Args:
        name: ``"ur5"`` or ``"panda"``.
        robots_dir: ``<share>/example-robot-data/robots`` (default: the installed wheel's).
    """
    arm = EXAMPLE_ARMS[name]
    robots = example_robot_data_dir() if robots_dir is None else Path(robots_dir)
    generator = f"taskstack.robot.example_robot_data.example_arm_xml({name!r})"
    # package:// paths are relative to <prefix>/share.
    return urdf_to_mjcf(name, arm, robots / arm.urdf, robots.parent.parent, generator)


def ur5_xml() -> str:
    """MJCF text of the UR5 scene."""
    return example_arm_xml("ur5")


def panda_xml() -> str:
    """MJCF text of the Panda scene."""
    return example_arm_xml("panda")


# Scenes generated at first use (not kept in ``models/``).
GENERATED_MODELS: dict[str, Callable[[], str]] = {"ur5": ur5_xml, "panda": panda_xml}


def cache_dir() -> Path:
    """Where the example-robot-data scenes are written at first use.

    ``$TASKSTACK_CACHE_DIR/models`` if set, else ``$XDG_CACHE_HOME/taskstack/models`` (default
    ``~/.cache/taskstack/models``). When that is not writable, :func:`generated_model_path`
    falls back to ``<tempdir>/taskstack/models``.
    """
    env = os.environ.get("TASKSTACK_CACHE_DIR")
    if env:
        return Path(env) / "models"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "taskstack" / "models"


def generated_model_path(name: str, directory: Path | None = None) -> Path:
    """Write the scene ``name`` of :data:`GENERATED_MODELS` (if not there yet) and return its path.

    The file is ``<directory>/<name>-<hash of its text>/<name>.xml`` (default directory:
    :func:`cache_dir`, falling back to the temporary directory when that is not writable). It
    is written once, atomically (temporary file + rename), and never changed afterwards.

    Raises:
        KeyError: ``name`` is not a generated scene.
        OSError: no directory could be written.
    """
    if name not in GENERATED_MODELS:
        raise KeyError(f"{name!r} is not a generated scene: {sorted(GENERATED_MODELS)}")
    text = GENERATED_MODELS[name]()
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    bases = [Path(directory)] if directory is not None else [
        cache_dir(), Path(tempfile.gettempdir()) / "taskstack" / "models"]  # fmt: skip
    error: OSError | None = None
    for base in bases:
        path = base / f"{name}-{digest}" / f"{name}.xml"
        try:
            if path.is_file() and path.read_text() == text:
                return path
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{name}.", suffix=".tmp")
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.replace(tmp, path)
            return path
        except OSError as err:
            error = err
    raise OSError(f"cannot write the {name!r} scene to {[str(b) for b in bases]}: {error}")


_GENERATED_CACHE: dict[str, Path] = {}
_GENERATED_LOCK = threading.Lock()


def cached_model_path(name: str) -> Path:
    """:func:`generated_model_path` once per process (again if the file has gone)."""
    with _GENERATED_LOCK:
        path = _GENERATED_CACHE.get(name)
        if path is None or not path.is_file():
            path = _GENERATED_CACHE[name] = generated_model_path(name)
        return path
