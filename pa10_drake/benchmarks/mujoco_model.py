"""The MuJoCo model of the speed comparison, generated from `models/pa10.urdf` (pure XML: no
mujoco needed to write it).

The same arm as the truth's plant: every link's inertial (mass, centre of mass, inertia), every
joint's pose, axis and effort limit, the wrist sensor and tool welded on link7, the rotors'
reflected inertia ρ² I_r as joint armature (`drake:rotor_inertia`, `drake:gear_ratio`), the
tool tip as a site and the probe sphere as the one collision geometry. Joint friction is MuJoCo's
own — a Coulomb `frictionloss` and a viscous `damping`, both implicit in its step — at the truth's
levels (`truth.friction.PA10_COULOMB`, `PA10_VISCOUS`): the comparable job, not the truth (no
LuGre, Stribeck, ripple, warm-up, drive elasticity or sensor electronics).

    xml = MjcfFromUrdf(time_step=5e-4, wall_x=0.66)   # a wall whose face is at x = 0.66 m
    model = mujoco.MjModel.from_xml_string(xml)
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from pa10_drake.common.pa10 import PA10_URDF
from pa10_drake.truth.friction import PA10_COULOMB, PA10_VISCOUS

# The wall's MuJoCo contact: solref (−stiffness, −damping) with this solimp gives ≈ 5e4 N/m
# static and ≈ 100 N·s/m (calibrated with a static push in the MuJoCo job this comparison was
# first run with), the truth wall's 5e4 N/m (`truth.wall.WallConfig.stiffness`).
WALL_SOLREF = "-999 -2.0"
WALL_SOLIMP = "0.002 0.002 0.001 0.5 2"
WALL_FRICTION = "0.3 0.005 0.0001"


def _Floats(text: str | None, n: int = 3) -> list[float]:
    return [float(x) for x in text.split()] if text else [0.0] * n


def _Quaternion(rpy: list[float]) -> list[float]:
    """[w, x, y, z] of URDF's roll-pitch-yaw, R = Rz(y) Ry(p) Rx(r)."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def _Text(values) -> str:
    return " ".join(f"{v:.12g}" for v in values)


def _Pose(element) -> tuple[list[float], list[float]]:
    origin = element.find("origin")
    if origin is None:
        return [0.0] * 3, [1.0, 0.0, 0.0, 0.0]
    return _Floats(origin.get("xyz")), _Quaternion(_Floats(origin.get("rpy")))


def ReadUrdf(path: Path = PA10_URDF) -> dict:
    """The arm's tree from the URDF: links (inertial), joints (parent, child, pose, axis,
    limits), armature per joint, the tool tip frame and the probe sphere."""
    root = ET.parse(path).getroot()
    ns = {"drake": "http://drake.mit.edu"}
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        entry = {"collision": []}
        if inertial is not None:
            pos, quat = _Pose(inertial)
            i = inertial.find("inertia").attrib
            entry.update(pos=pos, quat=quat, mass=float(inertial.find("mass").get("value")),
                         inertia=[float(i[k]) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")])
        for c in link.findall("collision"):
            sphere = c.find("geometry/sphere")
            if sphere is not None:
                pos, _ = _Pose(c)
                entry["collision"].append((c.get("name"), pos, float(sphere.get("radius"))))
        links[link.get("name")] = entry
    joints = []
    for joint in root.findall("joint"):
        pos, quat = _Pose(joint)
        limit = joint.find("limit")
        joints.append({
            "name": joint.get("name"), "type": joint.get("type"),
            "parent": joint.find("parent").get("link"), "child": joint.find("child").get("link"),
            "pos": pos, "quat": quat,
            "axis": _Floats(joint.find("axis").get("xyz")) if joint.find("axis") is not None
            else None,
            "range": [float(limit.get("lower")), float(limit.get("upper"))]
            if limit is not None else None,
            "effort": float(limit.get("effort")) if limit is not None else None,
        })
    armature = {}
    for t in root.findall("transmission"):
        actuator = t.find("actuator")
        rotor = actuator.find("drake:rotor_inertia", ns)
        gear = actuator.find("drake:gear_ratio", ns)
        if rotor is not None and gear is not None:
            armature[t.find("joint").get("name")] = \
                float(gear.get("value")) ** 2 * float(rotor.get("value"))
    frames = {f.get("name"): (f.get("link"), _Floats(f.get("xyz")))
              for f in root.findall("frame")}
    return {"links": links, "joints": joints, "armature": armature, "frames": frames}


def MjcfFromUrdf(*, time_step: float, wall_x: float | None = None, mass_scale: float = 1.0,
                 friction: bool = True, urdf: Path = PA10_URDF) -> str:
    """The MJCF of the module docstring.

    Args:
        time_step: MuJoCo's step [s] (Euler integrator, pyramidal friction cone).
        wall_x: a box wall whose face (towards the arm) is the plane x = wall_x [m]; None: none.
        mass_scale: every link mass (and inertia) × this (a controller's perturbed model).
        friction: the joints' frictionloss and damping (off for a controller's model).
    """
    tree = ReadUrdf(urdf)
    links, joints = tree["links"], tree["joints"]
    children = {}
    for j in joints:
        children.setdefault(j["parent"], []).append(j)
    revolute = [j["name"] for j in joints if j["type"] == "revolute"]
    coulomb = dict(zip(revolute, PA10_COULOMB))
    viscous = dict(zip(revolute, PA10_VISCOUS))
    tip_link, tip_xyz = tree["frames"]["tool_tip"]
    lines = []

    def Body(name: str, pos, quat, joint, depth: int):
        pad = "  " * depth
        lines.append(f'{pad}<body name="{name}" pos="{_Text(pos)}" quat="{_Text(quat)}">')
        link = links[name]
        if "mass" in link:
            m = mass_scale
            if link["quat"] != [1.0, 0.0, 0.0, 0.0]:
                raise ValueError(f"{name}: a rotated inertial frame is not supported here")
            lines.append(f'{pad}  <inertial pos="{_Text(link["pos"])}" '
                         f'mass="{link["mass"] * m:.12g}" '
                         f'fullinertia="{_Text(v * m for v in link["inertia"])}"/>')
        if joint is not None:
            extra = ""
            if friction:
                extra = (f' frictionloss="{coulomb[joint["name"]]:g}"'
                         f' damping="{viscous[joint["name"]]:g}"')
            lines.append(f'{pad}  <joint name="{joint["name"]}" type="hinge" '
                         f'axis="{_Text(joint["axis"])}" range="{_Text(joint["range"])}" '
                         f'armature="{tree["armature"].get(joint["name"], 0.0):.12g}"{extra}/>')
        for geom_name, gpos, radius in link["collision"]:
            lines.append(f'{pad}  <geom name="{geom_name}" type="sphere" size="{radius:g}" '
                         f'pos="{_Text(gpos)}" contype="1" conaffinity="1" '
                         f'friction="{WALL_FRICTION}" solref="{WALL_SOLREF}" '
                         f'solimp="{WALL_SOLIMP}"/>')
        if name == tip_link:
            lines.append(f'{pad}  <site name="tip" pos="{_Text(tip_xyz)}"/>')
        for child in children.get(name, []):
            Body(child["child"], child["pos"], child["quat"],
                 child if child["type"] == "revolute" else None, depth + 1)
        lines.append(f"{pad}</body>")

    roots = set(links) - {j["child"] for j in joints}
    (base,) = roots
    lines.append("  <worldbody>")
    if wall_x is not None:
        lines.append(f'    <geom name="wall" type="box" pos="{wall_x + 0.05:.12g} 0 0.5" '
                     f'size="0.05 0.5 0.5" contype="1" conaffinity="1" '
                     f'friction="{WALL_FRICTION}" solref="{WALL_SOLREF}" '
                     f'solimp="{WALL_SOLIMP}"/>')
    Body(base, [0.0] * 3, [1.0, 0.0, 0.0, 0.0], None, 2)
    lines.append("  </worldbody>")
    head = [
        '<mujoco model="pa10">',
        f'  <option timestep="{time_step:.12g}" integrator="Euler" cone="pyramidal" '
        'gravity="0 0 -9.81"/>',
        '  <compiler angle="radian" autolimits="true"/>',
    ]
    actuators = ["  <actuator>"] + [
        f'    <motor name="{j["name"]}_motor" joint="{j["name"]}" gear="1" '
        f'ctrlrange="{-j["effort"]:g} {j["effort"]:g}"/>'
        for j in joints if j["type"] == "revolute"] + ["  </actuator>", "</mujoco>"]
    return "\n".join(head + lines + actuators) + "\n"
