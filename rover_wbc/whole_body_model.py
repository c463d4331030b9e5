"""Rigid-body model of the rover (planar platform + 6-DOF arm) on pinocchio.

The paper's generalized coordinates are q = (x, y, θ, η1..η6) (Section II):
the planar pose of ``base_link`` in the odom frame, then the arm joint angles;
q̇ holds (ẋ, ẏ, θ̇) in the odom frame, then η̇.

The pinocchio model is the URDF of :class:`~rover_wbc.description.RobotDescription`
on a planar root joint (``pin.JointModelPlanar``), with the steering and drive
joints locked (``pin.buildReducedModel``) so that the wheel-module masses are
lumped into the platform body. Pinocchio's planar configuration is
(x, y, cos θ, sin θ) and its velocity ν = (v_x, v_y, ω, η̇) has the
translational part in the *body* (``base_link``) frame; with the rotation
R(θ) of the platform, ν = T(θ) q̇ with T = blockdiag(R(θ)ᵀ, 1, I₆).

Quantities in the paper's coordinates (odom-frame q̇) follow from the body
forms by T (eq. 1): M̄ = TᵀM_νT, C̄ = TᵀC_νT + TᵀM_νṪ, ḡ = Tᵀg_ν, J = J_νT,
J̇ = J̇_νT + J_νṪ. The constraint-consistent terms (eq. 4-5) are cheaper in the
body form, because T·S(q, ϕ) = S_b(ϕ) = blockdiag(σ_b, I₆) with
σ_b = (cos β, sin β, κ) (eq. 57) does not depend on θ:

    M = SᵀM̄S = S_bᵀM_νS_b,  C = SᵀM̄Ṡ + SᵀC̄S = S_bᵀM_νṠ_b + S_bᵀC_νS_b,
    g = Sᵀḡ = S_bᵀg_ν,  σ̇_b = (−sin β·β̇, cos β·β̇, κ̇).

:meth:`WholeBodyModel.update` runs one forward pass per control cycle (joint
Jacobians with their time variation, the end-effector frame, CRBA, the
Coriolis matrix and gravity) and caches the results in preallocated arrays;
every accessor afterwards is a cheap read.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from rover_wbc.description import RobotDescription
from rover_wbc.exceptions import ConfigError, NonFiniteError, ShapeError
from rover_wbc.names import ARM_JOINTS, DRIVE_JOINTS, EE_FRAME, STEER_JOINTS

N_Q = 9
N_V = 7
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _check_state_vector(name: str, x) -> np.ndarray:
    if not isinstance(x, np.ndarray) or x.dtype != np.float64:
        x = np.asarray(x, dtype=np.float64)
    if x.shape != (N_Q,):
        raise ShapeError(name, (N_Q,), x.shape)
    if not math.isfinite(float(x.sum())):
        bad = np.argwhere(~np.isfinite(x))
        raise NonFiniteError(name, tuple(tuple(i) for i in bad))
    return x


class WholeBodyModel:
    """Dynamics and kinematics of the 9-DOF planar rover with its arm.

    Attributes (valid after :meth:`update`, all read-only views):
        q, q_dot: The coordinates (9,) and rates (9,) of the last update.
        M_nu, C_nu, g_nu: M̄, C̄, ḡ in pinocchio's velocity ν (9x9, 9x9, 9).
        J_nu, J_dot_nu: End-effector Jacobian (6x9, LOCAL_WORLD_ALIGNED:
            linear then angular, odom axes) and its time derivative, w.r.t. ν.
        p_odom_ee (3,), R_odom_ee (3x3): End-effector position and orientation.
    """

    def __init__(self, description: RobotDescription, ee_frame: str = EE_FRAME) -> None:
        """Build the reduced pinocchio model of ``description``.

        Args:
            description: The robot description whose URDF is loaded.
            ee_frame: Name of the end-effector frame.

        Raises:
            ConfigError: If the description is not a RobotDescription, or the
                URDF lacks an arm joint or the end-effector frame.
        """
        if not isinstance(description, RobotDescription):
            raise ConfigError(
                f'description: expected a RobotDescription, got {type(description).__name__}'
            )
        self._description = description
        full = pin.buildModelFromXML(description.urdf_xml, pin.JointModelPlanar())
        lock = []
        for name in STEER_JOINTS + DRIVE_JOINTS:
            if full.existJointName(name):
                lock.append(full.getJointId(name))
        model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        self._full_model = full
        self._model = model
        self._data = model.createData()
        if model.nv != N_Q:
            raise ConfigError(f'reduced model has nv = {model.nv}, expected {N_Q}')
        if not model.existFrame(ee_frame):
            raise ConfigError(f'ee_frame: no frame {ee_frame!r} in the URDF')
        self._ee_id = model.getFrameId(ee_frame)
        self._arm_q_idx = []
        for name in ARM_JOINTS:
            if not model.existJointName(name):
                raise ConfigError(f'URDF: arm joint {name!r} missing')
            j = model.joints[model.getJointId(name)]
            self._arm_q_idx.append((j.idx_q, j.nq))
        # Fast path: all arm joints one-dimensional and stored contiguously after the root.
        self._arm_contiguous = all(
            nq == 1 and iq == 4 + k for k, (iq, nq) in enumerate(self._arm_q_idx)
        )
        self._total_mass = float(pin.computeTotalMass(model))
        self._q_pin = pin.neutral(model)
        self._nu = np.zeros(N_Q)
        self._q = np.zeros(N_Q)
        self._q_dot = np.zeros(N_Q)
        self._updated = False
        self._J = np.zeros((6, N_Q))
        self._J_dot = np.zeros((6, N_Q))

    # ------------------------------------------------------------------ setup

    @property
    def description(self) -> RobotDescription:
        """The robot description the model was built from."""
        return self._description

    @property
    def pin_model(self) -> pin.Model:
        """The reduced pinocchio model (planar root, arm joints)."""
        return self._model

    @property
    def pin_data(self) -> pin.Data:
        """The pinocchio data of the last :meth:`update`."""
        return self._data

    @property
    def full_pin_model(self) -> pin.Model:
        """The unreduced pinocchio model (steering and drive joints free)."""
        return self._full_model

    @property
    def total_mass(self) -> float:
        """Total mass of the robot (platform, wheel modules, arm), kg."""
        return self._total_mass

    @property
    def ee_frame_id(self) -> int:
        """Pinocchio frame id of the end effector."""
        return self._ee_id

    def pin_configuration(self, q) -> np.ndarray:
        """Return pinocchio's configuration (10,) for the paper's q (9,).

        Raises:
            ShapeError, NonFiniteError: On bad input.
        """
        q = _check_state_vector('q', q)
        out = pin.neutral(self._model)
        self._fill_q_pin(q, out)
        return out

    def _fill_q_pin(self, q: np.ndarray, out: np.ndarray) -> None:
        th = float(q[2])
        out[0] = q[0]
        out[1] = q[1]
        out[2] = math.cos(th)
        out[3] = math.sin(th)
        if self._arm_contiguous:
            out[4:10] = q[3:9]
            return
        for k, (iq, nq) in enumerate(self._arm_q_idx):
            a = float(q[3 + k])
            if nq == 1:
                out[iq] = a
            else:
                out[iq] = math.cos(a)
                out[iq + 1] = math.sin(a)

    # ------------------------------------------------------------------ hot path

    def update(self, q, q_dot) -> None:
        """Run the forward pass for the state (q, q̇) and cache every quantity.

        One call per control cycle: CRBA, the Coriolis matrix (its forward pass
        gives the joint Jacobians and their time variation, with forward
        kinematics), the end-effector frame, its Jacobian and Jacobian time
        variation, and gravity.

        Args:
            q: Coordinates (9,): x, y (m), θ (rad) in odom, arm angles (rad).
            q_dot: Rates (9,): ẋ, ẏ (m/s), θ̇ (rad/s) in odom, arm rates (rad/s).

        Raises:
            ShapeError: If a vector does not have shape (9,).
            NonFiniteError: If a vector holds NaN or infinite entries.
        """
        q = _check_state_vector('q', q)
        q_dot = _check_state_vector('q_dot', q_dot)
        self._update_trusted(q, q_dot)

    def _update_trusted(self, q: np.ndarray, q_dot: np.ndarray) -> None:
        """:meth:`update` for vectors already validated: float64, shape (9,), finite.

        The control laws call it with the arrays of a :class:`~rover_wbc.robot_state.RobotState`,
        which were checked when the state was built (validation at the boundary only).
        """
        ql = q.tolist()
        qdl = q_dot.tolist()
        self._q[:] = q
        self._q_dot[:] = q_dot
        self._q_list = ql
        self._q_dot_list = qdl
        qp = self._q_pin
        th = ql[2]
        c = math.cos(th)
        s = math.sin(th)
        if self._arm_contiguous:
            qp[:] = [ql[0], ql[1], c, s, *ql[3:]]
        else:
            self._fill_q_pin(q, qp)
        xd = qdl[0]
        yd = qdl[1]
        nul = [c * xd + s * yd, -s * xd + c * yd, *qdl[2:]]
        self._nu_list = nul
        nu = self._nu
        nu[:] = nul
        model, data, fid = self._model, self._data, self._ee_id
        self._M = pin.crba(model, data, qp)
        # The Coriolis pass also leaves the joint placements, velocities, Jacobians and their
        # time variation in data (what computeJointJacobiansTimeVariation computes), and the
        # frame Jacobian getters update data.oMf[fid]: test_update_equals_the_reference_calls
        # checks this against the separate calls, bit for bit.
        pin.computeCoriolisMatrix(model, data, qp, nu)
        self._C = data.C
        self._J = pin.getFrameJacobian(model, data, fid, _LWA)
        self._J_dot = pin.getFrameJacobianTimeVariation(model, data, fid, _LWA)
        self._g = pin.computeGeneralizedGravity(model, data, qp)
        oMf = data.oMf[self._ee_id]
        self._p_ee = oMf.translation
        self._R_ee = oMf.rotation
        self._cos_th = c
        self._sin_th = s
        self._updated = True

    def _need_update(self) -> None:
        if not self._updated:
            raise ConfigError('WholeBodyModel: call update(q, q_dot) first')

    @property
    def q(self) -> np.ndarray:
        """Coordinates (9,) of the last update."""
        return self._q

    @property
    def q_dot(self) -> np.ndarray:
        """Rates (9,) of the last update (odom-frame platform part)."""
        return self._q_dot

    @property
    def nu(self) -> np.ndarray:
        """Pinocchio velocity ν = T(θ)q̇ (9,): body-frame platform twist, arm rates."""
        return self._nu

    @property
    def M_nu(self) -> np.ndarray:
        """M̄ w.r.t. ν (9x9), kg, kg·m, kg·m²."""
        self._need_update()
        return self._M

    @property
    def C_nu(self) -> np.ndarray:
        """C̄ w.r.t. ν (9x9) (pinocchio's Coriolis matrix)."""
        self._need_update()
        return self._C

    @property
    def g_nu(self) -> np.ndarray:
        """ḡ w.r.t. ν (9,)."""
        self._need_update()
        return self._g

    @property
    def J_nu(self) -> np.ndarray:
        """End-effector Jacobian w.r.t. ν (6x9): linear then angular, odom axes."""
        self._need_update()
        return self._J

    @property
    def J_dot_nu(self) -> np.ndarray:
        """Time derivative of :attr:`J_nu` along the current motion (6x9)."""
        self._need_update()
        return self._J_dot

    @property
    def p_odom_ee(self) -> np.ndarray:
        """End-effector position (3,) in odom, m."""
        self._need_update()
        return self._p_ee

    @property
    def R_odom_ee(self) -> np.ndarray:
        """End-effector orientation (3x3) in odom."""
        self._need_update()
        return self._R_ee

    @property
    def T_odom_ee(self) -> np.ndarray:
        """End-effector pose (4x4 homogeneous) in odom."""
        self._need_update()
        return self._data.oMf[self._ee_id].homogeneous

    # ------------------------------------------------------------ paper coordinates

    def _T(self) -> tuple[np.ndarray, np.ndarray]:
        """T(θ) with ν = T q̇, and Ṫ along the current motion (both 9x9)."""
        c, s = self._cos_th, self._sin_th
        thd = float(self._q_dot[2])
        T = np.eye(N_Q)
        T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, s, -s, c
        Td = np.zeros((N_Q, N_Q))
        Td[0, 0], Td[0, 1], Td[1, 0], Td[1, 1] = -s * thd, c * thd, -c * thd, -s * thd
        return T, Td

    @property
    def M_bar(self) -> np.ndarray:
        """M̄(q) (9x9) of eq. 1 in the paper's coordinates (odom-frame q̇)."""
        self._need_update()
        T, _ = self._T()
        return T.T @ self._M @ T

    @property
    def C_bar(self) -> np.ndarray:
        """C̄(q, q̇) (9x9) of eq. 1 in the paper's coordinates: TᵀC_νT + TᵀM_νṪ."""
        self._need_update()
        T, Td = self._T()
        return T.T @ self._C @ T + T.T @ self._M @ Td

    @property
    def g_bar(self) -> np.ndarray:
        """ḡ(q) (9,) of eq. 1 in the paper's coordinates."""
        self._need_update()
        T, _ = self._T()
        return T.T @ self._g

    @property
    def J(self) -> np.ndarray:
        """End-effector Jacobian (6x9) w.r.t. the paper's q̇ (linear, angular; odom)."""
        self._need_update()
        T, _ = self._T()
        return self._J @ T

    @property
    def J_dot(self) -> np.ndarray:
        """Time derivative of :attr:`J` along the current motion (6x9)."""
        self._need_update()
        T, Td = self._T()
        return self._J_dot @ T + self._J @ Td

    # ------------------------------------------------------ constraint-consistent

    def S(self, beta: float, kappa: float) -> np.ndarray:
        """Return the velocity map of eq. 3 (9x7) in the paper's coordinates: blockdiag(σ, I₆).

        σ = (cos(θ+β), sin(θ+β), κ) with θ of the last update.
        """
        th = float(self._q[2])
        S = np.zeros((N_Q, N_V))
        S[0, 0] = math.cos(th + beta)
        S[1, 0] = math.sin(th + beta)
        S[2, 0] = kappa
        S[3:, 1:] = np.eye(6)
        return S

    def S_dot(self, beta: float, kappa: float, beta_dot: float, kappa_dot: float) -> np.ndarray:
        """Ṡ (9x7) along the current motion: σ̇ = (−sin(θ+β)(θ̇+β̇), cos(θ+β)(θ̇+β̇), κ̇)."""
        th = float(self._q[2])
        rate = float(self._q_dot[2]) + beta_dot
        Sd = np.zeros((N_Q, N_V))
        Sd[0, 0] = -math.sin(th + beta) * rate
        Sd[1, 0] = math.cos(th + beta) * rate
        Sd[2, 0] = kappa_dot
        return Sd

    def constraint_consistent(
        self, beta: float, kappa: float, beta_dot: float = 0.0, kappa_dot: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return M (7x7), C (7x7) and g (7,) of eq. 4-5 at ϕ = (β, κ), ϕ̇ = (β̇, κ̇).

        Uses the body forms S_bᵀM_νS_b, S_bᵀM_νṠ_b + S_bᵀC_νS_b, S_bᵀg_ν,
        which equal SᵀM̄S, SᵀM̄Ṡ + SᵀC̄S, Sᵀḡ of eq. 5 (see the module docstring).
        """
        self._need_update()
        cb, sb = math.cos(beta), math.sin(beta)
        sig = np.array([cb, sb, kappa])
        sig_dot = np.array([-sb * beta_dot, cb * beta_dot, kappa_dot])
        Mn, Cn, gn = self._M, self._C, self._g
        M = np.empty((N_V, N_V))
        row = sig @ Mn[:3, :]
        M[0, 0] = row[:3] @ sig
        M[0, 1:] = row[3:]
        M[1:, 0] = row[3:]
        M[1:, 1:] = Mn[3:, 3:]
        # X = M_ν Ṡ_b + C_ν S_b (9x7); C = S_bᵀ X.
        X = np.empty((N_Q, N_V))
        X[:, 0] = Mn[:, :3] @ sig_dot + Cn[:, :3] @ sig
        X[:, 1:] = Cn[:, 3:]
        C = np.empty((N_V, N_V))
        C[0] = sig @ X[:3]
        C[1:] = X[3:]
        g = np.empty(N_V)
        g[0] = sig @ gn[:3]
        g[1:] = gn[3:]
        return M, C, g


__all__ = ['WholeBodyModel']
