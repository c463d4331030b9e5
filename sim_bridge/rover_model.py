"""Build the MuJoCo model of the rover from the one robot description (URDF).

:func:`build_rover_model` loads ``RobotDescription.urdf_xml`` with
``mujoco.MjSpec.from_string`` (no second copy of geometry or inertia) and adds
what MuJoCo needs and the URDF cannot say:

* a free joint on ``base_link`` (added before compiling, otherwise the root
  is welded to the world);
* a ground plane with contact priority, so the terrain alone sets friction
  and contact softness;
* contact filtering: robot geoms (contype 2, conaffinity 1) touch only the
  ground (contype 1, conaffinity 2), never each other; in addition every
  wheel is explicitly excluded from the chassis and from its steering link;
* sites: ``base_link`` (platform frame, with an IMU: accelerometer and gyro)
  and ``j2n6s300_end_effector`` (tool frame);
* fourteen actuators of MuJoCo's *general* type with unit gain, whose bias
  terms the plant switches at run time (steering: position loop; drives:
  torque or rate loop; arm: torque or safe hold); each with the effort limit
  of its joint from the URDF as ``forcerange``;
* options: implicitfast integrator, elliptic friction cones, impratio 10,
  physics time step from the plant configuration.

MuJoCo has no joint velocity limit; the URDF's velocity limits are enforced
on the commands by the plant (steering rate limit, wheel rate limit) and are
not enforced on the arm (documented in docs/simulation.md).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from rover_wbc.description import STEERING_LINKS, WHEEL_LINKS, RobotDescription
from rover_wbc.exceptions import ConfigError, read_only
from rover_wbc.names import (
    ALL_JOINTS,
    ARM_JOINTS,
    BASE_FRAME,
    EE_FRAME,
    STEER_JOINTS,
)
from sim_bridge.plant_config import PlantConfig

FREE_JOINT = 'base_free'
"""Name of the free joint added on ``base_link``."""
GROUND_GEOM = 'ground'
"""Name of the ground plane geom."""
BASE_SITE = 'base_site'
"""Site at the ``base_link`` origin (IMU)."""
EE_SITE = 'ee_site'
"""Site at the tool frame ``j2n6s300_end_effector``."""
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
GROUND_CONTYPE, GROUND_CONAFFINITY = 1, 2


@dataclasses.dataclass(frozen=True)
class RoverModel:
    """A compiled MuJoCo rover model and the indices the plant needs.

    Attributes:
        model: The compiled ``mujoco.MjModel`` (owned by the plant; do not
            change it outside :class:`~sim_bridge.rover_plant.RoverPlant`).
        description: The robot description it was built from.
        qpos_adr: qpos address of each joint of ``ALL_JOINTS``, shape (14,).
        dof_adr: qvel/dof address of each joint of ``ALL_JOINTS``, shape (14,).
        actuator_ids: Actuator of each joint of ``ALL_JOINTS``, shape (14,).
        effort_limit: Effort limit of each joint (URDF ``effort``), Nm, shape (14,).
        base_body: Body id of ``base_link``.
        ee_body: Body id of ``j2n6s300_end_effector``.
        wheel_bodies: Body ids of the four wheels (fl, fr, rl, rr), shape (4,).
        ground_geom: Geom id of the ground plane.
        geom_wheel: For each geom the wheel index 0..3 it belongs to, or −1, shape (ngeom,).
        base_site: Site id at ``base_link``.
        ee_site: Site id at the tool frame.
        imu_accel_adr: sensordata address of the base accelerometer (3 values).
        imu_gyro_adr: sensordata address of the base gyro (3 values).
        steering_inertia: Steering-axis inertia at qpos0 (MuJoCo dof_M0), kg·m², shape (4,).
    """

    model: mujoco.MjModel
    description: RobotDescription
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    effort_limit: np.ndarray
    base_body: int
    ee_body: int
    wheel_bodies: np.ndarray
    ground_geom: int
    geom_wheel: np.ndarray
    base_site: int
    ee_site: int
    imu_accel_adr: int
    imu_gyro_adr: int
    steering_inertia: np.ndarray

    @property
    def steer_dofs(self) -> np.ndarray:
        """Dof addresses of the steering joints, shape (4,)."""
        return self.dof_adr[:4]

    @property
    def drive_dofs(self) -> np.ndarray:
        """Dof addresses of the drive joints, shape (4,)."""
        return self.dof_adr[4:8]

    @property
    def arm_dofs(self) -> np.ndarray:
        """Dof addresses of the arm joints, shape (6,)."""
        return self.dof_adr[8:14]

    @property
    def total_mass(self) -> float:
        """Total mass of the rover, kg."""
        return float(self.model.body_mass.sum())


def build_spec(description: RobotDescription, config: PlantConfig) -> mujoco.MjSpec:
    """Return the (uncompiled) MuJoCo spec of the rover; see the module docstring.

    Args:
        description: The robot description whose URDF is loaded.
        config: Physics time step and arm armature are taken from it.

    Raises:
        ConfigError: If the URDF lacks a joint or link of :mod:`rover_wbc.names`.
    """
    spec = mujoco.MjSpec.from_string(description.urdf_xml)
    spec.compiler.degree = False
    spec.modelname = 'rover_wbc_sim'
    opt = spec.option
    opt.timestep = config.physics_timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0

    base = spec.body(BASE_FRAME)
    ee = spec.body(EE_FRAME)
    if base is None or ee is None:
        raise ConfigError(f'robot description: URDF lacks link {BASE_FRAME!r} or {EE_FRAME!r}')
    base.add_freejoint(name=FREE_JOINT)
    base.add_site(name=BASE_SITE, size=[0.02, 0.02, 0.02])
    ee.add_site(name=EE_SITE, size=[0.01, 0.01, 0.01])

    for body in list(spec.bodies)[1:]:
        for geom in body.geoms:
            if geom.contype or geom.conaffinity:
                geom.contype = ROBOT_CONTYPE
                geom.conaffinity = ROBOT_CONAFFINITY
    terrain = config.terrain
    spec.worldbody.add_geom(
        name=GROUND_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        contype=GROUND_CONTYPE,
        conaffinity=GROUND_CONAFFINITY,
        priority=1,
        friction=[terrain.friction, 0.005, 0.0001],
        solref=[terrain.contact_timeconst, terrain.contact_dampratio],
        rgba=[0.45, 0.42, 0.38, 1.0],
    )
    for wheel, steering in zip(WHEEL_LINKS, STEERING_LINKS, strict=True):
        spec.add_exclude(bodyname1=BASE_FRAME, bodyname2=wheel)
        spec.add_exclude(bodyname1=steering, bodyname2=wheel)

    for name in ALL_JOINTS:
        joint = spec.joint(name)
        if joint is None:
            raise ConfigError(f'robot description: URDF lacks joint {name!r}')
        limit = float(joint.actfrcrange[1])
        if not limit > 0.0:
            raise ConfigError(f'robot description: joint {name!r} has no effort limit')
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_motor()
        actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator.forcerange = [-limit, limit]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    for name, armature in zip(ARM_JOINTS, config.arm_armature, strict=True):
        spec.joint(name).armature = armature
    for name in STEER_JOINTS:
        spec.joint(name).armature = config.steering_armature

    spec.add_sensor(
        name='imu_accel',
        type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=BASE_SITE,
    )
    spec.add_sensor(
        name='imu_gyro',
        type=mujoco.mjtSensor.mjSENS_GYRO,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=BASE_SITE,
    )
    return spec


def build_rover_model(
    description: RobotDescription | None = None, config: PlantConfig | None = None
) -> RoverModel:
    """Compile the rover's MuJoCo model and collect its indices.

    Args:
        description: Robot description; default ``RobotDescription.default()``.
        config: Plant configuration; default ``PlantConfig()``.

    Raises:
        ConfigError: If the description is unusable (missing joints, limits).
    """
    description = RobotDescription.default() if description is None else description
    config = PlantConfig() if config is None else config
    if not isinstance(description, RobotDescription):
        raise ConfigError(
            f'description: expected a RobotDescription, got {type(description).__name__}'
        )
    spec = build_spec(description, config)
    model = spec.compile()

    def joint_id(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def body_id(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    jids = [joint_id(n) for n in ALL_JOINTS]
    qpos_adr = np.array([model.jnt_qposadr[j] for j in jids], dtype=np.intp)
    dof_adr = np.array([model.jnt_dofadr[j] for j in jids], dtype=np.intp)
    actuator_ids = np.array(
        [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in ALL_JOINTS],
        dtype=np.intp,
    )
    effort = np.array([model.actuator_forcerange[a, 1] for a in actuator_ids])
    wheel_bodies = np.array([body_id(n) for n in WHEEL_LINKS], dtype=np.intp)
    geom_wheel = np.full(model.ngeom, -1, dtype=np.intp)
    for i, b in enumerate(wheel_bodies):
        geom_wheel[model.geom_bodyid == b] = i
    accel = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, 'imu_accel')
    gyro = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, 'imu_gyro')
    steer_inertia = np.array([model.dof_M0[d] for d in dof_adr[:4]])
    if not np.all(steer_inertia > 0.0):
        raise ConfigError(f'robot model: invalid steering-axis inertia {steer_inertia}')
    # Sanity: every joint of the names module is a hinge with one dof.
    for name, j in zip(ALL_JOINTS, jids, strict=True):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ConfigError(f'robot model: joint {name!r} is not a hinge')
    return RoverModel(
        model=model,
        description=description,
        qpos_adr=read_only(qpos_adr),
        dof_adr=read_only(dof_adr),
        actuator_ids=read_only(actuator_ids),
        effort_limit=read_only(effort),
        base_body=body_id(BASE_FRAME),
        ee_body=body_id(EE_FRAME),
        wheel_bodies=read_only(wheel_bodies),
        ground_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, GROUND_GEOM),
        geom_wheel=read_only(geom_wheel),
        base_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, BASE_SITE),
        ee_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, EE_SITE),
        imu_accel_adr=int(model.sensor_adr[accel]),
        imu_gyro_adr=int(model.sensor_adr[gyro]),
        steering_inertia=read_only(steer_inertia),
    )
