"""URDF → MJCF for serial arms: a MuJoCo scene with the same kinematics as the URDF.

Each URDF link with mass becomes a body (pos + quat from the joint origin; URDF rpy is
fixed-axis X-Y-Z, R = Rz·Ry·Rx); massless links are folded into their parent as frames for the
sites. Geometry is the URDF's collision geometry (STL meshes, boxes, cylinders, spheres:
MuJoCo cannot read ``.dae`` visuals); inertials are the URDF's. Joints listed in
:attr:`UrdfArm.frozen` are welded at a value, so every joint left is an arm joint with a
velocity actuator (ctrlrange = the URDF velocity limit, forcerange = its effort). As in the
iiwa scenes, bodies are gravity-compensated and geoms do not collide. Two sites, ``flange``
and ``tool``, name the same frames on every arm.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
from taskstack.robot.scene_defaults import TIMESTEP, VELOCITY_LIMIT, fmt

__all__ = ["UrdfArm", "urdf_to_mjcf"]


@dataclass(frozen=True)
class UrdfArm:
    """How one URDF arm becomes a Taskstack scene."""

    urdf: str  # path of the URDF, relative to where its robot collection is installed
    title: str
    root: str  # URDF link at the world origin (a fixed body)
    flange: str  # URDF link (or folded frame) of the site ``flange``
    tool: str  # URDF link (or folded frame) of the site ``tool``
    kv: tuple[float, ...]  # velocity-actuator gain per actuated joint, in tree order [N·m·s/rad]
    frozen: tuple[tuple[str, float], ...] = ()  # joints welded at a value [rad or m]
    dark: tuple[str, ...] = ()  # links drawn in the dark class (others: light)


_MOVING = ("revolute", "continuous", "prismatic")
_Pose = tuple[np.ndarray, np.ndarray]  # (R world ← frame, p [m]) relative to a parent frame


def _floats(text: str | None, default: tuple[float, ...]) -> np.ndarray:
    return np.array([float(v) for v in text.split()] if text else default, dtype=float)


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF rpy (fixed axes X, Y, Z): R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w ≥ 0, of a rotation matrix."""
    m = R
    t = np.trace(m)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q) / np.linalg.norm(q)
    return -q if q[0] < 0 else q


def _num(x: float) -> str:
    """Round-trip precision (URDF values such as 1.57079632679 kept as written)."""
    x = float(x)
    text = "0" if x == 0.0 else repr(x)
    return text[:-2] if text.endswith(".0") else text


def _vec(v: np.ndarray) -> str:
    return " ".join(_num(x) for x in v)


def _pose_attrs(pose: _Pose, *, pos: bool = False) -> str:
    """`` pos="…"`` (if not zero, or ``pos``) and, unless it is the identity, `` quat="…"``."""
    R, p = pose
    out = f' pos="{_vec(p)}"' if pos or np.any(p != 0.0) else ""
    if np.abs(R - np.eye(3)).max() > 1e-15:
        out += f' quat="{_vec(_quat(R))}"'
    return out


def _origin(el: ET.Element | None) -> _Pose:
    """The pose of a URDF ``<origin>`` (identity if absent)."""
    if el is None:
        return np.eye(3), np.zeros(3)
    return _rpy_matrix(_floats(el.get("rpy"), (0, 0, 0))), _floats(el.get("xyz"), (0, 0, 0))


def _compose(a: _Pose, b: _Pose) -> _Pose:
    return a[0] @ b[0], a[1] + a[0] @ b[1]


@dataclass
class _Body:
    name: str
    pose: _Pose  # relative to the parent body
    joint: ET.Element | None = None  # the URDF joint, if the body moves
    link: ET.Element | None = None
    sites: list[tuple[str, _Pose]] = field(default_factory=list)
    children: list[_Body] = field(default_factory=list)


def _mesh_file(filename: str, package_root: Path) -> Path:
    """``package://<pkg>/<rest>`` → ``<package_root>/<pkg>/<rest>`` (checked to exist)."""
    prefix = "package://"
    path = package_root / filename[len(prefix) :] if filename.startswith(prefix) else Path(filename)
    if not path.is_file():
        raise FileNotFoundError(f"mesh {filename!r} not found at {path}")
    return path.resolve()


def urdf_to_mjcf(name: str, arm: UrdfArm, urdf_path: Path, package_root: Path,
                 generator: str) -> str:  # fmt: skip
    """MJCF text of the arm ``arm`` read from ``urdf_path``, meshes by absolute path.

    Args:
        name: the MuJoCo model name.
        arm: what to keep, weld and mark (see :class:`UrdfArm`).
        urdf_path: the URDF file.
        package_root: the directory ``package://<pkg>/…`` mesh paths are relative to.
        generator: the function named in the generated header (edit it, not the file).

    Raises:
        FileNotFoundError: a mesh the URDF names is not installed.
        ValueError: ``arm.kv`` does not give one gain per moving joint.
    """
    urdf = ET.parse(urdf_path).getroot()
    links = {lk.get("name"): lk for lk in urdf.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    for j in urdf.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)  # type: ignore[union-attr]
    frozen = dict(arm.frozen)

    frames: dict[str, tuple[_Body, _Pose]] = {}  # link → (body holding it, pose in that body)
    root = _Body(arm.root, (np.eye(3), np.zeros(3)), link=links[arm.root])
    frames[arm.root] = (root, (np.eye(3), np.zeros(3)))
    joints: list[ET.Element] = []

    def walk(link: str, body: _Body, pose: _Pose) -> None:
        for j in children.get(link, []):
            child = j.find("child").get("link")  # type: ignore[union-attr]
            jpose = _compose(pose, _origin(j.find("origin")))
            jtype, jname = j.get("type"), j.get("name")
            axis = _floats(j.find("axis").get("xyz") if j.find("axis") is not None else None,
                           (1, 0, 0))  # fmt: skip
            if jname in frozen:  # welded at a value
                v = frozen[jname]
                step = ((np.eye(3), axis * v) if jtype == "prismatic"
                        else (_axis_angle_matrix(axis, v), np.zeros(3)))  # fmt: skip
                jpose = _compose(jpose, step)
            moving = jtype in _MOVING and jname not in frozen
            inertial = links[child].find("inertial")
            mass = 0.0
            if inertial is not None and inertial.find("mass") is not None:
                mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr,arg-type]
            if moving or mass > 0.0:
                sub = _Body(child, jpose, joint=j if moving else None, link=links[child])
                if moving:
                    joints.append(j)
                body.children.append(sub)
                frames[child] = (sub, (np.eye(3), np.zeros(3)))
                walk(child, sub, (np.eye(3), np.zeros(3)))
            else:  # massless: a frame of the parent body
                frames[child] = (body, jpose)
                walk(child, body, jpose)

    walk(arm.root, root, frames[arm.root][1])
    for site, link in (("flange", arm.flange), ("tool", arm.tool)):
        holder, pose = frames[link]
        holder.sites.append((site, pose))
    if len(arm.kv) != len(joints):
        raise ValueError(f"{name}: {len(joints)} joints, {len(arm.kv)} gains")

    assets: list[str] = []

    def geoms(body: _Body, pad: str) -> list[str]:
        out = []
        cls = "dark" if body.name in arm.dark else "light"
        for i, col in enumerate(body.link.findall("collision") if body.link is not None else []):
            g = col.find("geometry")
            shape = g[0] if g is not None and len(g) else None
            attrs = _pose_attrs(_origin(col.find("origin")))
            gname = f"{body.name}_g{i}"
            if shape is None:
                continue
            if shape.tag == "mesh":
                mesh = _mesh_file(shape.get("filename", ""), package_root)
                scale = shape.get("scale")
                assets.append(f'    <mesh name="{gname}" file={quoteattr(str(mesh))}'
                              + (f' scale="{scale}"' if scale else "") + "/>")  # fmt: skip
                spec = f'type="mesh" mesh="{gname}"'
            elif shape.tag == "box":
                spec = f'type="box" size="{_vec(_floats(shape.get("size"), (0, 0, 0)) / 2)}"'
            elif shape.tag == "cylinder":
                r, h = float(shape.get("radius", 0)), float(shape.get("length", 0))
                spec = f'type="cylinder" size="{_num(r)} {_num(h / 2)}"'
            elif shape.tag == "sphere":
                spec = f'type="sphere" size="{_num(float(shape.get("radius", 0)))}"'
            else:
                continue
            out.append(f'{pad}<geom name="{gname}" class="{cls}" {spec}{attrs}/>')
        return out

    def inertial_xml(link: ET.Element, pad: str) -> list[str]:
        el = link.find("inertial")
        if el is None or el.find("mass") is None:
            return []
        mass = float(el.find("mass").get("value"))  # type: ignore[union-attr,arg-type]
        if mass <= 0.0:
            return []
        i = el.find("inertia")
        get = (lambda k: float(i.get(k, 0.0))) if i is not None else (lambda k: 0.0)
        diag = [get("ixx"), get("iyy"), get("izz")]
        off = [get("ixy"), get("ixz"), get("iyz")]
        inertia = (f'fullinertia="{_vec(np.array(diag + off))}"' if any(off)
                   else f'diaginertia="{_vec(np.array(diag))}"')  # fmt: skip
        attrs = _pose_attrs(_origin(el.find("origin")), pos=True)
        return [f'{pad}<inertial{attrs} mass="{_num(mass)}" {inertia}/>']

    def body_xml(body: _Body, depth: int, fixed_root: bool = False) -> list[str]:
        pad = "  " * depth
        grav = "" if fixed_root else ' gravcomp="1"'
        lines = [f'{pad}<body name="{body.name}"{_pose_attrs(body.pose)}{grav}>']
        inner = pad + "  "
        if body.link is not None:
            lines += inertial_xml(body.link, inner)
        if body.joint is not None:
            j = body.joint
            axis = _floats(j.find("axis").get("xyz") if j.find("axis") is not None else None,
                           (1, 0, 0))  # fmt: skip
            kind = ' type="slide"' if j.get("type") == "prismatic" else ""
            lim = j.find("limit")
            rng = ""
            if j.get("type") != "continuous" and lim is not None and lim.get("lower") is not None:
                rng = f' range="{_num(float(lim.get("lower")))} {_num(float(lim.get("upper")))}"'
            lines.append(f'{inner}<joint name="{j.get("name")}"{kind} axis="{_vec(axis)}"{rng}/>')
        lines += geoms(body, inner)
        for site, pose in body.sites:
            size = "0.012" if site == "flange" else "0.008"
            lines.append(f'{inner}<site name="{site}"{_pose_attrs(pose)} size="{size}"/>')
        for child in body.children:
            lines += body_xml(child, depth + 1)
        lines.append(f"{pad}</body>")
        return lines

    bodies = body_xml(root, 2, fixed_root=True)
    actuators = []
    for j, kv in zip(joints, arm.kv, strict=True):
        lim = j.find("limit")
        v = float(lim.get("velocity")) if lim is not None else VELOCITY_LIMIT
        f = float(lim.get("effort")) if lim is not None else 100.0
        actuators.append(
            f'    <velocity name="{j.get("name")}_vel" joint="{j.get("name")}" kv="{fmt(kv)}" '
            f'ctrlrange="{_num(-v)} {_num(v)}" forcerange="{_num(-f)} {_num(f)}"/>'
        )
    parts = [
        f"<!-- GENERATED by {generator} from {arm.urdf}: edit the generator -->",
        f"<!-- {arm.title} -->",
        f'<mujoco model="{name}">',
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{fmt(TIMESTEP)}" integrator="implicitfast"/>',
        "  <default>",
        '    <joint armature="0.05" damping="0.5"/>',
        '    <geom contype="0" conaffinity="0" density="0"/>',
        '    <default class="light">',
        '      <geom rgba="0.85 0.86 0.88 1"/>',
        "    </default>",
        '    <default class="dark">',
        '      <geom rgba="0.25 0.26 0.3 1"/>',
        "    </default>",
        '    <site rgba="0.1 0.8 0.2 1"/>',
        "  </default>",
        "  <visual>",
        '    <global offwidth="1280" offheight="960"/>',
        "  </visual>",
        "  <asset>",
        *assets,
        "  </asset>",
        "  <worldbody>",
        '    <light pos="0 0 3" dir="0 0 -1"/>',
        '    <geom name="floor" type="plane" pos="0 0 0" size="2 2 0.01" rgba="0.9 0.9 0.9 1"/>',
        *bodies,
        "  </worldbody>",
        "  <actuator>",
        *actuators,
        "  </actuator>",
        "</mujoco>",
        "",
    ]
    return "\n".join(parts)
