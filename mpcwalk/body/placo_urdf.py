"""The robot's URDF as placo's ``HumanoidRobot`` wants it (its frame names, no meshes)."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree

import numpy as np

from ..steps.footsteps import Side
from .robots import RobotDescription


def placo_urdf(description: RobotDescription, strip_meshes: bool = True) -> str:
    """URDF text that placo's ``HumanoidRobot`` can load for this robot.

    placo looks for frames named ``left_foot``, ``right_foot`` and ``trunk``: when the robot's
    frames have other names, fixed massless links with those names are added (the soles at
    :meth:`RobotDescription.sole_offset` of the ankle bodies, ``trunk`` on the torso body). With
    ``strip_meshes``, ``<visual>`` and ``<collision>`` elements that use meshes are removed so that
    no mesh file is needed. Load it with ``placo.HumanoidRobot("", flags, text)``.

    Args:
        description: Robot description.
        strip_meshes: Remove the mesh geometries.

    Returns:
        The URDF text.
    """
    tree = ElementTree.parse(description.urdf_path)
    robot = tree.getroot()
    links = {link.get("name") for link in robot.findall("link")}
    if strip_meshes:
        for link in robot.findall("link"):
            for tag in ("visual", "collision"):
                for element in link.findall(tag):
                    if element.find("geometry/mesh") is not None:
                        link.remove(element)
    joints = {joint.get("child"): joint for joint in robot.findall("joint")}

    def add_fixed(name: str, parent: str, xyz: np.ndarray) -> None:
        ElementTree.SubElement(robot, "link", name=name)
        joint = ElementTree.SubElement(robot, "joint", name=f"{name}_mpcwalk_fixed", type="fixed")
        ElementTree.SubElement(joint, "parent", link=parent)
        ElementTree.SubElement(joint, "child", link=name)
        ElementTree.SubElement(joint, "origin", xyz=" ".join(repr(float(v)) for v in xyz),
                               rpy="0 0 0")

    for side in Side:
        wanted, sole = f"{side.value}_foot", description.foot_frame(side)
        if wanted in links:
            continue
        if sole in links and sole in joints:  # the sole is a link: attach to it
            add_fixed(wanted, sole, np.zeros(3))
        else:
            add_fixed(wanted, description.ankle_frame(side), description.sole_offset(side))
    if "trunk" not in links:
        add_fixed("trunk", description.trunk_frame, np.zeros(3))
    return ElementTree.tostring(robot, encoding="unicode")
