"""The MuJoCo model of a robot: its URDF, a free joint, the ground, sole boxes and joint servos.

Built with :class:`mujoco.MjSpec` from the robot's URDF (MuJoCo's URDF importer; meshes dropped,
``fusestatic`` off so that every URDF link keeps its body). The URDF's collision geometry is kept
for display only (it never collides): the contact geometry is one box per sole, of the sole
rectangle of ``robot.toml`` (``[feet] length, width``), its bottom face on the sole frame, against
a ground plane, with the friction of :class:`~mpcwalk.sim.params.SimulationParameters`. Every
joint gets a servo actuator

.. math::

    \\tau = \\mathrm{clamp}\\big(k_p (q^{cmd} - q) + k_v (\\dot q^{cmd} - \\dot q) + \\tau^{ff},
    \\; -\\tau_{max}, \\tau_{max}\\big),

written as MuJoCo's affine actuator ``gain * ctrl + bias`` with ``gain = k_p``, ``bias = -k_p q -
k_v \\dot q`` and ``ctrl = q^{cmd} + (k_v \\dot q^{cmd} + \\tau^{ff}) / k_p``, so the clamp to the
URDF's effort limit is MuJoCo's ``forcerange``. The integrator is ``implicitfast`` (the servo
damping is integrated implicitly).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import optional as _optional
from ..body.robots import RobotDescription
from ..errors import MissingDependency
from ..steps.footsteps import Side
from .params import Disturbances, SimulationParameters
from .servo import JointServos, joint_servos

#: Thickness of the sole contact boxes [m].
SOLE_THICKNESS = 0.01


def mujoco_module() -> Any:
    """``mujoco``, or :class:`MissingDependency` naming the ``sim`` extra."""
    return _optional.import_optional("mujoco", "mujoco", "sim")


@dataclass
class SimModel:
    """A compiled MuJoCo model and where things are in it.

    Attributes:
        model: The :class:`mujoco.MjModel`.
        joint_names: Actuated joints, in the order of the planner's configuration ``q[7:]``.
        qpos_index: ``(n,)`` address in ``qpos`` of every joint of ``joint_names``.
        dof_index: ``(n,)`` address in ``qvel`` of every joint.
        actuator_index: ``(n,)`` actuator of every joint.
        servos: The gains, in the order of ``joint_names``.
        sole_geoms: Geom id of the left and right sole boxes.
        sole_sites: Site id of the left and right sole frames.
        root_body: Body id of the robot's root (the free joint's body).
        trunk_body: Body id of the trunk (pushes act at its CoM).
        total_mass: Mass of the simulated robot [kg].
    """

    model: Any
    joint_names: tuple[str, ...]
    qpos_index: np.ndarray
    dof_index: np.ndarray
    actuator_index: np.ndarray
    servos: JointServos
    sole_geoms: tuple[int, int]
    sole_sites: tuple[int, int]
    root_body: int
    trunk_body: int
    total_mass: float

    def qpos_from_configuration(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo ``qpos`` of a pinocchio configuration (quaternion x y z w -> w x y z)."""
        qpos = np.zeros(self.model.nq)
        qpos[:3] = q[:3]
        qpos[3:7] = [q[6], q[3], q[4], q[5]]
        qpos[self.qpos_index] = q[7:]
        return qpos

    def configuration_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio configuration of a MuJoCo ``qpos``."""
        q = np.empty(7 + len(self.joint_names))
        q[:3] = qpos[:3]
        q[3:7] = [qpos[4], qpos[5], qpos[6], qpos[3]]
        q[7:] = qpos[self.qpos_index]
        return q


def _body_of(spec: Any, name: str) -> Any:
    body = spec.body(name)
    if body is None:
        raise MissingDependency(f"body {name!r} in the MuJoCo model", "sim")
    return body


def build_model(description: RobotDescription, joint_names: tuple[str, ...],
                sim: SimulationParameters | None = None,
                disturbances: Disturbances | None = None) -> SimModel:
    """Compile the MuJoCo model of a robot.

    Args:
        description: Robot description (URDF, soles, trunk, servo groups).
        joint_names: Actuated joints in the planner's order (``q[7:]``).
        sim: Physics settings (timestep, friction).
        disturbances: Trunk mass scale and CoM offset applied to the model.

    Returns:
        The model and its index tables.
    """
    mujoco = mujoco_module()
    sim = sim or SimulationParameters()
    disturbances = disturbances or Disturbances()
    spec = mujoco.MjSpec.from_file(str(description.urdf_path))
    spec.compiler.fusestatic = False
    spec.compiler.discardvisual = False
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(geom)
        else:
            geom.contype, geom.conaffinity = 0, 0
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    spec.option.timestep = sim.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    root = spec.worldbody.first_body()
    root.add_freejoint()
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0],
                            contype=0, conaffinity=1, friction=[sim.friction, 0.005, 0.0001],
                            solref=[sim.contact_time_constant, 1.0],
                            rgba=[0.8, 0.8, 0.8, 1.0])
    half = [0.5 * description.foot_length, 0.5 * description.foot_width, 0.5 * SOLE_THICKNESS]
    for side in Side:
        ankle = _body_of(spec, description.ankle_frame(side))
        offset = description.sole_offset(side)
        ankle.add_site(name=f"{side.value}_sole", pos=offset)
        ankle.add_geom(name=f"{side.value}_sole", type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
                       pos=offset + [0.0, 0.0, half[2]], contype=1, conaffinity=0, condim=3,
                       friction=[sim.friction, 0.005, 0.0001], rgba=[0.2, 0.2, 0.2, 1.0],
                       solref=[sim.contact_time_constant, 1.0])
    trunk = _body_of(spec, description.trunk_frame)
    if disturbances.trunk_mass_scale != 1.0:
        trunk.mass = trunk.mass * disturbances.trunk_mass_scale
        trunk.inertia = np.asarray(trunk.inertia) * disturbances.trunk_mass_scale
    if any(disturbances.trunk_com_offset):
        trunk.ipos = np.asarray(trunk.ipos) + np.asarray(disturbances.trunk_com_offset)
    # URDF torque limits before the actuators are added.
    limits = {}
    for joint in spec.joints:
        if joint.name in joint_names:
            limits[joint.name] = float(joint.actfrcrange[1]) if joint.actfrclimited else 0.0
    servos = joint_servos(description, joint_names, [limits.get(n, 0.0) for n in joint_names])
    for i, name in enumerate(joint_names):
        joint = spec.joint(name)
        joint.armature = float(joint.armature) + float(servos.armature[i])
        joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        kp, kv, effort = float(servos.kp[i]), float(servos.kv[i]), float(servos.effort[i])
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        actuator.gainprm[0] = kp
        actuator.biasprm[0:3] = [0.0, -kp, -kv]
        if np.isfinite(effort):
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-effort, effort]
    model = spec.compile()
    joint_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joint_names]
    return SimModel(
        model=model, joint_names=tuple(joint_names),
        qpos_index=np.array([model.jnt_qposadr[j] for j in joint_ids]),
        dof_index=np.array([model.jnt_dofadr[j] for j in joint_ids]),
        actuator_index=np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
                                 for n in joint_names]),
        servos=servos,
        sole_geoms=tuple(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{s.value}_sole")
                         for s in Side),
        sole_sites=tuple(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{s.value}_sole")
                         for s in Side),
        root_body=1,
        trunk_body=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, description.trunk_frame),
        total_mass=float(model.body_subtreemass[0]),
    )
