"""Kinova Jaco2 j2n6s300 (6-DOF, 60° curved wrist): kinematic and inertial data.

Sources of the numbers:

* Link lengths and the DH table: Kinova, "DH parameters of Jaco2 6DOF curved
  wrist" (Kinova Robotics, Jaco² user guide annex), classic Denavit-Hartenberg
  convention ``T_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`` with D1 = 0.2755,
  D2 = 0.41, D3 = 0.2073, D4 = D5 = 0.0741, D6 = 0.160, e2 = 0.0098 m and the
  60° wrist (aa = 30°, α4 = α5 = 2·aa).
* Relation between the Kinova joint angles q (the angles the arm reports and
  the ones used everywhere in rover_wbc) and the DH angles θ, same document:
  θ1 = −q1, θ2 = q2 − π/2, θ3 = q3 + π/2, θ4 = q4, θ5 = q5 − π, θ6 = q6. The
  resulting tool frame (DH frame 6) coincides with kinova-ros'
  ``j2n6s300_end_effector`` frame (checked numerically against the joint
  origins of kinova-ros ``kinova_description/urdf/j2n6s300.xacro``; agreement
  to the 0.1 mm rounding of that file).
* Link masses: kinova-ros ``kinova_description/urdf/kinova_inertial.xacro``
  (Kinova Robotics, BSD-3-Clause), commit 0296c917: base 0.46784 kg,
  shoulder 0.7477 kg, arm 0.99 kg, forearm 0.6763 kg, wrist 0.1785 kg (each of
  the two wrist links), 3-finger hand 0.727 kg, each of the six finger
  phalanges 0.01 kg (lumped into the hand here: the fingers are not modelled
  as joints).
* Joint ranges, velocity limits and peak torques: Kinova Jaco2 specifications
  (joint 2: 47°–313°, joint 3: 19°–341°, joints 1, 4, 5, 6 unlimited;
  36°/s for joints 1–3, 48°/s for joints 4–6; peak torque 30.5 Nm for
  joints 1–3 and 6.8 Nm for joints 4–6).

The continuous joints 1, 4, 5, 6 are modelled as ``revolute`` joints with a
wide range of ±4π (two turns either way, :data:`CONTINUOUS_JOINT_RANGE`) so that
every arm joint has one configuration coordinate in pinocchio (a URDF
``continuous`` joint has nq = 2, cos/sin). Angles reported by the arm must be
unwrapped by the bridge into that range.
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.exceptions import check_vector

# --- Kinova "DH parameters of Jaco2 6DOF curved wrist" ---------------------
D1 = 0.2755
"""Base to shoulder (joint 2 axis) height, m (Kinova DH document)."""
D2 = 0.41
"""Upper arm length, m (Kinova DH document)."""
D3 = 0.2073
"""Forearm length (elbow to first wrist joint), m (Kinova DH document)."""
D4 = 0.0741
"""First wrist segment length, m (Kinova DH document)."""
D5 = 0.0741
"""Second wrist segment length, m (Kinova DH document)."""
D6 = 0.160
"""Wrist to tool point (centre of the hand), m (Kinova DH document)."""
E2 = 0.0098
"""Lateral offset of the elbow, m (Kinova DH document)."""
WRIST_ANGLE = math.radians(60.0)
"""Angle between consecutive wrist axes (curved wrist), rad: 2·aa, aa = 30°."""

_AA = WRIST_ANGLE / 2.0
_K = math.sin(_AA) / math.sin(2.0 * _AA)
D4B = D3 + _K * D4
"""Derived DH offset d4b = D3 + sin(aa)/sin(2aa)·D4, m."""
D5B = _K * D4 + _K * D5
"""Derived DH offset d5b = sin(aa)/sin(2aa)·(D4 + D5), m."""
D6B = _K * D5 + D6
"""Derived DH offset d6b = sin(aa)/sin(2aa)·D5 + D6, m."""

DH_ALPHA = (math.pi / 2, math.pi, math.pi / 2, WRIST_ANGLE, WRIST_ANGLE, math.pi)
"""Classic DH twist α_i, rad, i = 1..6 (Kinova DH document)."""
DH_A = (0.0, D2, 0.0, 0.0, 0.0, 0.0)
"""Classic DH link length a_i, m, i = 1..6 (Kinova DH document)."""
DH_D = (D1, 0.0, -E2, -D4B, -D5B, -D6B)
"""Classic DH offset d_i, m, i = 1..6 (Kinova DH document)."""
DH_SIGN = (-1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
"""θ_i = DH_SIGN[i]·q_i + DH_OFFSET[i] (Kinova DH document)."""
DH_OFFSET = (0.0, -math.pi / 2, math.pi / 2, 0.0, -math.pi, 0.0)
"""θ_i = DH_SIGN[i]·q_i + DH_OFFSET[i], rad (Kinova DH document)."""

# --- kinova-ros kinova_description/urdf/kinova_inertial.xacro (BSD-3) -------
BASE_MASS = 0.46784
"""Arm base (fixed to the platform), kg (kinova_inertial.xacro, mesh 0)."""
BASE_HEIGHT = 0.15675
"""Height of the arm base housing (joint 1 actuator top), m (j2n6s300.xacro joint_1 origin)."""
LINK_MASSES = (0.7477, 0.99, 0.6763, 0.1785, 0.1785, 0.727 + 6 * 0.01)
"""Masses of the links moved by joints 1..6, kg (kinova_inertial.xacro: shoulder,
arm, forearm, wrist, wrist, 3-finger hand + six 0.01 kg phalanges)."""
LINK_RADII = (0.04, 0.04, 0.03, 0.03, 0.03, 0.04)
"""Radii of the primitive cylinders of links 1..6, m (the cylinder radii that
kinova_inertial.xacro uses for its inertia estimates)."""
BASE_RADIUS = 0.04
"""Radius of the arm base cylinder, m (kinova_inertial.xacro, mesh 0)."""

# --- Kinova Jaco2 specifications -------------------------------------------
CONTINUOUS_JOINT_RANGE = (-4.0 * math.pi, 4.0 * math.pi)
"""Range given to the physically unlimited joints 1, 4, 5, 6, rad (modelling choice)."""
JOINT_LOWER = (
    CONTINUOUS_JOINT_RANGE[0],
    math.radians(47.0),
    math.radians(19.0),
    CONTINUOUS_JOINT_RANGE[0],
    CONTINUOUS_JOINT_RANGE[0],
    CONTINUOUS_JOINT_RANGE[0],
)
"""Lower joint limits, rad (Jaco2 spec: joint 2 ≥ 47°, joint 3 ≥ 19°)."""
JOINT_UPPER = (
    CONTINUOUS_JOINT_RANGE[1],
    math.radians(313.0),
    math.radians(341.0),
    CONTINUOUS_JOINT_RANGE[1],
    CONTINUOUS_JOINT_RANGE[1],
    CONTINUOUS_JOINT_RANGE[1],
)
"""Upper joint limits, rad (Jaco2 spec: joint 2 ≤ 313°, joint 3 ≤ 341°)."""
JOINT_VELOCITY_LIMITS = tuple([math.radians(36.0)] * 3 + [math.radians(48.0)] * 3)
"""Joint velocity limits, rad/s (Jaco2 spec: 36°/s joints 1–3, 48°/s joints 4–6)."""
JOINT_TORQUE_LIMITS = (30.5, 30.5, 30.5, 6.8, 6.8, 6.8)
"""Peak joint torques, Nm (Jaco2 spec: 30.5 Nm joints 1–3, 6.8 Nm joints 4–6)."""

CANDLE_CONFIGURATION = (0.0, math.pi, math.pi, 0.0, 0.0, 0.0)
"""Arm stretched straight up (Kinova 'candle' pose), rad."""


def dh_transform(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Return the classic DH transform Rz(θ)·Tz(d)·Tx(a)·Rx(α), shape (4, 4)."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_angles(q_arm) -> np.ndarray:
    """Map Kinova joint angles q (6,), rad, to the DH angles θ (6,), rad."""
    q = check_vector('q_arm', q_arm, 6)
    return np.asarray(DH_SIGN) * q + np.asarray(DH_OFFSET)


def forward_kinematics_dh(q_arm) -> np.ndarray:
    """Tool pose in the arm base frame from the DH table: T_armbase_ee, shape (4, 4).

    Args:
        q_arm: Kinova joint angles (6,), rad.

    Returns:
        Homogeneous transform of the tool frame (``j2n6s300_end_effector``)
        relative to the arm base frame (DH frame 0).
    """
    theta = dh_angles(q_arm)
    T_base_ee = np.eye(4)
    for i in range(6):
        T_base_ee = T_base_ee @ dh_transform(DH_ALPHA[i], DH_A[i], DH_D[i], theta[i])
    return T_base_ee

HOME_ARM_Q = tuple(math.radians(a) for a in (275.0, 167.5, 57.5, 241.0, 83.0, 75.0))
"""Approximately Kinova's Jaco2 'home' pose (folded, hand in front), rad."""

READY_ARM_Q = tuple(math.radians(a) for a in (305.0, 117.5, 37.5, 241.0, 83.0, 75.0))
"""Start pose for whole-body tracking, rad: home with joints 1-3 moved by
(+30°, −50°, −20°). With the default 45° arm mount and joints 4-6 as null
space, the task Jacobian of (x, y, θ, η1, η2, η3) has its smallest singular
value at 0.23 here against 0.043 at home (condition 7.7 against 42), so the
kinematic condition (eq. 52-53) stays well conditioned as the tool moves up,
down and sideways. The hand is about 0.65 m ahead of and 0.25 m above
base_link, pointing forward and down."""
