"""Write the rover's URDF (platform, four wheel modules, Jaco2 arm) from a geometry.

One URDF string serves both the controller model (pinocchio, which ignores the
``<mujoco>`` block) and the MuJoCo simulator, so the two cannot drift apart.

Tree::

    base_link ─ steer_<w> (revolute, z) ─ steering_<w>_link
                  └ drive_<w> (continuous, y) ─ wheel_<w>_link        (w = fl fr rl rr)
    base_link ─ j2n6s300_joint_base (fixed, arm mounting pose) ─ j2n6s300_link_base
      ─ j2n6s300_joint_1 ─ j2n6s300_link_1 ─ … ─ j2n6s300_joint_6 ─ j2n6s300_link_6
      ─ j2n6s300_joint_end_effector (fixed) ─ j2n6s300_end_effector

The arm's joint origins are built from the classic DH table of
:mod:`rover_wbc.description.jaco2`: the URDF link frame of link i is
``F_{i-1}·Rz(θ_i)·P_i`` where F are the DH frames and ``P_i = Rx(π)`` for the
joint whose DH angle runs opposite to the Kinova angle (joint 1), so that every
joint axis is the local +z axis and the joint position is the Kinova angle.
Every inertia is that of a solid primitive (box or cylinder) and therefore
physically valid (MuJoCo rejects inertias that violate the triangle inequality).
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from rover_wbc.description import jaco2
from rover_wbc.description.rover_geometry import RoverGeometry
from rover_wbc.names import (
    ARM_JOINTS,
    BASE_FRAME,
    DRIVE_JOINTS,
    EE_FRAME,
    STEER_JOINTS,
    WHEELS,
)

ROBOT_NAME = 'rover_wbc_rover'
"""Name of the URDF robot element."""
STEERING_LINKS = tuple(f'steering_{w}_link' for w in WHEELS)
"""Links moved by the steering joints (order fl, fr, rl, rr)."""
WHEEL_LINKS = tuple(f'wheel_{w}_link' for w in WHEELS)
"""Wheel links moved by the drive joints (order fl, fr, rl, rr)."""
ARM_BASE_LINK = 'j2n6s300_link_base'
"""Arm base link (fixed to the platform at the mounting pose; DH frame 0)."""
ARM_BASE_JOINT = 'j2n6s300_joint_base'
"""Fixed joint from ``base_link`` to the arm base."""
ARM_LINKS = tuple(f'j2n6s300_link_{i}' for i in range(1, 7))
"""Links moved by arm joints 1..6."""
EE_JOINT = 'j2n6s300_joint_end_effector'
"""Fixed joint from link 6 to the tool frame."""

_STEERING_LINK_SIZE = 0.05
"""Edge of the square cross-section of the steering link box, m (primitive)."""


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _homogeneous(R: np.ndarray, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _rpy_from_matrix(R: np.ndarray) -> tuple:
    """URDF roll-pitch-yaw (R = Rz(yaw)·Ry(pitch)·Rx(roll)) of a rotation matrix."""
    cp = math.hypot(R[0, 0], R[1, 0])
    pitch = math.atan2(-R[2, 0], cp)
    if cp > 1e-9:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put the whole rotation about z into yaw
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    return roll, pitch, yaw


def _fmt(values) -> str:
    out = []
    for v in values:
        v = float(v)
        if abs(v) < 1e-15:
            v = 0.0
        out.append(repr(v))
    return ' '.join(out)


def _origin(T: np.ndarray) -> str:
    return f'<origin xyz="{_fmt(T[:3, 3])}" rpy="{_fmt(_rpy_from_matrix(T[:3, :3]))}"/>'


def _cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Inertia about the centre of a solid cylinder along z, kg·m², shape (3, 3)."""
    ixx = mass * (3.0 * radius * radius + length * length) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * radius * radius])


def _box_inertia(mass: float, size) -> np.ndarray:
    sx, sy, sz = size
    return np.diag(
        [
            mass * (sy * sy + sz * sz) / 12.0,
            mass * (sx * sx + sz * sz) / 12.0,
            mass * (sx * sx + sy * sy) / 12.0,
        ]
    )


def _rotation_z_to(direction: np.ndarray) -> np.ndarray:
    """Return a rotation matrix whose third column is the unit vector along ``direction``."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _inertial(mass: float, com, inertia: np.ndarray) -> str:
    inertia = 0.5 * (inertia + inertia.T)
    i = [inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1], inertia[1, 2], inertia[2, 2]]
    i = [0.0 if abs(v) < 1e-18 else float(v) for v in i]
    return (
        '    <inertial>\n'
        f'      <origin xyz="{_fmt(com)}" rpy="0 0 0"/>\n'
        f'      <mass value="{mass!r}"/>\n'
        f'      <inertia ixx="{i[0]!r}" ixy="{i[1]!r}" ixz="{i[2]!r}" '
        f'iyy="{i[3]!r}" iyz="{i[4]!r}" izz="{i[5]!r}"/>\n'
        '    </inertial>\n'
    )


def _shape(T: np.ndarray, geometry: str, material: str, collision: bool) -> str:
    body = f'      {_origin(T)}\n      <geometry>{geometry}</geometry>\n'
    out = f'    <visual>\n{body}      <material name="{material}"/>\n    </visual>\n'
    if collision:
        out += f'    <collision>\n{body}    </collision>\n'
    return out


def _cylinder_link_body(p: np.ndarray, q: np.ndarray, radius: float, mass: float) -> str:
    """Inertial, visual and collision of a solid cylinder from point p to q (link frame)."""
    axis = q - p
    length = float(np.linalg.norm(axis))
    R = _rotation_z_to(axis)
    com = 0.5 * (p + q)
    inertia = R @ _cylinder_inertia(mass, radius, length) @ R.T
    geom = f'<cylinder radius="{radius!r}" length="{length!r}"/>'
    visual = _shape(_homogeneous(R, com), geom, 'arm', collision=True)
    return _inertial(mass, com, inertia) + visual


def _joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    T: np.ndarray,
    axis=None,
    limit: dict | None = None,
) -> str:
    out = f'  <joint name={quoteattr(name)} type="{kind}">\n'
    out += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    out += f'    {_origin(T)}\n'
    if axis is not None:
        out += f'    <axis xyz="{_fmt(axis)}"/>\n'
    if limit is not None:
        attrs = ' '.join(f'{k}="{float(v)!r}"' for k, v in limit.items())
        out += f'    <limit {attrs}/>\n'
    out += '  </joint>\n'
    return out


def _arm_frames() -> tuple:
    """Constant transforms of the arm built from the DH table.

    Returns:
        ``(joint_origins, ee_origin, G_in_L)``: the origin of joint i in the
        parent link frame (joint 1: in the arm base frame), the tool frame in
        link 6's frame, and for each link the rotation taking coordinates in
        ``G_i = F_{i-1}·Rz(θ_i)`` to coordinates in the URDF link frame.
    """
    P = [
        _homogeneous(_rot_x(math.pi)) if s < 0 else np.eye(4) for s in jaco2.DH_SIGN
    ]
    D = [
        _homogeneous(np.eye(3), (0.0, 0.0, jaco2.DH_D[i]))
        @ _homogeneous(np.eye(3), (jaco2.DH_A[i], 0.0, 0.0))
        @ _homogeneous(_rot_x(jaco2.DH_ALPHA[i]))
        for i in range(6)
    ]
    Rz_off = [_homogeneous(_rot_z(o)) for o in jaco2.DH_OFFSET]
    origins = [Rz_off[0] @ P[0]]
    for i in range(5):
        origins.append(np.linalg.inv(P[i]) @ D[i] @ Rz_off[i + 1] @ P[i + 1])
    ee_origin = np.linalg.inv(P[5]) @ D[5]
    G_in_L = [np.linalg.inv(p)[:3, :3] for p in P]
    return origins, ee_origin, G_in_L


def _arm_link_segments() -> list:
    """End points (in G_i coordinates) of the cylinder of each arm link 1..6."""
    k = math.sin(jaco2.WRIST_ANGLE / 2) / math.sin(jaco2.WRIST_ANGLE)
    a4, a5 = jaco2.DH_ALPHA[3], jaco2.DH_ALPHA[4]
    z4 = np.array([0.0, -math.sin(a4), math.cos(a4)])  # DH z_4 in G_4
    z5 = np.array([0.0, -math.sin(a5), math.cos(a5)])  # DH z_5 in G_5
    wrist4_start = np.array([0.0, 0.0, -jaco2.D3])  # physical joint 4 on axis 4
    wrist4_end = np.array([0.0, 0.0, -jaco2.D4B]) - k * jaco2.D4 * z4  # physical joint 5
    wrist5_start = np.array([0.0, 0.0, -k * jaco2.D4])
    wrist5_end = np.array([0.0, 0.0, -jaco2.D5B]) - k * jaco2.D5 * z5  # physical joint 6
    return [
        (np.array([0.0, 0.0, jaco2.BASE_HEIGHT]), np.array([0.0, 0.0, jaco2.D1])),
        (np.zeros(3), np.array([jaco2.D2, 0.0, 0.0])),
        (np.array([0.0, 0.0, -jaco2.E2]), np.array([0.0, jaco2.D3, -jaco2.E2])),
        (wrist4_start, wrist4_end),
        (wrist5_start, wrist5_end),
        (np.array([0.0, 0.0, -k * jaco2.D5]), np.array([0.0, 0.0, -jaco2.D6B])),
    ]


def build_urdf(geometry: RoverGeometry) -> str:
    """Return the URDF XML of the rover described by ``geometry``.

    Args:
        geometry: Platform, wheel and arm mounting parameters.

    Returns:
        The URDF document as a string (loadable by pinocchio's
        ``buildModelFromXML`` and by ``mujoco.MjSpec.from_string``).
    """
    g = geometry
    parts = [
        '<?xml version="1.0"?>\n',
        '<!-- Generated by rover_wbc.description.build_urdf; do not edit. -->\n',
        f'<robot name="{ROBOT_NAME}">\n',
        '  <mujoco>\n    <compiler discardvisual="false" fusestatic="false"/>\n  </mujoco>\n',
        '  <material name="chassis"><color rgba="0.75 0.75 0.78 1"/></material>\n',
        '  <material name="wheel"><color rgba="0.15 0.15 0.15 1"/></material>\n',
        '  <material name="steering"><color rgba="0.55 0.55 0.6 1"/></material>\n',
        '  <material name="arm"><color rgba="0.79 0.82 0.93 1"/></material>\n',
    ]

    # Platform (chassis box centred on base_link).
    parts.append(f'  <link name="{BASE_FRAME}">\n')
    parts.append(_inertial(g.platform_mass, (0.0, 0.0, 0.0), np.diag(g.platform_inertia)))
    box = f'<box size="{_fmt(g.platform_size)}"/>'
    parts.append(_shape(np.eye(4), box, 'chassis', collision=True))
    parts.append('  </link>\n')

    # Wheel modules.
    h = g.wheel_axle_height
    r = g.wheel_radius
    for (lx, ly), steer, drive, slink, wlink in zip(
        g.wheel_positions, STEER_JOINTS, DRIVE_JOINTS, STEERING_LINKS, WHEEL_LINKS, strict=True
    ):
        parts.append(
            _joint(
                steer,
                'revolute',
                BASE_FRAME,
                slink,
                _homogeneous(np.eye(3), (lx, ly, 0.0)),
                axis=(0.0, 0.0, 1.0),
                limit={
                    'lower': g.steering_min,
                    'upper': g.steering_max,
                    'effort': g.steering_torque_limit,
                    'velocity': g.steering_rate_limit,
                },
            )
        )
        size = (_STEERING_LINK_SIZE, _STEERING_LINK_SIZE, h)
        T_fork = _homogeneous(np.eye(3), (0.0, 0.0, -0.5 * h))
        parts.append(f'  <link name="{slink}">\n')
        parts.append(
            _inertial(
                g.steering_link_mass,
                (0.0, 0.0, -0.5 * h),
                _box_inertia(g.steering_link_mass, size),
            )
        )
        parts.append(
            _shape(T_fork, f'<box size="{_fmt(size)}"/>', 'steering', collision=False)
        )
        parts.append('  </link>\n')
        parts.append(
            _joint(
                drive,
                'continuous',
                slink,
                wlink,
                _homogeneous(np.eye(3), (0.0, 0.0, -h)),
                axis=(0.0, 1.0, 0.0),
                limit={'effort': g.drive_torque_limit, 'velocity': g.wheel_rate_limit},
            )
        )
        m_w = g.wheel_mass
        R_y = _rot_x(math.pi / 2)  # cylinder z axis onto the wheel's y axis
        I_wheel = R_y @ _cylinder_inertia(m_w, r, g.wheel_width) @ R_y.T
        parts.append(f'  <link name="{wlink}">\n')
        parts.append(_inertial(m_w, (0.0, 0.0, 0.0), I_wheel))
        cyl = f'<cylinder radius="{r!r}" length="{g.wheel_width!r}"/>'
        parts.append(_shape(_homogeneous(R_y), cyl, 'wheel', collision=True))
        parts.append('  </link>\n')

    # Arm base at the mounting pose.
    T_mount = _homogeneous(
        _rot_z(g.arm_mount_rpy[2])
        @ _rot_y(g.arm_mount_rpy[1])
        @ _rot_x(g.arm_mount_rpy[0]),
        g.arm_mount_xyz,
    )
    parts.append(_joint(ARM_BASE_JOINT, 'fixed', BASE_FRAME, ARM_BASE_LINK, T_mount))
    parts.append(f'  <link name="{ARM_BASE_LINK}">\n')
    parts.append(
        _cylinder_link_body(
            np.zeros(3),
            np.array([0.0, 0.0, jaco2.BASE_HEIGHT]),
            jaco2.BASE_RADIUS,
            jaco2.BASE_MASS,
        )
    )
    parts.append('  </link>\n')

    origins, ee_origin, G_in_L = _arm_frames()
    parents = (ARM_BASE_LINK,) + ARM_LINKS[:-1]
    for i, (joint, parent, link, (p, q)) in enumerate(
        zip(ARM_JOINTS, parents, ARM_LINKS, _arm_link_segments(), strict=True)
    ):
        parts.append(
            _joint(
                joint,
                'revolute',
                parent,
                link,
                origins[i],
                axis=(0.0, 0.0, 1.0),
                limit={
                    'lower': jaco2.JOINT_LOWER[i],
                    'upper': jaco2.JOINT_UPPER[i],
                    'effort': jaco2.JOINT_TORQUE_LIMITS[i],
                    'velocity': jaco2.JOINT_VELOCITY_LIMITS[i],
                },
            )
        )
        parts.append(f'  <link name="{link}">\n')
        parts.append(
            _cylinder_link_body(
                G_in_L[i] @ p, G_in_L[i] @ q, jaco2.LINK_RADII[i], jaco2.LINK_MASSES[i]
            )
        )
        parts.append('  </link>\n')
    parts.append(_joint(EE_JOINT, 'fixed', ARM_LINKS[-1], EE_FRAME, ee_origin))
    parts.append(f'  <link name="{EE_FRAME}"/>\n')
    parts.append('</robot>\n')
    return ''.join(parts)


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
