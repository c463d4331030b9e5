"""An ideal plant for tests and examples: the constraint-consistent dynamics (eq. 8-9).

State (q, v): q = (x, y, θ, η) (9,) and v = (v, η̇) (7,). The steering is ideal
(Assumption 2): the kinematic parameters ϕ = (β, κ) follow ϕ_ref exactly.
One step of length dt with the generalized force τ held (zero-order hold):

    M(q, ϕ) v̇ = τ + τ_ext − C(q, v, ϕ, ϕ̇) v − g(q, ϕ)      (eq. 9)
    q̇ = S(q, ϕ) v                                           (eq. 8)

integrated by semi-implicit Euler (v first, then q with the new v) in
``substeps`` sub-steps. In platform velocity mode the platform speed is
imposed (Assumption 4: v = v_ref, v̇ = v̇_ref, an ideal velocity loop) and
only the arm rows of eq. 9 are integrated.

External forces: ``tau_ext`` (7,) directly in constraint-consistent
coordinates, or a wrench on the end effector / platform via
:meth:`IdealPlant.wrench_to_tau` (τ_con = SᵀJᵀF, Remark 3).
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.exceptions import check_scalar, check_vector
from rover_wbc.robot_state import PlatformMode, RobotState, WholeBodyCommand
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.whole_body_model import WholeBodyModel


class IdealPlant:
    """Constraint-consistent rover dynamics with ideal steering (see module docstring).

    Args:
        model: A WholeBodyModel used by the plant only (not the controller's).
        q0: Initial coordinates (9,).
        v0: Initial constraint-consistent velocity (7,), default zero.
        beta0, kappa0: Initial kinematic parameters.
        t0: Initial time, s.
        substeps: Integration sub-steps per :meth:`step`.
    """

    def __init__(
        self,
        model: WholeBodyModel,
        q0,
        v0=None,
        beta0: float = 0.0,
        kappa0: float = 0.0,
        t0: float = 0.0,
        substeps: int = 1,
    ) -> None:
        """Set the initial state; see the class docstring."""
        self.model = model
        self.steering = SteeringKinematics(model.description.geometry)
        self.q = np.array(check_vector('q0', q0, 9))
        self.v = np.zeros(7) if v0 is None else np.array(check_vector('v0', v0, 7))
        self.beta = check_scalar('beta0', beta0)
        self.kappa = check_scalar('kappa0', kappa0)
        self.beta_dot = 0.0
        self.kappa_dot = 0.0
        self.t = check_scalar('t0', t0)
        self.substeps = int(substeps)
        self._angles = None

    def q_dot(self) -> np.ndarray:
        """q̇ = S(q, ϕ) v (9,), odom-frame platform rates."""
        qd = np.empty(9)
        a = self.q[2] + self.beta
        qd[0] = math.cos(a) * self.v[0]
        qd[1] = math.sin(a) * self.v[0]
        qd[2] = self.kappa * self.v[0]
        qd[3:] = self.v[1:]
        return qd

    def state(self) -> RobotState:
        """Return the measured state: q, q̇, steering angles of ϕ and wheel rates v·ρ_i/r."""
        sol = self.steering.steering_angles(self.beta, self.kappa, self._angles)
        self._angles = sol.angles
        return RobotState(
            stamp=self.t,
            q=self.q,
            q_dot=self.q_dot(),
            steering_angles=sol.angles,
            wheel_rates=self.steering.wheel_rates(float(self.v[0]), sol),
        )

    def wrench_to_tau(self, wrench_odom) -> np.ndarray:
        """τ_con = SᵀJᵀF (7,) for a wrench F = (force, torque) (6,) at the end effector (odom)."""
        F = check_vector('wrench_odom', wrench_odom, 6)
        m = self.model
        m.update(self.q, self.q_dot())
        return m.S(self.beta, self.kappa).T @ (m.J.T @ F)

    def platform_force_to_tau(self, force_odom) -> np.ndarray:
        """τ_con (7,) for a horizontal force (2,) at the platform reference point (odom)."""
        f = check_vector('force_odom', force_odom, 2)
        a = self.q[2] + self.beta
        tau = np.zeros(7)
        tau[0] = math.cos(a) * f[0] + math.sin(a) * f[1]
        return tau

    def step(
        self,
        tau,
        dt: float,
        beta: float | None = None,
        kappa: float | None = None,
        beta_dot: float = 0.0,
        kappa_dot: float = 0.0,
        tau_ext=None,
        v_platform: tuple[float, float] | None = None,
    ) -> None:
        """Advance by ``dt`` with the generalized force ``tau`` (7,) held.

        Args:
            tau: Actuation τ (7,): τ_v (N), arm torques (Nm).
            dt: Step, s.
            beta, kappa: Kinematic parameters during the step (ideal steering);
                unchanged if None.
            beta_dot, kappa_dot: Their rates (enter C through Ṡ).
            tau_ext: External generalized force (7,), or None.
            v_platform: (v, v̇) imposed by a velocity-controlled platform, or None.
        """
        tau = np.asarray(tau, dtype=float)
        ext = np.zeros(7) if tau_ext is None else np.asarray(tau_ext, dtype=float)
        if beta is not None:
            self.beta = float(beta)
        if kappa is not None:
            self.kappa = float(kappa)
        self.beta_dot, self.kappa_dot = float(beta_dot), float(kappa_dot)
        h = float(dt) / self.substeps
        for _ in range(self.substeps):
            m = self.model
            m.update(self.q, self.q_dot())
            M, C, g = m.constraint_consistent(self.beta, self.kappa, beta_dot, kappa_dot)
            rhs = tau + ext - C @ self.v - g
            if v_platform is None:
                v_dot = np.linalg.solve(M, rhs)
            else:
                v_dot = np.empty(7)
                v_dot[0] = v_platform[1]
                v_dot[1:] = np.linalg.solve(M[1:, 1:], rhs[1:] - M[1:, 0] * v_platform[1])
            self.v += h * v_dot
            if v_platform is not None:
                self.v[0] = v_platform[0]
            self.q += h * self.q_dot()
            self.beta += h * beta_dot
            self.kappa += h * kappa_dot
            self.t += h

    def apply(
        self,
        command: WholeBodyCommand,
        diagnostics: ControllerDiagnostics,
        dt: float,
        tau_ext=None,
    ) -> None:
        """Advance by ``dt`` under a controller's command (ideal steering at ϕ_ref).

        Torque mode: τ_v = Σ τ_w,i ρ_i / r from the drive torques (the power
        balance of the least-norm split), arm torques as commanded. Velocity
        mode: v = v_ref, v̇ = v̇_ref imposed, arm torques as commanded.
        """
        d = diagnostics
        sol = self.steering.steering_angles(d.beta_ref, d.kappa_ref, self._angles)
        tau = np.empty(7)
        tau[1:] = command.arm_torques
        v_platform = None
        if command.platform_mode is PlatformMode.TORQUE:
            tau[0] = float(command.wheel_torques @ sol.rolling) / self.steering.wheel_radius
        else:
            tau[0] = 0.0
            v_platform = (d.v_ref, d.v_ref_dot)
        self.step(
            tau, dt, d.beta_ref, d.kappa_ref, d.beta_ref_dot, d.kappa_ref_dot, tau_ext,
            v_platform,
        )


__all__ = ['IdealPlant']
