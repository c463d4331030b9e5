"""State shared by the whole-body control laws of one controller (one instance per robot).

:class:`ControllerContext` holds the model, the steering kinematics, the
configuration as numpy arrays, and everything that must stay continuous when
the controller switches between laws (tracking, regulation, hold, stop): the
kinematic-parameter resolver (β_ref, κ_ref and the driving sign), the
previous steering angles (wheel-flip hysteresis), the τ_wgc model (observer
state) and the damping cache. It also provides the computations every law
shares: the measured constraint-consistent velocity v, the inertia M (7x7),
the feed-forward M v̇_ref + C v_ref + g (eq. 10, 37), and the final mapping
of τ to an actuator command.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from rover_wbc.controller_config import ControllerConfig
from rover_wbc.controllers.damping import make_damping
from rover_wbc.controllers.kinematic_condition import (
    KinematicParameterResolver,
    PlatformReference,
    wrap_angle,
)
from rover_wbc.controllers.platform_interface import (
    PlatformInterface,
    PlatformOutput,
    SteeringMemory,
)
from rover_wbc.controllers.platform_torque_mode import PlatformTorqueMode
from rover_wbc.controllers.platform_velocity_mode import PlatformVelocityMode
from rover_wbc.controllers.wheel_ground_compensation import (
    WgcInput,
    make_wheel_ground_compensation,
)
from rover_wbc.exceptions import ConfigError, InfeasibleError
from rover_wbc.robot_state import PlatformMode, RobotState
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.whole_body_model import WholeBodyModel

N_V = 7
N_Q = 9
DEFAULT_DT = 1e-3
"""Time step assumed for the first cycle after a reset, s."""


class ControllerContext:
    """Shared per-robot state of the control laws (see the module docstring).

    Args:
        model: The whole-body model (its :meth:`update` runs once per cycle).
        config: The controller configuration.
        steering: Steering kinematics; built from the model's geometry if None.
    """

    def __init__(
        self,
        model: WholeBodyModel,
        config: ControllerConfig,
        steering: SteeringKinematics | None = None,
    ) -> None:
        """Build the shared state; see the class docstring."""
        if not isinstance(model, WholeBodyModel):
            raise ConfigError(f'model: expected a WholeBodyModel, got {type(model).__name__}')
        self.model = model
        geo = model.description.geometry
        self.steering = steering if steering is not None else SteeringKinematics(geo)
        lx = np.array([p[0] for p in geo.wheel_positions])
        ly = np.array([p[1] for p in geo.wheel_positions])
        self.length = float(np.sqrt(np.mean(lx * lx + ly * ly)))
        """Characteristic platform length (RMS wheel distance), m."""
        pm = model.pin_model
        span = pm.upperPositionLimit[4:10] - pm.lowerPositionLimit[4:10]
        self.wrap_mask = np.zeros(N_Q, dtype=bool)
        self.wrap_mask[2] = True
        self.wrap_mask[3:] = span >= 2.0 * math.pi - 1e-9
        """Coordinates whose errors are wrapped to (−π, π] (θ, continuous arm joints)."""
        self._fk_data = pm.createData()
        self._q_pin_des = pin.neutral(pm)
        self.resolver = None
        self.dt = DEFAULT_DT
        self.last_stamp = None
        self._Sb = np.zeros((N_Q, N_V))
        self._Sb[3:, 1:] = np.eye(6)
        self._Sbd = np.zeros((N_Q, N_V))
        self.apply_config(config)
        self.platform_mode = config.platform_mode
        self.beta_meas = 0.0
        self.kappa_meas = 0.0
        self.null_space_target = None
        """q_y target (k,) of the task laws when the reference carries none (held pose)."""

    # ------------------------------------------------------------ configuration

    def apply_config(self, config: ControllerConfig) -> None:
        """Take a new configuration (at a cycle boundary): gains, limits, sub-models."""
        if not isinstance(config, ControllerConfig):
            raise ConfigError(f'config: expected a ControllerConfig, got {type(config).__name__}')
        self.config = config
        j, t = config.joint, config.task
        self.j_omega = np.array(j.omega)
        self.j_k = np.array(j.k)
        self.j_zeta = j.zeta
        self.omega_x = np.array(t.omega_x)
        self.omega_x_list = tuple(float(x) for x in t.omega_x)
        self.k_x = np.array(t.k_trans + t.k_rot)
        self.k_x_list = tuple(self.k_x.tolist())
        self.zeta_x = np.array(t.zeta)
        if len(set(t.zeta)) == 1 and t.zeta[0] == t.zeta_ns:
            self.zeta_x = float(t.zeta[0])  # damping: one ratio for all modes
        self.ns_joints = tuple(t.null_space_joints)
        self.ns_v = tuple(self.ns_joints)  # v index of arm joint j is j
        self.ns_q = np.array([2 + jj for jj in self.ns_joints])  # q (and ν) index
        x_joints = [jj for jj in range(1, 7) if jj not in self.ns_joints]
        self.x_cols = np.array([0, 1, 2] + [2 + jj for jj in x_joints])
        self.l_ns = np.array(t.l_ns)
        self.g_ns = np.array(t.g_ns)
        self.l_ns_list = tuple(self.l_ns.tolist())
        self.g_ns_list = tuple(self.g_ns.tolist())
        self.ns_q_list = tuple(self.ns_q.tolist())
        self.zeta_ns = t.zeta_ns
        rj = config.regulation.null_space_joint
        k = self.ns_joints.index(rj)
        self.reg_joint = rj
        self.reg_l = float(self.l_ns[k])
        self.reg_g = float(self.g_ns[k])
        self.damping = make_damping(config.damping)
        self._h_period = config.damping.update_period
        self._h_count = 0
        self._H = None
        self.wgc = make_wheel_ground_compensation(config.wgc, self.model.total_mass)
        if self.resolver is None:
            self.resolver = KinematicParameterResolver(config.limits)
        else:
            self.resolver.limits = config.limits
        prev = getattr(self, 'interfaces', None)
        memory = prev[PlatformMode.TORQUE].memory if prev is not None else SteeringMemory()
        self.interfaces = {
            PlatformMode.TORQUE: PlatformTorqueMode(self.steering, config.limits, memory),
            PlatformMode.VELOCITY: PlatformVelocityMode(self.steering, config.limits, memory),
        }

    @property
    def interface(self) -> PlatformInterface:
        """The platform interface of the current platform mode."""
        return self.interfaces[self.platform_mode]

    def set_previous_angles(self, angles) -> None:
        """Set the steering angles the wheel-flip hysteresis starts from."""
        self.interfaces[PlatformMode.TORQUE].previous_angles = np.array(angles, dtype=float)

    @property
    def previous_angles(self):
        """Last commanded steering angles (4,), or None."""
        return self.interfaces[PlatformMode.TORQUE].previous_angles

    def advance_time(self, stamp: float) -> float:
        """Set and return dt from the state stamp, bounded by [0, limits.dt_max]."""
        if self.last_stamp is None:
            dt = DEFAULT_DT
        else:
            dt = min(max(stamp - self.last_stamp, 0.0), self.config.limits.dt_max)
        self.last_stamp = stamp
        self.dt = dt
        return dt

    # ------------------------------------------------------------ shared terms

    def update_model(self, state) -> None:
        """Run the model's forward pass on the measured state (once per cycle).

        A :class:`RobotState` validated its arrays when it was built, so they
        are not checked again; any other state object goes through
        :meth:`WholeBodyModel.update` and its checks.
        """
        if type(state) is RobotState:
            self.model._update_trusted(state.q, state.q_dot)
        else:
            self.model.update(state.q, state.q_dot)
        self.interfaces[PlatformMode.TORQUE].memory.measured = state.steering_angles.tolist()

    def measured_v(self, beta: float, kappa: float, out: np.ndarray) -> np.ndarray:
        """Constraint-consistent velocity v (7,) from the measured ν at ϕ = (β, κ).

        v = σ_bᵀWν_p / σ_bᵀWσ_b with W = diag(1, 1, l²) (least squares of
        ν_p = σ_b v; exact when the platform moves as S(ϕ) allows), then η̇.
        """
        nu = self.model.nu
        l2 = self.length * self.length
        out[0] = (math.cos(beta) * nu[0] + math.sin(beta) * nu[1] + l2 * kappa * nu[2]) / (
            1.0 + l2 * kappa * kappa
        )
        out[1:] = nu[3:]
        return out

    def _set_S(self, beta: float, kappa: float) -> np.ndarray:
        """Fill the body velocity map S_b(ϕ) = blockdiag(σ_b, I₆) (9x7) and return it."""
        Sb = self._Sb
        Sb[0, 0] = math.cos(beta)
        Sb[1, 0] = math.sin(beta)
        Sb[2, 0] = kappa
        return Sb

    def mass_matrix(self, beta: float, kappa: float) -> np.ndarray:
        """M = S_bᵀM_νS_b (7x7) at ϕ = (β, κ) (eq. 5)."""
        Sb = self._set_S(beta, kappa)
        return Sb.T @ self.model.M_nu @ Sb

    def task_jacobian(self, J: np.ndarray, beta: float, kappa: float) -> np.ndarray:
        """J S = J_ν S_b (6x7) at ϕ = (β, κ) for a Jacobian (or its derivative) J_ν (6x9)."""
        return J @ self._set_S(beta, kappa)

    def feedforward(self, ref: PlatformReference, v_ref: np.ndarray, v_ref_dot: np.ndarray):
        """M v̇_ref + C v_ref + g (7,) of eq. 10/37 at ϕ_ref, ϕ̇_ref, in vector form.

        ``v_ref`` and ``v_ref_dot`` (7,) may be arrays or float sequences.

        = S_bᵀ(M_ν(S_b v̇_ref + Ṡ_b v_ref) + C_ν S_b v_ref + g_ν), with
        σ̇_b = (−sin β β̇, cos β β̇, κ̇). The products with S_b and Ṡ_b (which
        only mix the first three rows) are written out; one matrix-vector
        product [M_ν C_ν]·(S_b v̇_ref + Ṡ_b v_ref, S_b v_ref) remains.
        """
        m = self.model
        cb, sb = math.cos(ref.beta), math.sin(ref.beta)
        k = ref.kappa
        bd = ref.beta_dot
        vl = v_ref.tolist() if isinstance(v_ref, np.ndarray) else list(v_ref)
        vdl = v_ref_dot.tolist() if isinstance(v_ref_dot, np.ndarray) else list(v_ref_dot)
        v0, vd0 = vl[0], vdl[0]
        aw = np.array((
            cb * vd0 + (-sb * bd) * v0, sb * vd0 + (cb * bd) * v0, k * vd0 + ref.kappa_dot * v0,
            *vdl[1:], cb * v0, sb * v0, k * v0, *vl[1:],
        ))
        f = np.concatenate((m.M_nu, m.C_nu), axis=1) @ aw
        f += m.g_nu
        fl = f.tolist()
        return np.array((cb * fl[0] + sb * fl[1] + k * fl[2], *fl[3:]))

    def damping_matrix(self, compute) -> np.ndarray:
        """Return H, recomputed by ``compute()`` every ``damping.update_period`` cycles."""
        if self._H is None or self._h_count <= 0:
            self._H = compute()
            self._h_count = self._h_period
        self._h_count -= 1
        return self._H

    def invalidate_damping(self) -> None:
        """Force H to be recomputed next cycle (phase or configuration change)."""
        self._H = None

    def wgc_input(self, v: np.ndarray, v_ref: float, M: np.ndarray, ref: PlatformReference):
        """Return the τ_wgc model inputs of this cycle (momentum terms only if it needs them)."""
        torque_mode = self.platform_mode is PlatformMode.TORQUE
        if not self.wgc.needs_momentum or not torque_mode:
            return WgcInput(self.dt, float(v[0]), v_ref, 0.0, 0.0, 0.0, torque_mode)
        m = self.model
        cb, sb = math.cos(ref.beta), math.sin(ref.beta)
        sig = np.array([cb, sb, ref.kappa])
        sig_dot = np.array([-sb * ref.beta_dot, cb * ref.beta_dot, ref.kappa_dot])
        # Column 0 of C = S_bᵀ(M_ν Ṡ_b + C_ν S_b): X = M_ν[:, :3]σ̇ + C_ν[:, :3]σ.
        X = m.M_nu[:, :3] @ sig_dot + m.C_nu[:, :3] @ sig
        c0 = np.empty(N_V)
        c0[0] = sig @ X[:3]
        c0[1:] = X[3:]
        gn = m.g_nu
        g0 = float(sig @ gn[:3])
        return WgcInput(
            self.dt, float(v[0]), v_ref, float(M[0] @ v), float(c0 @ v), g0, torque_mode
        )

    def finish(self, tau: np.ndarray, ref: PlatformReference, wgc_in: WgcInput) -> PlatformOutput:
        """Map τ to the command of the current platform mode; tell τ_wgc what was applied.

        Raises:
            InfeasibleError: If τ or the platform reference is not finite (the
                controller then goes to its safe stop; nothing non-finite is sent).
        """
        check = sum(tau.tolist()) + ref.v + ref.beta + ref.kappa + ref.beta_dot + ref.kappa_dot
        if not math.isfinite(check):
            raise InfeasibleError('non-finite torque law output or platform reference')
        out = self.interface.command(tau, ref)
        if out.alignment < 1.0:
            # Misaligned wheels (a flip in progress): the rolling constraints the
            # τ_wgc model relies on do not hold; restart it once they do again.
            self.wgc.reset()
        else:
            self.wgc.record(wgc_in, out.tau_v_applied)
        return out

    def measured_parameters(self) -> tuple[float, float]:
        """Measured (β, κ) from the platform's body twist (previous values held near v = 0)."""
        nu = self.model.nu
        vx, vy, om = float(nu[0]), float(nu[1]), float(nu[2])
        speed = math.hypot(vx, vy)
        if speed > 1e-3:
            b = math.atan2(vy, vx)
            # Same branch as β_ref when the platform drives backwards.
            if abs(wrap_angle(b - self.resolver.beta)) > 0.5 * math.pi:
                b = wrap_angle(b + math.pi)
                speed = -speed
            self.beta_meas = b
            self.kappa_meas = om / speed
        return self.beta_meas, self.kappa_meas

    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose (4x4) in odom for coordinates q (9,) (diagnostics only)."""
        pm = self.model.pin_model
        qp = self._q_pin_des
        self.model._fill_q_pin(q, qp)
        pin.forwardKinematics(pm, self._fk_data, qp)
        oMf = pin.updateFramePlacement(pm, self._fk_data, self.model.ee_frame_id)
        T = np.eye(4)
        T[:3, :3] = oMf.rotation
        T[:3, 3] = oMf.translation
        return T


def steering_parameters_from_angles(steering: SteeringKinematics, angles) -> tuple[float, float]:
    """(β, κ) whose steering angles best match measured ones (at rest: no wheel rates needed).

    The body twist per unit v, σ_b = (cos β, sin β, κ), spans the null space
    of the constraint matrix A(φ) (eq. 56); it is the right singular vector of
    A for the smallest singular value. Of ±σ_b the one with |β| ≤ π/2 is taken.
    """
    A = steering.constraint_matrix(angles)
    _, _, Vt = np.linalg.svd(A)
    sig = Vt[-1]
    n = math.hypot(sig[0], sig[1])
    if n < 1e-9 or not np.isfinite(sig).all():
        return 0.0, 0.0
    if sig[0] < 0.0:
        sig = -sig
    return math.atan2(sig[1], sig[0]), float(sig[2] / n)


__all__ = ['ControllerContext', 'steering_parameters_from_angles']
