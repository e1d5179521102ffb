#!/usr/bin/env python3
"""Write ``hrp2like.urdf``, a 30-DoF humanoid with the published proportions of HRP-2.

Usage::

    python robots/hrp2like/generate.py              # rewrites robots/hrp2like/hrp2like.urdf
    python robots/hrp2like/generate.py --output X   # writes elsewhere (the tests compare the two)

Only the standard library and numpy are used. The output is byte-for-byte deterministic: every
number is written with :func:`number`, links and joints in a fixed order.

Conventions (those of HRP-2 and of Kajita's book): x forward, y left, z up; at q = 0 the robot
stands with straight legs and hanging arms. Leg joints are, from the waist down, hip yaw (z),
hip roll (x), hip pitch (y), knee (y), ankle pitch (y), ankle roll (x). The three hip axes meet at
the hip centre, ``HIP_OFFSET_Y`` to the side of the waist origin; the knee sits a further
``KNEE_OFFSET_Y`` outwards along the pitch axis (as on HRP-2, so the feet are 0.095 m from the
midline with vertical legs), and the two ankle axes meet at the ankle centre. The closed-form leg
inverse kinematics of Kajita, with the lateral offset of the seed's section 2.1, applies exactly.
A positive
pitch moves a limb backwards, a positive knee angle bends the knee, a positive roll of a left limb
moves it outwards (to +y).

Inertias are those of solid boxes and cylinders of the link masses (so they are positive definite
and satisfy the triangle inequality by construction).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# --- Published figures (Kaneko et al., "Humanoid robot HRP-2", ICRA 2004; OpenHRP HRP-2 model) ---
THIGH_LENGTH = 0.30  # hip centre to knee [m]
SHANK_LENGTH = 0.30  # knee to ankle centre [m]
ANKLE_HEIGHT = 0.105  # ankle centre above the sole [m]
HIP_OFFSET_Y = 0.06  # hip centre to the side of the waist origin [m]
KNEE_OFFSET_Y = 0.035  # knee (and leg plane) outward of the hip centre, along the pitch axis [m]
FOOT_LENGTH = 0.23  # sole size along x [m] (HRP-2: 0.229)
FOOT_WIDTH = 0.14  # sole size along y [m] (HRP-2: 0.138)
CHEST_POSITION = (0.032, 0.0, 0.35)  # chest joints in the waist frame [m]
NECK_POSITION = (0.0, 0.0, 0.32)  # neck joints in the trunk frame [m]
SHOULDER_POSITION = (0.008, 0.25, 0.181)  # left shoulder joints in the trunk frame [m]
UPPER_ARM_LENGTH = 0.25  # shoulder to elbow [m]
FOREARM_LENGTH = 0.25  # elbow to wrist [m]
HAND_LENGTH = 0.10  # wrist to the left_hand / right_hand frame [m]

DEG = math.pi / 180.0


def number(value: float) -> str:
    """Format a float for the URDF: 10 significant digits, no negative zero."""
    text = format(round(float(value), 10), ".10g")
    return "0" if text in ("-0", "0") else text


def vector(values) -> str:
    """Format a 3-vector as a space-separated string."""
    return " ".join(number(v) for v in values)


@dataclass(frozen=True)
class Shape:
    """A box (``size``) or a cylinder (``radius``, ``length`` along ``axis``) placed at ``xyz``."""

    xyz: tuple[float, float, float]
    size: tuple[float, float, float] | None = None
    radius: float = 0.0
    length: float = 0.0
    axis: str = "z"
    material: str = "grey"
    collision: bool = False

    def inertia(self, mass: float) -> np.ndarray:
        """Rotational inertia [kg m^2] of a solid of this shape about its centre, link axes."""
        if self.size is not None:
            a, b, c = self.size
            return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        axial = 0.5 * mass * self.radius**2
        transverse = mass / 12.0 * (3.0 * self.radius**2 + self.length**2)
        diagonal = {"x": [axial, transverse, transverse], "y": [transverse, axial, transverse],
                    "z": [transverse, transverse, axial]}[self.axis]
        return np.diag(diagonal)

    def rpy(self) -> tuple[float, float, float]:
        """Orientation that turns the URDF cylinder (along z) along ``axis``."""
        if self.size is not None or self.axis == "z":
            return (0.0, 0.0, 0.0)
        return (0.0, math.pi / 2, 0.0) if self.axis == "x" else (math.pi / 2, 0.0, 0.0)

    def geometry_xml(self) -> str:
        """The ``<geometry>`` element."""
        if self.size is not None:
            return f'<geometry><box size="{vector(self.size)}"/></geometry>'
        return (f'<geometry><cylinder radius="{number(self.radius)}" '
                f'length="{number(self.length)}"/></geometry>')


@dataclass(frozen=True)
class Link:
    """A body: mass [kg] with its inertia taken from ``shapes[0]`` centred at the CoM."""

    name: str
    mass: float = 0.0
    shapes: tuple[Shape, ...] = ()
    com: tuple[float, float, float] | None = None  # default: the centre of shapes[0]


@dataclass(frozen=True)
class Joint:
    """A revolute or fixed joint (limits in [rad], [rad/s], [N m])."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    velocity: float = 0.0
    effort: float = 0.0
    kind: str = "revolute"


@dataclass
class Robot:
    """Links and joints in output order."""

    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)

    def add(self, joint: Joint, link: Link) -> None:
        """Append a joint and its child link."""
        self.joints.append(joint)
        self.links.append(link)


X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def cylinder(xyz, radius, length, axis="z", material="grey", collision=False) -> Shape:
    """Cylinder shape."""
    return Shape(xyz=xyz, radius=radius, length=length, axis=axis, material=material,
                 collision=collision)


def box(xyz, size, material="grey", collision=False) -> Shape:
    """Box shape."""
    return Shape(xyz=xyz, size=size, material=material, collision=collision)


def add_leg(robot: Robot, side: str) -> None:
    """Six-DoF leg of one side (``left`` or ``right``), mirrored about the sagittal plane."""
    s = 1.0 if side == "left" else -1.0

    def lim(inward: float, outward: float) -> tuple[float, float]:
        # Range of a roll/yaw joint given as (inward, outward) magnitudes [rad].
        return (-inward, outward) if s > 0 else (-outward, inward)

    p = f"{side}_"
    d = s * KNEE_OFFSET_Y
    chain = [
        # joint, parent, xyz, axis, (lower, upper), velocity, effort, link mass, shapes
        ("hip_yaw", "waist", (0.0, s * HIP_OFFSET_Y, 0.0), Z, lim(30 * DEG, 45 * DEG), 3.5, 100.0,
         0.9, (cylinder((0.0, 0.0, 0.04), 0.045, 0.06, material="dark"),)),
        ("hip_roll", f"{p}hip_yaw_link", (0.0, 0.0, 0.0), X, lim(28 * DEG, 35 * DEG), 3.5, 200.0,
         1.1, (cylinder((0.0, 0.0, 0.0), 0.05, 0.10, axis="x", material="dark"),)),
        ("hip_pitch", f"{p}hip_roll_link", (0.0, 0.0, 0.0), Y, (-125 * DEG, 42 * DEG), 4.0, 300.0,
         3.8, (cylinder((0.0, d, -0.15), 0.06, 0.26, material="white", collision=True),
               cylinder((0.0, d / 2, 0.0), 0.055, 0.10, axis="y", material="dark"))),
        ("knee", f"{p}hip_pitch_link", (0.0, d, -THIGH_LENGTH), Y, (-2 * DEG, 150 * DEG), 4.0,
         300.0, 2.3, (cylinder((0.0, 0.0, -0.15), 0.05, 0.24, material="white", collision=True),
                      cylinder((0.0, 0.0, 0.0), 0.055, 0.11, axis="y", material="dark"))),
        ("ankle_pitch", f"{p}knee_link", (0.0, 0.0, -SHANK_LENGTH), Y, (-75 * DEG, 42 * DEG), 4.0,
         200.0, 0.4, (cylinder((0.0, 0.0, 0.0), 0.04, 0.09, axis="y", material="dark"),)),
        ("ankle_roll", f"{p}ankle_pitch_link", (0.0, 0.0, 0.0), X, lim(20 * DEG, 35 * DEG), 4.0,
         150.0, 1.4, (box((0.0, 0.0, -ANKLE_HEIGHT + 0.015), (FOOT_LENGTH, FOOT_WIDTH, 0.03),
                          material="white", collision=True),
                      box((0.0, 0.0, -0.045), (0.09, 0.08, 0.06), material="dark"))),
    ]
    for name, parent, xyz, axis, (lower, upper), velocity, effort, mass, shapes in chain:
        com = (0.0, 0.0, -0.06) if name == "ankle_roll" else None
        robot.add(Joint(f"{p}{name}", parent, f"{p}{name}_link", xyz, axis, lower, upper,
                        velocity, effort),
                  Link(f"{p}{name}_link", mass, shapes, com))
    robot.add(Joint(f"{p}sole_fixed", f"{p}ankle_roll_link", f"{p}foot",
                    (0.0, 0.0, -ANKLE_HEIGHT), kind="fixed"), Link(f"{p}foot"))


def add_arm(robot: Robot, side: str) -> None:
    """Six-DoF arm and one-DoF gripper of one side, mirrored about the sagittal plane."""
    s = 1.0 if side == "left" else -1.0

    def lim(inward: float, outward: float) -> tuple[float, float]:
        return (-inward, outward) if s > 0 else (-outward, inward)

    p = f"{side}_"
    sx, sy, sz = SHOULDER_POSITION
    chain = [
        ("shoulder_pitch", "trunk", (sx, s * sy, sz), Y, (-180 * DEG, 60 * DEG), 4.0, 80.0, 0.8,
         (cylinder((0.0, -s * 0.02, 0.0), 0.05, 0.10, axis="y", material="dark"),)),
        ("shoulder_roll", f"{p}shoulder_pitch_link", (0.0, 0.0, 0.0), X, lim(10 * DEG, 95 * DEG),
         4.0, 80.0, 0.6, (cylinder((0.0, 0.0, 0.0), 0.045, 0.09, axis="x", material="dark"),)),
        ("shoulder_yaw", f"{p}shoulder_roll_link", (0.0, 0.0, 0.0), Z, (-90 * DEG, 90 * DEG), 4.0,
         50.0, 1.6, (cylinder((0.0, 0.0, -0.125), 0.045, 0.21, material="white",
                               collision=True),)),
        ("elbow", f"{p}shoulder_yaw_link", (0.0, 0.0, -UPPER_ARM_LENGTH), Y, (-135 * DEG, 0.0),
         4.0, 50.0, 1.0, (cylinder((0.0, 0.0, -0.12), 0.04, 0.20, material="white",
                                   collision=True),
                          cylinder((0.0, 0.0, 0.0), 0.045, 0.08, axis="y", material="dark"))),
        ("wrist_yaw", f"{p}elbow_link", (0.0, 0.0, -FOREARM_LENGTH), Z, (-90 * DEG, 90 * DEG),
         4.0, 20.0, 0.3, (cylinder((0.0, 0.0, 0.0), 0.035, 0.05, material="dark"),)),
        ("wrist_pitch", f"{p}wrist_yaw_link", (0.0, 0.0, 0.0), Y, (-90 * DEG, 90 * DEG), 4.0,
         20.0, 0.4, (box((0.0, 0.0, -0.06), (0.05, 0.08, 0.10), material="white",
                         collision=True),)),
    ]
    for name, parent, xyz, axis, (lower, upper), velocity, effort, mass, shapes in chain:
        robot.add(Joint(f"{p}{name}", parent, f"{p}{name}_link", xyz, axis, lower, upper,
                        velocity, effort),
                  Link(f"{p}{name}_link", mass, shapes))
    robot.add(Joint(f"{p}gripper", f"{p}wrist_pitch_link", f"{p}gripper_link",
                    (0.03, 0.0, -0.07), Y, -30 * DEG, 60 * DEG, 2.0, 10.0),
              Link(f"{p}gripper_link", 0.2,
                   (box((0.0, 0.0, -0.04), (0.02, 0.03, 0.08), material="dark"),)))
    robot.add(Joint(f"{p}hand_fixed", f"{p}wrist_pitch_link", f"{p}hand",
                    (0.0, 0.0, -HAND_LENGTH), kind="fixed"), Link(f"{p}hand"))


def build() -> Robot:
    """The whole robot, in output order."""
    robot = Robot()
    robot.links.append(Link("waist", 9.0, (
        box((0.0, 0.0, 0.05), (0.18, 0.24, 0.12), material="white"),
        box((0.0, 0.0, 0.22), (0.14, 0.16, 0.22), material="dark"),
    ), com=(0.0, 0.0, 0.10)))
    add_leg(robot, "left")
    add_leg(robot, "right")
    robot.add(Joint("chest_yaw", "waist", "chest_yaw_link", CHEST_POSITION, Z,
                    -45 * DEG, 45 * DEG, 3.0, 200.0),
              Link("chest_yaw_link", 1.0, (cylinder((0.0, 0.0, -0.02), 0.07, 0.04,
                                                    material="dark"),)))
    robot.add(Joint("chest_pitch", "chest_yaw_link", "trunk", (0.0, 0.0, 0.0), Y,
                    -5 * DEG, 60 * DEG, 3.0, 300.0),
              Link("trunk", 16.9, (box((-0.02, 0.0, 0.16), (0.26, 0.36, 0.30), material="white",
                                       collision=True),
                                   box((-0.19, 0.0, 0.15), (0.08, 0.28, 0.26), material="dark")),
                   com=(-0.06, 0.0, 0.165)))
    robot.add(Joint("head_yaw", "trunk", "head_yaw_link", NECK_POSITION, Z,
                    -45 * DEG, 45 * DEG, 3.0, 20.0),
              Link("head_yaw_link", 0.3, (cylinder((0.0, 0.0, 0.025), 0.035, 0.05,
                                                   material="dark"),)))
    robot.add(Joint("head_pitch", "head_yaw_link", "head", (0.0, 0.0, 0.05), Y,
                    -30 * DEG, 45 * DEG, 3.0, 20.0),
              Link("head", 1.6, (box((0.01, 0.0, 0.085), (0.16, 0.16, 0.17), material="white",
                                     collision=True),
                                 box((0.09, 0.0, 0.09), (0.01, 0.12, 0.05), material="dark"))))
    add_arm(robot, "left")
    add_arm(robot, "right")
    return robot


MATERIALS = {"white": "0.9 0.9 0.92 1", "dark": "0.25 0.27 0.32 1", "grey": "0.6 0.6 0.6 1"}


def urdf(robot: Robot) -> str:
    """URDF text of the robot."""
    out = ['<?xml version="1.0"?>',
           "<!-- Generated by robots/hrp2like/generate.py; do not edit by hand. -->",
           '<robot name="hrp2like">']
    for name, rgba in MATERIALS.items():
        out.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>')
    for link in robot.links:
        if link.mass == 0.0:
            out.append(f'  <link name="{link.name}"/>')
            continue
        out.append(f'  <link name="{link.name}">')
        main = link.shapes[0]
        com = link.com if link.com is not None else main.xyz
        inertia = main.inertia(link.mass)
        out.append("    <inertial>")
        out.append(f'      <origin xyz="{vector(com)}" rpy="0 0 0"/>')
        out.append(f'      <mass value="{number(link.mass)}"/>')
        out.append(f'      <inertia ixx="{number(inertia[0, 0])}" ixy="0" ixz="0" '
                   f'iyy="{number(inertia[1, 1])}" iyz="0" izz="{number(inertia[2, 2])}"/>')
        out.append("    </inertial>")
        for shape in link.shapes:
            origin = f'<origin xyz="{vector(shape.xyz)}" rpy="{vector(shape.rpy())}"/>'
            out.append(f"    <visual>{origin}{shape.geometry_xml()}"
                       f'<material name="{shape.material}"/></visual>')
        for shape in (shape for shape in link.shapes if shape.collision):
            origin = f'<origin xyz="{vector(shape.xyz)}" rpy="{vector(shape.rpy())}"/>'
            out.append(f"    <collision>{origin}{shape.geometry_xml()}</collision>")
        out.append("  </link>")
    for joint in robot.joints:
        out.append(f'  <joint name="{joint.name}" type="{joint.kind}">')
        out.append(f'    <parent link="{joint.parent}"/>')
        out.append(f'    <child link="{joint.child}"/>')
        out.append(f'    <origin xyz="{vector(joint.xyz)}" rpy="0 0 0"/>')
        if joint.kind == "revolute":
            out.append(f'    <axis xyz="{vector(joint.axis)}"/>')
            out.append(f'    <limit lower="{number(joint.lower)}" upper="{number(joint.upper)}" '
                       f'velocity="{number(joint.velocity)}" effort="{number(joint.effort)}"/>')
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path(__file__).with_name("hrp2like.urdf"),
                        help="file to write (default: hrp2like.urdf next to this script)")
    args = parser.parse_args(argv)
    args.output.write_text(urdf(build()), encoding="utf-8")


if __name__ == "__main__":
    main()
