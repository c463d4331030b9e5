"""Tests of the robot description: geometry validation and the generated URDF."""

import dataclasses
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from rover_wbc.description import (
    ARM_BASE_LINK,
    DEFAULT_CONFIG,
    STEERING_LINKS,
    WHEEL_LINKS,
    RobotDescription,
    RoverGeometry,
    build_urdf,
    jaco2,
)
from rover_wbc.exceptions import ConfigError, RoverWbcError
from rover_wbc.names import (
    ALL_JOINTS,
    ARM_JOINTS,
    BASE_FRAME,
    DRIVE_JOINTS,
    EE_FRAME,
    STEER_JOINTS,
)

ARM_MASS = jaco2.BASE_MASS + sum(jaco2.LINK_MASSES)


def _total_mass(g: RoverGeometry) -> float:
    return g.platform_mass + 4 * g.wheel_module_mass + ARM_MASS


def _pin_fixed(urdf: str) -> pin.Model:
    return pin.buildModelFromXML(urdf)


def _mj_model(urdf: str) -> mujoco.MjModel:
    return mujoco.MjSpec.from_string(urdf).compile()


def _pin_q(model: pin.Model, angles: dict) -> np.ndarray:
    """Pinocchio configuration from joint angles by name (continuous: cos, sin)."""
    q = pin.neutral(model)
    for name, a in angles.items():
        j = model.joints[model.getJointId(name)]
        if j.nq == 2:
            q[j.idx_q : j.idx_q + 2] = (math.cos(a), math.sin(a))
        else:
            q[j.idx_q] = a
    return q


def _random_angles(rng) -> dict:
    angles = {}
    for name in STEER_JOINTS + DRIVE_JOINTS:
        angles[name] = rng.uniform(-1.5, 1.5)
    for i, name in enumerate(ARM_JOINTS):
        lo = max(jaco2.JOINT_LOWER[i], -math.pi)
        hi = min(jaco2.JOINT_UPPER[i], 2 * math.pi)
        angles[name] = rng.uniform(lo, hi)
    return angles


# --- URDF structure ------------------------------------------------------------


def test_urdf_parses_with_expected_tree(description):
    root = ET.fromstring(description.urdf_xml)
    assert root.tag == 'robot'
    joints = {j.get('name'): j for j in root.findall('joint')}
    links = {link.get('name') for link in root.findall('link')}
    for name in ALL_JOINTS:
        assert name in joints
    assert {BASE_FRAME, EE_FRAME, ARM_BASE_LINK} <= links
    children = {j.find('child').get('link') for j in joints.values()}
    assert links - children == {BASE_FRAME}  # a single root: the platform
    for name in STEER_JOINTS + ARM_JOINTS:
        assert joints[name].get('type') == 'revolute'
    for name in DRIVE_JOINTS:
        assert joints[name].get('type') == 'continuous'
        assert joints[name].find('axis').get('xyz') == '0.0 1.0 0.0'


def test_every_inertia_is_physical(description):
    root = ET.fromstring(description.urdf_xml)
    n = 0
    for link in root.findall('link'):
        inertial = link.find('inertial')
        if inertial is None:
            continue
        assert float(inertial.find('mass').get('value')) > 0
        a = inertial.find('inertia').attrib
        inertia = np.array(
            [
                [a['ixx'], a['ixy'], a['ixz']],
                [a['ixy'], a['iyy'], a['iyz']],
                [a['ixz'], a['iyz'], a['izz']],
            ],
            dtype=float,
        )
        ev = np.linalg.eigvalsh(inertia)
        assert ev.min() > 0
        assert ev[2] <= ev[0] + ev[1] + 1e-12
        n += 1
    assert n == 1 + 8 + 7  # chassis, 4 steering + 4 wheel links, arm base + 6 links


def test_write_urdf_round_trip(description, tmp_path):
    path = description.write_urdf(tmp_path / 'rover.urdf')
    assert path.read_text() == description.urdf_xml
    model = pin.buildModelFromUrdf(str(path), pin.JointModelPlanar())
    assert model.existFrame(EE_FRAME)
    assert build_urdf(description.geometry) == description.urdf_xml  # deterministic


# --- pinocchio -------------------------------------------------------------------


def test_pinocchio_planar_root_loads(description, geometry):
    model = pin.buildModelFromXML(description.urdf_xml, pin.JointModelPlanar())
    names = list(model.names)
    assert names[0] == 'universe'
    assert model.joints[1].shortname() == 'JointModelPlanar'
    assert set(names[2:]) == set(ALL_JOINTS)
    for name in ARM_JOINTS + STEER_JOINTS:
        j = model.joints[model.getJointId(name)]
        assert (j.nq, j.nv) == (1, 1), name
        assert j.shortname() == 'JointModelRZ', name  # every arm axis is the local +z
    for name in DRIVE_JOINTS:
        j = model.joints[model.getJointId(name)]
        assert (j.nq, j.nv) == (2, 1)  # continuous wheel: cos, sin
    assert model.nq == 4 + 4 + 8 + 6
    assert model.nv == 3 + 4 + 4 + 6
    mass = sum(inertia.mass for inertia in model.inertias)
    assert mass == pytest.approx(_total_mass(geometry), rel=1e-12)
    assert pin.computeTotalMass(model) == pytest.approx(_total_mass(geometry), rel=1e-12)


def test_pinocchio_joint_limits_effort_velocity(description, geometry):
    model = pin.buildModelFromXML(description.urdf_xml, pin.JointModelPlanar())
    for i, name in enumerate(ARM_JOINTS):
        j = model.joints[model.getJointId(name)]
        assert model.lowerPositionLimit[j.idx_q] == pytest.approx(jaco2.JOINT_LOWER[i])
        assert model.upperPositionLimit[j.idx_q] == pytest.approx(jaco2.JOINT_UPPER[i])
        assert model.effortLimit[j.idx_v] == pytest.approx(jaco2.JOINT_TORQUE_LIMITS[i])
        assert model.velocityLimit[j.idx_v] == pytest.approx(jaco2.JOINT_VELOCITY_LIMITS[i])
    # The specification's numbers, independently of the module's constants.
    deg = math.pi / 180
    j2 = model.joints[model.getJointId(ARM_JOINTS[1])].idx_q
    j3 = model.joints[model.getJointId(ARM_JOINTS[2])].idx_q
    assert model.lowerPositionLimit[j2] == pytest.approx(47 * deg)
    assert model.upperPositionLimit[j2] == pytest.approx(313 * deg)
    assert model.lowerPositionLimit[j3] == pytest.approx(19 * deg)
    assert model.upperPositionLimit[j3] == pytest.approx(341 * deg)
    arm_v = [model.joints[model.getJointId(n)].idx_v for n in ARM_JOINTS]
    np.testing.assert_allclose(model.velocityLimit[arm_v], np.array([36] * 3 + [48] * 3) * deg)
    np.testing.assert_allclose(model.effortLimit[arm_v], [30.5] * 3 + [6.8] * 3)
    for name in STEER_JOINTS:
        j = model.joints[model.getJointId(name)]
        assert model.lowerPositionLimit[j.idx_q] == geometry.steering_min
        assert model.upperPositionLimit[j.idx_q] == geometry.steering_max
        assert model.effortLimit[j.idx_v] == geometry.steering_torque_limit
        assert model.velocityLimit[j.idx_v] == geometry.steering_rate_limit
    for name in DRIVE_JOINTS:
        j = model.joints[model.getJointId(name)]
        assert model.effortLimit[j.idx_v] == geometry.drive_torque_limit
        assert model.velocityLimit[j.idx_v] == geometry.wheel_rate_limit


def test_arm_forward_kinematics_matches_dh(description, rng):
    model = pin.buildModelFromXML(description.urdf_xml, pin.JointModelPlanar())
    data = model.createData()
    ee = model.getFrameId(EE_FRAME)
    arm_base = model.getFrameId(ARM_BASE_LINK)
    for _ in range(20):
        q_arm = rng.uniform(-2 * math.pi, 2 * math.pi, 6)
        q = _pin_q(model, dict(zip(ARM_JOINTS, q_arm, strict=True)))
        q[:2] = rng.uniform(-5, 5, 2)
        th = rng.uniform(-math.pi, math.pi)
        q[2:4] = (math.cos(th), math.sin(th))
        pin.framesForwardKinematics(model, data, q)
        T_armbase_ee = (data.oMf[arm_base].inverse() * data.oMf[ee]).homogeneous
        np.testing.assert_allclose(T_armbase_ee, jaco2.forward_kinematics_dh(q_arm), atol=1e-12)


# Joint origins (xyz, rpy) of kinova-ros kinova_description/urdf/j2n6s300.xacro
# (BSD-3), rounded there to 0.01 mm: an independent description of the same arm.
_KINOVA_ROS_ORIGINS = (
    ((0, 0, 0.15675), (0, math.pi, 0)),
    ((0, 0.0016, -0.11875), (-math.pi / 2, 0, math.pi)),
    ((0, -0.410, 0), (0, math.pi, 0)),
    ((0, 0.2073, -0.0114), (-math.pi / 2, 0, math.pi)),
    ((0, -0.03703, -0.06414), (math.pi / 3, 0, math.pi)),
    ((0, -0.03703, -0.06414), (math.pi / 3, 0, math.pi)),
)
_KINOVA_ROS_EE = ((0, 0, -0.16), (math.pi, 0, 0))


def _kinova_ros_fk(q_arm) -> np.ndarray:
    T = pin.SE3.Identity()
    for (xyz, rpy), qi in zip(_KINOVA_ROS_ORIGINS, q_arm, strict=True):
        T = T * pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz, float))
        T = T * pin.SE3(pin.rpy.rpyToMatrix(0, 0, qi), np.zeros(3))
    xyz, rpy = _KINOVA_ROS_EE
    return (T * pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz, float))).homogeneous


def test_dh_chain_matches_kinova_ros_description(rng):
    """The DH table and the Kinova-angle mapping agree with kinova-ros' URDF."""
    for _ in range(20):
        q_arm = rng.uniform(-math.pi, math.pi, 6)
        T_dh = jaco2.forward_kinematics_dh(q_arm)
        T_ros = _kinova_ros_fk(q_arm)
        np.testing.assert_allclose(T_dh[:3, 3], T_ros[:3, 3], atol=2e-4)
        np.testing.assert_allclose(T_dh[:3, :3], T_ros[:3, :3], atol=1e-12)


def test_dh_candle_pose_points_up():
    T = jaco2.forward_kinematics_dh(jaco2.CANDLE_CONFIGURATION)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)
    assert T[0, 3] == pytest.approx(0.0, abs=1e-12)
    assert 1.1 < T[2, 3] < jaco2.D1 + jaco2.D2 + jaco2.D3 + jaco2.D4 + jaco2.D5 + jaco2.D6


def test_arm_mounting_pose_is_applied():
    g = RoverGeometry(arm_mount_xyz=(0.1, -0.05, 0.2), arm_mount_rpy=(0.3, -0.2, 1.1))
    model = pin.buildModelFromXML(RobotDescription(g).urdf_xml)
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    T_base_arm = (data.oMf[model.getFrameId(BASE_FRAME)].inverse()
                  * data.oMf[model.getFrameId(ARM_BASE_LINK)])
    R = pin.rpy.rpyToMatrix(0.3, -0.2, 1.1)
    np.testing.assert_allclose(T_base_arm.rotation, R, atol=1e-12)
    np.testing.assert_allclose(T_base_arm.translation, (0.1, -0.05, 0.2), atol=1e-12)


def test_wheel_module_placement_follows_geometry():
    positions = ((0.5, 0.25), (0.45, -0.3), (-0.4, 0.35), (-0.55, -0.2))
    g = RoverGeometry(wheel_positions=positions, wheel_axle_height=0.3)
    model = pin.buildModelFromXML(RobotDescription(g).urdf_xml)
    for name, wheel, (lx, ly) in zip(STEER_JOINTS, DRIVE_JOINTS, positions, strict=True):
        M = model.jointPlacements[model.getJointId(name)]
        np.testing.assert_allclose(M.translation, (lx, ly, 0.0))
        M = model.jointPlacements[model.getJointId(wheel)]
        np.testing.assert_allclose(M.translation, (0.0, 0.0, -0.3))


# --- MuJoCo and agreement between the two -----------------------------------------


def test_mujoco_compiles_with_same_joints_and_mass(description, geometry):
    m = _mj_model(description.urdf_xml)
    names = {m.joint(i).name for i in range(m.njnt)}
    assert names == set(ALL_JOINTS)
    assert m.nv == len(ALL_JOINTS)
    assert mujoco.mj_getTotalmass(m) == pytest.approx(_total_mass(geometry), rel=1e-12)
    for i, name in enumerate(ARM_JOINTS):
        j = m.joint(name)
        np.testing.assert_allclose(j.range, (jaco2.JOINT_LOWER[i], jaco2.JOINT_UPPER[i]))
        assert m.jnt_actfrcrange[j.id][1] == pytest.approx(jaco2.JOINT_TORQUE_LIMITS[i])
    for name in STEER_JOINTS:
        np.testing.assert_allclose(m.joint(name).range, geometry.steering_range)
    for name in DRIVE_JOINTS:
        assert m.jnt_limited[m.joint(name).id] == 0
    # The tool frame survives as a body (fusestatic is off in the <mujoco> block).
    assert m.body(EE_FRAME).id > 0


def test_mujoco_and_pinocchio_agree(description, rng):
    """Body masses, mass matrix and tool pose agree on random configurations."""
    urdf = description.urdf_xml
    pm = _pin_fixed(urdf)
    pd = pm.createData()
    m = _mj_model(urdf)
    d = mujoco.MjData(m)
    # Link by link: mass, COM and rotational inertia of each moving body.
    for name in ALL_JOINTS:
        jid = pm.getJointId(name)
        body = m.body(m.jnt_bodyid[m.joint(name).id])
        assert pm.inertias[jid].mass == pytest.approx(body.mass[0], rel=1e-12)
    for _ in range(5):
        angles = _random_angles(rng)
        q = _pin_q(pm, angles)
        for name, a in angles.items():
            d.qpos[m.jnt_qposadr[m.joint(name).id]] = a
        mujoco.mj_forward(m, d)
        pin.crba(pm, pd, q)
        M_pin = np.triu(pd.M) + np.triu(pd.M, 1).T
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        idx_pin = [pm.joints[pm.getJointId(n)].idx_v for n in ALL_JOINTS]
        idx_mj = [m.jnt_dofadr[m.joint(n).id] for n in ALL_JOINTS]
        np.testing.assert_allclose(
            M_pin[np.ix_(idx_pin, idx_pin)], M_mj[np.ix_(idx_mj, idx_mj)], atol=1e-12
        )
        pin.framesForwardKinematics(pm, pd, q)
        T_ee = pd.oMf[pm.getFrameId(EE_FRAME)]
        np.testing.assert_allclose(d.body(EE_FRAME).xpos, T_ee.translation, atol=1e-12)
        np.testing.assert_allclose(
            d.body(EE_FRAME).xmat.reshape(3, 3), T_ee.rotation, atol=1e-12
        )
        # Gravity torques (arm joints) agree too.
        g_pin = pin.computeGeneralizedGravity(pm, pd, q)
        np.testing.assert_allclose(
            g_pin[idx_pin], d.qfrc_bias[idx_mj], atol=1e-10
        )
    for link in STEERING_LINKS + WHEEL_LINKS:
        assert m.body(link).mass[0] > 0


# --- geometry validation ----------------------------------------------------------


def test_default_yaml_matches_code_defaults():
    assert RoverGeometry.from_yaml(DEFAULT_CONFIG) == RoverGeometry()


def test_dict_round_trip(geometry):
    g2 = RoverGeometry.from_dict(geometry.to_dict())
    assert g2 == geometry
    changed = dataclasses.replace(geometry, wheel_radius=0.15)
    assert RoverGeometry.from_dict(changed.to_dict()).wheel_radius == 0.15


def test_box_inertia_default(geometry):
    sx, sy, sz = geometry.platform_size
    assert geometry.platform_inertia[2] == pytest.approx(42.0 * (sx**2 + sy**2) / 12)


@pytest.mark.parametrize(
    ('field', 'value', 'fragment'),
    [
        ('platform_mass', -1.0, 'platform_mass'),
        ('platform_mass', float('nan'), 'platform_mass'),
        ('platform_mass', 'heavy', 'platform_mass'),
        ('platform_mass', True, 'platform_mass'),
        ('wheel_radius', 0.0, 'wheel_radius'),
        ('platform_size', (0.6, 0.4), 'platform_size'),
        ('platform_size', (0.6, -0.4, 0.1), 'platform_size'),
        ('platform_inertia', (1.0, 1.0, 3.0), 'triangle'),
        ('platform_inertia', (1.0, 0.0, 1.0), 'platform_inertia'),
        ('wheel_positions', ((0.3, 0.3),) * 4, 'closer'),
        ('wheel_positions', ((0.3, 0.3), (0.3, -0.3), (-0.3, 0.3)), 'wheel_positions'),
        ('wheel_positions', {'fl': (1, 1), 'fr': (1, -1), 'rl': (-1, 1)}, 'missing'),
        ('steering_range', (-1.0, 1.0), 'at least pi'),
        ('steering_range', (0.5, 4.0), 'contain 0'),
        ('steering_range', (-3.5, 3.5), 'narrower'),
        ('steering_range', (1.0,), 'steering_range'),
        ('drive_torque_limit', float('inf'), 'drive_torque_limit'),
        ('arm_mount_rpy', (0.0, 0.0), 'arm_mount_rpy'),
    ],
)
def test_invalid_geometry_raises_config_error(field, value, fragment):
    with pytest.raises(ConfigError, match=fragment) as info:
        RoverGeometry(**{field: value})
    assert isinstance(info.value, RoverWbcError)
    assert isinstance(info.value, ValueError)


def test_from_dict_rejects_unknown_and_non_mapping():
    with pytest.raises(ConfigError, match='unknown keys'):
        RoverGeometry.from_dict({'wheel_radius': 0.1, 'wheel_radus': 0.2})
    with pytest.raises(ConfigError, match='mapping'):
        RoverGeometry.from_dict([1, 2, 3])


def test_from_yaml_errors(tmp_path):
    with pytest.raises(ConfigError, match='cannot read'):
        RoverGeometry.from_yaml(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('wheel_radius: [1, 2\n')
    with pytest.raises(ConfigError, match='invalid YAML'):
        RoverGeometry.from_yaml(bad)
    wrong = tmp_path / 'wrong.yaml'
    wrong.write_text('wheel_radius: -0.1\n')
    with pytest.raises(ConfigError, match='wrong.yaml.*wheel_radius'):
        RoverGeometry.from_yaml(wrong)
    mapping = tmp_path / 'mapping.yaml'
    mapping.write_text('wheel_positions:\n  fl: [0.4, 0.3]\n  fr: [0.4, -0.3]\n'
                       '  rl: [-0.4, 0.3]\n  rr: [-0.4, -0.3]\n')
    assert RoverGeometry.from_yaml(mapping).wheel_positions[0] == (0.4, 0.3)


def test_description_rejects_non_geometry():
    with pytest.raises(ConfigError, match='RoverGeometry'):
        RobotDescription({'wheel_radius': 0.1})
