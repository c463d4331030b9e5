"""What the whole-body controller reports about itself in one cycle."""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import ShapeError, check_matrix, check_scalar, check_vector
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode

_ARRAYS = (
    ('x_tilde', (6,)),
    ('q_tilde', (9,)),
    ('s', (7,)),
    ('tau', (7,)),
    ('T_odom_ee', (4, 4)),
    ('T_odom_ee_des', (4, 4)),
)
_SCALARS = (
    'stamp', 'V', 'V_kin', 'V_pot', 'V_ns', 'V_dot_model',
    'beta_ref', 'kappa_ref', 'v_ref', 'v_ref_dot', 'beta_ref_dot', 'kappa_ref_dot',
    'beta', 'kappa', 'v', 'tau_wgc',
)
_FLAGS = (
    'saturated_torque', 'saturated_v_ref', 'saturated_kappa', 'saturated_steering_rate',
    'singular',
)


@dataclasses.dataclass(frozen=True, eq=False)
class ControllerDiagnostics:
    """Controller state of one cycle (frozen; arrays read-only float64).

    Error conventions: positions in m, orientations as rotation vectors in
    rad, all in the odom frame.

    Attributes:
        stamp: Time of the state this cycle used, s.
        phase: Controller phase (tracking, regulation, hold, stopped).
        platform_mode: Drive interface used this cycle.
        control_mode: Tracking law used this cycle.
        x_tilde: Task error (6,): end-effector position error p − p_des (m),
            then the rotation vector log(R·R_desᵀ) (rad), odom axes. In joint
            mode the same end-effector pose error, computed from the
            forward kinematics of q and q_des.
        q_tilde: Coordinate error q − q_des (9,) (θ and arm angles wrapped to
            (−π, π]); in task mode only the null-space entries are meaningful,
            the others are zero.
        s: Velocity error s = v − v_ref (7,) (eq. 12, 46): m/s, then rad/s.
        tau: Generalized force of the torque law (7,), N then Nm (eq. 10/37/47),
            before the platform interface and saturation.
        V: Storage function (eq. 15, 41, 49), J: ``V_kin + V_pot + V_ns``.
        V_kin: ½ sᵀ M s, J.
        V_pot: ½ x̃ᵀ K_x x̃ (task) or ½ q̃ᵀ K q̃ (joint), J.
        V_ns: ½ q̃_yᵀ G q̃_y, J (task mode; 0 in joint mode).
        V_dot_model: The value eq. 17 / 43 / 54 predicts for dV/dt in free
            motion (−sᵀHs − x̃ᵀK_xΩ_x x̃ − q̃_yᵀGLq̃_y), W. Exact only while no
            limit is active and the phase is tracking (or kinematic regulation).
        beta_ref, kappa_ref, v_ref: Reference kinematic parameters (rad, 1/m)
            and platform speed (m/s).
        v_ref_dot, beta_ref_dot, kappa_ref_dot: Their time derivatives.
        beta, kappa, v: Measured values (from the steering angles and q̇).
        tau_wgc: Platform wheel-ground force τ_wgc,p used (eq. 7), N.
        saturated_torque: A drive or arm torque was clipped.
        saturated_v_ref: |v_ref| was clipped.
        saturated_kappa: |κ_ref| was clipped.
        saturated_steering_rate: A β, κ or steering rate limit was active.
        singular: The v → 0 policy held the steering direction this cycle.
        T_odom_ee: Measured end-effector pose (4, 4) in odom.
        T_odom_ee_des: Desired end-effector pose (4, 4) in odom.
        fault: Empty, or why the controller went to a safe stop.
    """

    stamp: float
    phase: Phase
    platform_mode: PlatformMode
    control_mode: ControlMode
    x_tilde: np.ndarray
    q_tilde: np.ndarray
    s: np.ndarray
    tau: np.ndarray
    V: float
    V_kin: float
    V_pot: float
    V_ns: float
    V_dot_model: float
    beta_ref: float
    kappa_ref: float
    v_ref: float
    v_ref_dot: float
    beta_ref_dot: float
    kappa_ref_dot: float
    beta: float
    kappa: float
    v: float
    tau_wgc: float
    saturated_torque: bool
    saturated_v_ref: bool
    saturated_kappa: bool
    saturated_steering_rate: bool
    singular: bool
    T_odom_ee: np.ndarray
    T_odom_ee_des: np.ndarray
    fault: str = ''

    def __post_init__(self) -> None:
        """Validate shapes and finiteness; store read-only copies.

        Raises:
            ShapeError: If an array has the wrong shape.
            NonFiniteError: If a number or array entry is not finite.
        """
        for name, shape in _ARRAYS:
            value = getattr(self, name)
            if len(shape) == 1:
                arr = check_vector(name, value, shape[0])
            else:
                arr = check_matrix(name, value, shape)
            object.__setattr__(self, name, arr)
        for name in _SCALARS:
            object.__setattr__(self, name, check_scalar(name, getattr(self, name)))
        for name in _FLAGS:
            object.__setattr__(self, name, bool(getattr(self, name)))
        object.__setattr__(self, 'phase', Phase(self.phase))
        object.__setattr__(self, 'platform_mode', PlatformMode(self.platform_mode))
        object.__setattr__(self, 'control_mode', ControlMode(self.control_mode))
        if not isinstance(self.fault, str):
            raise ShapeError('fault', ('str',), (type(self.fault).__name__,))

    @classmethod
    def _unchecked(cls, **fields) -> ControllerDiagnostics:
        """Build without validation (controller hot path: fresh, finite float arrays)."""
        diag = object.__new__(cls)
        for name, _ in _ARRAYS:
            fields[name].flags.writeable = False
        fields.setdefault('fault', '')
        diag.__dict__.update(fields)  # frozen dataclass: bypass __setattr__ once
        return diag

    @property
    def saturated(self) -> bool:
        """True if any limit was active this cycle."""
        return (
            self.saturated_torque
            or self.saturated_v_ref
            or self.saturated_kappa
            or self.saturated_steering_rate
        )

    @property
    def translation_error(self) -> float:
        """‖x̃_trans‖, m."""
        return float(np.linalg.norm(self.x_tilde[:3]))

    @property
    def rotation_error(self) -> float:
        """‖x̃_rot‖ (rotation angle of R·R_desᵀ), rad."""
        return float(np.linalg.norm(self.x_tilde[3:]))


__all__ = ['ControllerDiagnostics']
