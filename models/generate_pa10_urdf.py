#!/usr/bin/env python3
"""Write ``models/pa10.urdf``: the Mitsubishi PA10-7C arm built from primitives.

Every number comes from ``/work/shared/reference/pa10_parameters.md`` and the files behind
it (set-B kinematics, MHI masses and centres of mass, joint limits, rotor inertias; the
sources in ``models/README.md``) or is marked *estimated* here and there. Drake is not
needed to run this script.

Masses and centres of mass are MHI's, published with the set-A kinematics (OpenHRP /
Choreonoid ``PA10.body``, whose ``centerOfMass`` entries are world-frame heights at the
zero pose); they are placed here on the set-B kinematics as offsets from the nearest joint
axis, COM_z(world, set A) − z_axis(set A).

Frame layout (zero pose: arm straight up along +z, every frame parallel to the world):

* ``base_link`` origin on the base plate (the floor mounting face).
* Each joint origin sits on an axis intersection, so a link frame is the point its joint
  axis meets the next one: ``link1`` and ``link2`` at S1/S2 (z = 0.317), ``link3`` and
  ``link4`` at S3/E1 (z = 0.767), ``link5`` and ``link6`` at E2/W1 (z = 1.247). ``joint1``
  (S1, vertical) therefore has its origin at z = 0.317 above the plate, coincident with
  ``joint2``; the S1 bearing itself (grey ring) is drawn at the top of the base column,
  z = 0.200. ``link7`` (W2) has its origin on the tool flange face (z = 1.317).
* ``ft_sensor`` origin = flange face; ``tool`` origin = sensor's tool-side face;
  ``tool_tip`` = centre of the probe's spherical tip, on body ``tool``.

Inertia method (*estimated*): each link is a few solid primitives (the same shapes that are
drawn). The link's MHI mass is split over them as close to uniform density as possible
(weighted least change from volume-proportional masses) subject to the split reproducing the
MHI centre of mass exactly; the link's rotational inertia about that COM is the sum of the
primitives' own inertias (solid cylinder: Ixx = Iyy = m(3r² + L²)/12, Izz = m r²/2 about
its axis; sphere: 2/5 m r²) shifted by the parallel-axis theorem.

Usage::

    python3 models/generate_pa10_urdf.py            # writes models/pa10.urdf
    python3 models/generate_pa10_urdf.py -o x.urdf  # writes elsewhere
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# ---------------------------------------------------------------------------------------
# Parameters (sources in models/README.md)
# ---------------------------------------------------------------------------------------

# Set-B kinematics [m].
BASE_TO_SHOULDER = 0.317  # base plate → S1/S2 axes (0.200 base column + 0.117)
BASE_COLUMN_HEIGHT = 0.200  # base plate → S1 bearing (top of the fixed column)
UPPER_ARM = 0.450  # S2 → E1
FOREARM = 0.480  # E1 → W1
WRIST_TO_FLANGE = 0.070  # W1 → tool flange

# Positions of the S3 and E2 bearings along the arm, *estimated* (only used for drawing
# and for splitting each arm segment into its two links) [m].
S3_ABOVE_S2 = 0.230
E2_ABOVE_E1 = 0.200

# Joint limits: (name, paper name, axis, ±range [deg], speed [rad/s], torque [N·m]).
JOINTS = (
    ("joint1", "S1", "z", 177.0, 1.0, 158.0),
    ("joint2", "S2", "y", 91.0, 1.0, 158.0),
    ("joint3", "S3", "z", 174.0, 2.0, 68.0),
    ("joint4", "E1", "y", 137.0, 2.0, 68.0),
    ("joint5", "E2", "z", 255.0, 2.0 * math.pi, 17.0),
    ("joint6", "W1", "y", 165.0, 2.0 * math.pi, 17.0),
    ("joint7", "W2", "z", 255.0, 2.0 * math.pi, 17.0),
)

# Drive train: motor rotor inertia [kg·m²] (Choreonoid PA10.body `rotorInertia`) and gear
# ratio [-]. ρ = 50 is inferred from two sources: HuMAnS `modele.sci` adds the reflected,
# link-side motor inertias 0.75 / 0.2125 / 0.00575 kg·m² ("motor constants, link-
# referenced"), and 0.75 / 3.0e-4 = 0.2125 / 8.5e-5 = 0.00575 / 2.3e-6 = 2500 = 50².
ROTOR_INERTIA = (3.0e-4, 3.0e-4, 8.5e-5, 8.5e-5, 2.3e-6, 2.3e-6, 2.3e-6)
GEAR_RATIO = 50.0

# Wrist F/T sensor (JR3-like disc), *estimated*.
FT_RADIUS = 0.040  # [m]
FT_LENGTH = 0.030  # [m]
FT_MASS = 0.300  # [kg]

# Probe tool, aluminium, *estimated*.
ALUMINIUM_DENSITY = 2700.0  # [kg/m³]
TOOL_ADAPTER_RADIUS = 0.032  # [m] mounting disc on the sensor
TOOL_ADAPTER_LENGTH = 0.010  # [m]
TOOL_ROD_RADIUS = 0.008  # [m]
TOOL_ROD_LENGTH = 0.100  # [m]
TOOL_TIP_RADIUS = 0.010  # [m] sphere centred on the rod's free end
TOOL_TIP_Z = TOOL_ADAPTER_LENGTH + TOOL_ROD_LENGTH  # [m] tool_tip in the tool frame

# Tip contact properties. Drake combines point contact parameters of the two geometries
# A, B as k = kA kB/(kA + kB) and d = (kB dA + kA dB)/(kA + kB); the SAP relaxation times
# add. A stiff tip with zero dissipation and zero relaxation time leaves the wall's values
# in charge (see models/README.md).
TIP_POINT_STIFFNESS = 1.0e6  # [N/m]
TIP_HUNT_CROSSLEY_DISSIPATION = 0.0  # [s/m]
TIP_RELAXATION_TIME = 0.0  # [s]
TIP_FRICTION = 0.1  # [-] static = dynamic

# Colours: name → rgba.
MATERIALS = {
    "white": (0.95, 0.95, 0.95, 1.0),
    "grey": (0.5, 0.5, 0.55, 1.0),
    "dark": (0.15, 0.15, 0.17, 1.0),
    "dark_grey": (0.3, 0.3, 0.32, 1.0),
    "orange": (1.0, 0.5, 0.0, 1.0),
    "red": (0.85, 0.1, 0.1, 1.0),
}


# ---------------------------------------------------------------------------------------
# Primitive geometry and its inertia
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Cylinder:
    """A solid cylinder with its axis along ``axis`` ("z" or "y") through ``centre``."""

    radius: float  # [m]
    length: float  # [m]
    centre: tuple[float, float, float]  # [m] in the link frame
    axis: str  # "z" or "y"
    material: str

    @property
    def volume(self) -> float:
        return math.pi * self.radius**2 * self.length

    def inertia_about_centroid(self, mass: float) -> np.ndarray:
        # Solid cylinder: I⊥ = m(3r² + L²)/12, I∥ = m r²/2.
        i_perp = mass * (3.0 * self.radius**2 + self.length**2) / 12.0
        i_axial = mass * self.radius**2 / 2.0
        if self.axis == "z":
            return np.diag([i_perp, i_perp, i_axial])
        if self.axis == "y":
            return np.diag([i_perp, i_axial, i_perp])
        raise ValueError(f"Cylinder.axis: {self.axis!r}; use 'z' or 'y'")

    def urdf_geometry(self) -> str:
        return f'<cylinder radius="{_f(self.radius)}" length="{_f(self.length)}"/>'

    @property
    def rpy(self) -> tuple[float, float, float]:
        # URDF cylinders lie along z; roll by π/2 lays one along y.
        return (math.pi / 2.0, 0.0, 0.0) if self.axis == "y" else (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Sphere:
    """A solid sphere."""

    radius: float  # [m]
    centre: tuple[float, float, float]  # [m] in the link frame
    material: str

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3

    def inertia_about_centroid(self, mass: float) -> np.ndarray:
        return np.eye(3) * 0.4 * mass * self.radius**2

    def urdf_geometry(self) -> str:
        return f'<sphere radius="{_f(self.radius)}"/>'

    rpy = (0.0, 0.0, 0.0)


Shape = Cylinder | Sphere


def _z(z: float) -> tuple[float, float, float]:
    return (0.0, 0.0, z)


def split_mass(shapes: list[Shape], mass: float, com_z: float) -> np.ndarray:
    """Masses of ``shapes`` summing to ``mass`` with their centroid at z = ``com_z``.

    Closest to uniform density: minimises Σ((mₖ − m⁰ₖ)/m⁰ₖ)² with m⁰ₖ = mass·Vₖ/ΣV,
    subject to A m = b, A = [1 … 1; z₁ … z_K], b = [mass; mass·com_z]:
    m = m⁰ + W Aᵀ (A W Aᵀ)⁻¹ (b − A m⁰), W = diag(m⁰)².
    """
    volumes = np.array([s.volume for s in shapes])
    z = np.array([s.centre[2] for s in shapes])
    m0 = mass * volumes / volumes.sum()
    if len(shapes) == 1:
        if not math.isclose(z[0], com_z, abs_tol=1e-12):
            raise ValueError("split_mass: one shape cannot move the COM off its centre")
        return m0
    A = np.vstack([np.ones_like(z), z])
    b = np.array([mass, mass * com_z])
    W = np.diag(m0**2)
    m = m0 + W @ A.T @ np.linalg.solve(A @ W @ A.T, b - A @ m0)
    if np.any(m <= 0.0):
        raise ValueError(f"split_mass: COM {com_z} unreachable with positive masses {m}")
    return m


def composite_inertia(shapes: list[Shape], masses: np.ndarray, com: np.ndarray) -> np.ndarray:
    """Rotational inertia about ``com`` of ``shapes`` carrying ``masses``.

    Parallel-axis theorem: I_com = Σ (Iₖ + mₖ(|dₖ|² E − dₖ dₖᵀ)), dₖ = centreₖ − com.
    """
    inertia = np.zeros((3, 3))
    for shape, m in zip(shapes, masses):
        d = np.array(shape.centre) - com
        inertia += shape.inertia_about_centroid(m) + m * (d @ d * np.eye(3) - np.outer(d, d))
    return inertia


# ---------------------------------------------------------------------------------------
# The bodies
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Body:
    """A URDF link: its shapes and either an MHI mass/COM or a density."""

    name: str
    shapes: list[Shape]
    mass: float | None  # [kg]; None → ALUMINIUM_DENSITY × volume of each shape
    com_z: float | None  # [m] MHI COM in the link frame; None → centroid of the shapes
    collision: Sphere | None = None  # the only collision geometry of the model


def make_bodies() -> list[Body]:
    """The link bodies with shapes in their own frames (see the module docstring)."""
    s2_to_s3 = S3_ABOVE_S2
    s3_to_e1 = UPPER_ARM - S3_ABOVE_S2
    e2_to_w1 = FOREARM - E2_ABOVE_E1
    shoulder_column = BASE_TO_SHOULDER - BASE_COLUMN_HEIGHT  # 0.117
    return [
        Body(
            "base_link",
            [
                Cylinder(0.120, 0.020, _z(0.010), "z", "dark"),  # base plate
                Cylinder(0.075, 0.170, _z(0.105), "z", "dark"),  # fixed column
                Cylinder(0.080, 0.010, _z(0.195), "z", "grey"),  # S1 bearing
            ],
            mass=3.04,
            com_z=0.075,  # 0.075 above the base plate
        ),
        Body(
            "link1",
            [
                # turning column from the S1 bearing (z = 0.200) up to S2
                Cylinder(0.075, shoulder_column, _z(-shoulder_column / 2), "z", "white"),
                Cylinder(0.085, 0.180, _z(0.0), "y", "grey"),  # S2 housing
                # S1 motor and gear, turning inside the fixed column (hidden by it)
                Cylinder(0.065, 0.150, _z(-0.240), "z", "dark"),
            ],
            mass=9.78,
            # MHI: world z 0.14818 at the zero pose, S1/S2 at 0.315 (set A): 0.1668 below
            # S1/S2, inside the base column (the S1 motor and gear turn with link 1). On the
            # S1 axis, so it moves no gravity torque.
            com_z=-0.1668,
        ),
        Body(
            "link2",
            [
                Cylinder(0.070, 0.120, _z(0.0), "y", "white"),  # S2 hub
                Cylinder(0.060, s2_to_s3 - 0.020, _z((s2_to_s3 - 0.020) / 2), "z", "white"),
                Cylinder(0.065, 0.020, _z(s2_to_s3 - 0.010), "z", "grey"),  # S3 bearing
            ],
            mass=8.41,
            com_z=0.0618,  # MHI world 0.37675 − S2 0.315: above S2
        ),
        Body(
            "link3",
            [
                Cylinder(0.060, s3_to_e1, _z(-s3_to_e1 / 2), "z", "white"),  # upper arm
                Cylinder(0.070, 0.140, _z(0.0), "y", "grey"),  # E1 housing
            ],
            mass=3.52,
            com_z=-0.0929,  # MHI world 0.672141 − E1 0.765: below E1
        ),
        Body(
            "link4",
            [
                Cylinder(0.060, 0.100, _z(0.0), "y", "white"),  # E1 hub
                Cylinder(0.055, E2_ABOVE_E1 - 0.020, _z((E2_ABOVE_E1 - 0.020) / 2), "z", "white"),
                Cylinder(0.060, 0.020, _z(E2_ABOVE_E1 - 0.010), "z", "grey"),  # E2 bearing
            ],
            mass=4.31,
            com_z=0.0446,  # MHI world 0.80959 − E1 0.765: above E1
        ),
        Body(
            "link5",
            [
                # E2 motor section just above the E2 bearing, then the slim forearm
                Cylinder(0.055, 0.100, _z(-e2_to_w1 + 0.050), "z", "white"),
                Cylinder(0.045, e2_to_w1 - 0.100, _z(-(e2_to_w1 - 0.100) / 2), "z", "white"),
                Cylinder(0.055, 0.110, _z(0.0), "y", "grey"),  # W1 housing
            ],
            mass=3.45,
            com_z=-0.1663,  # MHI world 1.09875 − W1 1.265: below W1
        ),
        Body(
            "link6",
            [
                Cylinder(0.035, 0.070, _z(0.0), "y", "white"),  # W1 hub
                # W2 motor, below W1 inside the forearm's fork (MHI's link 6 reaches 0.145
                # below W1: PA10.body's J6 collision shapes)
                Cylinder(0.030, 0.090, _z(-0.080), "z", "white"),
                Cylinder(0.045, 0.030, _z(0.045), "z", "grey"),  # W2 bearing housing
            ],
            mass=1.46,
            # MHI world 1.2335 − W1 1.265: 0.0315 *below* W1 (the world-frame reading that
            # fits links 2–5 and 7; an earlier reading took +0.030 above)
            com_z=-0.0315,
        ),
        Body(
            "link7",
            [
                Cylinder(0.045, 0.010, _z(-0.005), "z", "white"),  # flange disc
                Cylinder(0.030, 0.050, _z(-0.035), "z", "white"),  # W2 output shaft
            ],
            mass=0.24,
            com_z=-0.0305,  # MHI world 1.3145 − flange 1.345: below the flange
        ),
        Body(
            "ft_sensor",
            [Cylinder(FT_RADIUS, FT_LENGTH, _z(FT_LENGTH / 2), "z", "dark_grey")],
            mass=FT_MASS,
            com_z=FT_LENGTH / 2,
        ),
        Body(
            "tool",
            [
                Cylinder(
                    TOOL_ADAPTER_RADIUS,
                    TOOL_ADAPTER_LENGTH,
                    _z(TOOL_ADAPTER_LENGTH / 2),
                    "z",
                    "orange",
                ),
                Cylinder(
                    TOOL_ROD_RADIUS,
                    TOOL_ROD_LENGTH,
                    _z(TOOL_ADAPTER_LENGTH + TOOL_ROD_LENGTH / 2),
                    "z",
                    "orange",
                ),
                Sphere(TOOL_TIP_RADIUS, _z(TOOL_TIP_Z), "red"),
            ],
            mass=None,
            com_z=None,
            collision=Sphere(TOOL_TIP_RADIUS, _z(TOOL_TIP_Z), "red"),
        ),
    ]


def body_inertial(body: Body) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], COM [m] and rotational inertia about the COM [kg·m²] of ``body``."""
    if body.mass is None:
        masses = np.array([ALUMINIUM_DENSITY * s.volume for s in body.shapes])
        com_z = float(np.dot(masses, [s.centre[2] for s in body.shapes]) / masses.sum())
    else:
        masses = split_mass(body.shapes, body.mass, body.com_z)
        com_z = body.com_z
    com = np.array([0.0, 0.0, com_z])
    return float(masses.sum()), com, composite_inertia(body.shapes, masses, com)


# ---------------------------------------------------------------------------------------
# URDF text
# ---------------------------------------------------------------------------------------


def _f(x: float) -> str:
    """A number for the URDF: up to 12 significant digits, no '-0'."""
    x = float(x)
    if abs(x) < 1e-15:
        x = 0.0
    return format(x, ".12g")


def _v(values) -> str:
    return " ".join(_f(v) for v in values)


def _link_xml(body: Body) -> str:
    mass, com, inertia = body_inertial(body)
    lines = [f'  <link name="{body.name}">']
    lines += [
        "    <inertial>",
        f'      <origin xyz="{_v(com)}" rpy="0 0 0"/>',
        f'      <mass value="{_f(mass)}"/>',
        f'      <inertia ixx="{_f(inertia[0, 0])}" ixy="{_f(inertia[0, 1])}"'
        f' ixz="{_f(inertia[0, 2])}" iyy="{_f(inertia[1, 1])}"'
        f' iyz="{_f(inertia[1, 2])}" izz="{_f(inertia[2, 2])}"/>',
        "    </inertial>",
    ]
    for i, shape in enumerate(body.shapes):
        lines += [
            f'    <visual name="{body.name}_visual{i}">',
            f'      <origin xyz="{_v(shape.centre)}" rpy="{_v(shape.rpy)}"/>',
            f"      <geometry>{shape.urdf_geometry()}</geometry>",
            f'      <material name="{shape.material}"/>',
            "    </visual>",
        ]
    if body.collision is not None:
        tip = body.collision
        lines += [
            f'    <collision name="{body.name}_tip_collision">',
            f'      <origin xyz="{_v(tip.centre)}" rpy="0 0 0"/>',
            f"      <geometry>{tip.urdf_geometry()}</geometry>",
            "      <drake:proximity_properties>",
            f'        <drake:point_contact_stiffness value="{_f(TIP_POINT_STIFFNESS)}"/>',
            "        <drake:hunt_crossley_dissipation"
            f' value="{_f(TIP_HUNT_CROSSLEY_DISSIPATION)}"/>',
            f'        <drake:relaxation_time value="{_f(TIP_RELAXATION_TIME)}"/>',
            f'        <drake:mu_dynamic value="{_f(TIP_FRICTION)}"/>',
            f'        <drake:mu_static value="{_f(TIP_FRICTION)}"/>',
            "      </drake:proximity_properties>",
            "    </collision>",
        ]
    lines.append("  </link>")
    return "\n".join(lines)


def _joint_origins() -> list[float]:
    """z of each joint origin in its parent link frame [m] (axes intersect at zero pose)."""
    return [
        BASE_TO_SHOULDER,  # joint1: base_link → S1/S2
        0.0,  # joint2: coincident with joint1
        UPPER_ARM,  # joint3: S2 → S3/E1
        0.0,  # joint4: coincident with joint3
        FOREARM,  # joint5: E1 → E2/W1
        0.0,  # joint6: coincident with joint5
        WRIST_TO_FLANGE,  # joint7: W1 → flange face
    ]


def _revolute_xml(index: int, parent: str, child: str, z: float) -> str:
    name, paper, axis, range_deg, speed, torque = JOINTS[index]
    axis_xyz = {"z": "0 0 1", "y": "0 1 0"}[axis]
    limit = math.radians(range_deg)
    return "\n".join(
        [
            f'  <joint name="{name}" type="revolute">  <!-- {paper} -->',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f'    <origin xyz="0 0 {_f(z)}" rpy="0 0 0"/>',
            f'    <axis xyz="{axis_xyz}"/>',
            f'    <limit lower="{_f(-limit)}" upper="{_f(limit)}"'
            f' velocity="{_f(speed)}" effort="{_f(torque)}"/>',
            '    <dynamics damping="0" friction="0"/>',
            "  </joint>",
        ]
    )


def _fixed_xml(name: str, parent: str, child: str, z: float) -> str:
    return "\n".join(
        [
            f'  <joint name="{name}" type="fixed">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f'    <origin xyz="0 0 {_f(z)}" rpy="0 0 0"/>',
            "  </joint>",
        ]
    )


def _transmission_xml(index: int) -> str:
    name = JOINTS[index][0]
    return "\n".join(
        [
            f'  <transmission name="{name}_transmission">',
            "    <type>transmission_interface/SimpleTransmission</type>",
            f'    <joint name="{name}">',
            "      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>",
            "    </joint>",
            f'    <actuator name="{name}_motor">',
            "      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>",
            "      <!-- actuation is link-side torque; the reduction only adds ρ²·Iᵣ -->",
            "      <mechanicalReduction>1</mechanicalReduction>",
            f'      <drake:rotor_inertia value="{_f(ROTOR_INERTIA[index])}"/>',
            f'      <drake:gear_ratio value="{_f(GEAR_RATIO)}"/>',
            "    </actuator>",
            "  </transmission>",
        ]
    )


def make_urdf() -> str:
    """The complete URDF text."""
    bodies = make_bodies()
    parts = [
        '<?xml version="1.0"?>',
        "<!-- Mitsubishi PA10-7C. GENERATED by models/generate_pa10_urdf.py: do not edit;",
        "     parameters and sources in models/README.md. No world joint: weld base_link",
        "     to the world in code. Joint friction/damping are zero here (added in code). -->",
        '<robot name="pa10" xmlns:drake="http://drake.mit.edu">',
    ]
    for name, rgba in MATERIALS.items():
        parts.append(f'  <material name="{name}"><color rgba="{_v(rgba)}"/></material>')
    parts += [_link_xml(body) for body in bodies]
    arm = ["base_link"] + [f"link{i}" for i in range(1, 8)]
    for i, z in enumerate(_joint_origins()):
        parts.append(_revolute_xml(i, arm[i], arm[i + 1], z))
    parts.append(_fixed_xml("ft_sensor_weld", "link7", "ft_sensor", 0.0))
    parts.append(_fixed_xml("tool_weld", "ft_sensor", "tool", FT_LENGTH))
    parts.append(f'  <frame name="tool_tip" link="tool" xyz="0 0 {_f(TOOL_TIP_Z)}" rpy="0 0 0"/>')
    parts += [_transmission_xml(i) for i in range(len(JOINTS))]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        default=Path(__file__).resolve().parent / "pa10.urdf",
        help="where to write the URDF (default: models/pa10.urdf)",
    )
    parser.add_argument(
        "--summary", action="store_true", help="print each body's mass, COM, inertia"
    )
    args = parser.parse_args()
    args.output.write_text(make_urdf())
    print(f"wrote {args.output}")
    if args.summary:
        for body in make_bodies():
            mass, com, inertia = body_inertial(body)
            masses = (
                split_mass(body.shapes, body.mass, body.com_z)
                if body.mass is not None
                else [ALUMINIUM_DENSITY * s.volume for s in body.shapes]
            )
            print(
                f"{body.name:10s} m={mass:.4f} com_z={com[2]:+.4f} "
                f"I=diag({inertia[0, 0]:.3e}, {inertia[1, 1]:.3e}, {inertia[2, 2]:.3e}) "
                f"split={np.round(masses, 4).tolist()}"
            )


if __name__ == "__main__":
    main()
