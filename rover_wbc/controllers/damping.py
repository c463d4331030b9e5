"""Damping matrices H of the torque laws (eq. 10, 37, 47): scalar rule and double diagonalization.

Any uniformly bounded s.p.d. H keeps the proofs of Propositions 1 and 2
valid (eq. 17, 43, 54 only need sᵀHs > 0); the choice of H sets the damping
ratio of the closed loop.

* :class:`ScalarDamping` (Exp. 1): a diagonal H with h_v = 2ζ·sqrt(m·k_v) for
  the platform speed (m the configured platform mass, k_v the stiffness felt
  along v: σᵀK_pσ in joint space, i.e. H = 2ζ sqrt(SᵀKm) of Section IV.B) and
  h_i = 2ζ·sqrt(k_i·M_ii) for arm joint i.
* :class:`DoubleDiagonalizationDamping` (Albu-Schäffer et al. 2003, ref. [40]):
  find Q with Λ = QQᵀ and K = Q·diag(λ)·Qᵀ and set D = Q·diag(2ζ_i sqrt(λ_i))·Qᵀ,
  so every generalized eigen-mode of (inertia, stiffness) gets damping ratio ζ_i.
  Both laws use it on the 7-D constraint-consistent system: joint space on
  (M, SᵀKS); task space on (M, K_v) with the stiffness the robot feels in v,
  K_v = J_tᵀK_xJ_t + Σ_j G_j e_j e_jᵀ (J_t = J S, 6x7, plus the null-space
  joints), which is positive definite when the split is admissible. Working in
  v rather than on the Cartesian pair (Λ, K_x) also damps the self-motion of
  the redundant robot by its own null-space stiffness. Mode i takes the ζ of
  the task axis or null-space joint that holds most of its potential energy;
  with equal ζ (the paper's choice) that assignment does not matter.

Both add the configured floors (damping on v and on each arm joint) so that
H stays positive definite when J_t and the null-space rows do not span R⁷.
"""

from __future__ import annotations

import abc
import math

import numpy as np
from scipy.linalg import lapack

from rover_wbc.controller_config import DampingConfig
from rover_wbc.exceptions import InfeasibleError

N_V = 7


class Damping(abc.ABC):
    """Family of rules that form the damping matrix H (7x7)."""

    def __init__(self, config: DampingConfig) -> None:
        """Store the damping configuration (mass, floors)."""
        self.config = config
        self._floor = np.full(N_V, config.floor_arm)
        self._floor[0] = config.floor_platform
        self._floor_matrix = np.diag(self._floor)

    def _add_floor(self, H: np.ndarray) -> np.ndarray:
        H += self._floor_matrix  # diag(floor): adds the floors on the diagonal only
        return H

    @abc.abstractmethod
    def joint_space(self, M: np.ndarray, k_v: np.ndarray, zeta: float) -> np.ndarray:
        """H (7x7) for the joint-space law.

        Args:
            M: Constraint-consistent inertia (7x7).
            k_v: Diagonal of SᵀKS (7,): σᵀK_pσ, then the arm stiffnesses.
            zeta: Damping ratio.
        """

    @abc.abstractmethod
    def task_space(
        self,
        M: np.ndarray,
        J_t: np.ndarray,
        k_x: np.ndarray,
        zeta_x: np.ndarray,
        ns_index: tuple,
        g_ns: np.ndarray,
        zeta_ns: float,
    ) -> np.ndarray:
        """H (7x7) for the task-space laws.

        Args:
            M: Constraint-consistent inertia (7x7).
            J_t: Task Jacobian on v, J·S (6x7).
            k_x: Task stiffness diagonal (6,).
            zeta_x: Damping ratios of the task directions (6,), or one float
                used for every mode (task and null space alike).
            ns_index: Indices into v (1..6) of the null-space joints.
            g_ns: Their stiffnesses G (len(ns_index),).
            zeta_ns: Their damping ratio.
        """


class ScalarDamping(Damping):
    """Diagonal H from per-coordinate stiffness and inertia (H = 2ζ sqrt(SᵀKm), Exp. 1)."""

    def joint_space(self, M, k_v, zeta):
        """See :meth:`Damping.joint_space`."""
        h = np.empty(N_V)
        h[0] = 2.0 * zeta * math.sqrt(self.config.mass * max(float(k_v[0]), 0.0))
        h[1:] = 2.0 * zeta * np.sqrt(np.maximum(k_v[1:], 0.0) * np.diag(M)[1:])
        return self._add_floor(np.diag(h))

    def task_space(self, M, J_t, k_x, zeta_x, ns_index, g_ns, zeta_ns):
        """See :meth:`Damping.task_space`; the mean task ζ is used for every coordinate."""
        k_v = (k_x[:, None] * J_t * J_t).sum(axis=0)
        zeta = float(np.mean(zeta_x))
        if isinstance(zeta_x, float):
            zeta_ns = zeta_x
        m = np.diag(M).copy()
        m[0] = self.config.mass
        h = 2.0 * zeta * np.sqrt(k_v * m)
        for j, g in zip(ns_index, g_ns):
            h[j] += 2.0 * zeta_ns * math.sqrt(g * m[j])
        return self._add_floor(np.diag(h))


class DoubleDiagonalizationDamping(Damping):
    """Configuration-dependent H by double diagonalization (ref. [40])."""

    def joint_space(self, M, k_v, zeta):
        """See :meth:`Damping.joint_space`: modes of (M, SᵀKS), all with ratio ζ."""
        L, info = lapack.dpotrf(M, lower=1)
        if info != 0:
            raise InfeasibleError(f'damping: M is not positive definite (dpotrf info {info})')
        Linv, info = lapack.dtrtri(L, lower=1)
        Kt = (Linv * k_v) @ Linv.T
        lam, V, info = lapack.dsyevd(Kt)
        if info != 0:
            raise InfeasibleError(f'damping: eigen-decomposition failed (info {info})')
        d = 2.0 * zeta * np.sqrt(np.maximum(lam, 0.0))
        B = L @ V
        return self._add_floor((B * d) @ B.T)

    def task_space(self, M, J_t, k_x, zeta_x, ns_index, g_ns, zeta_ns):
        """See :meth:`Damping.task_space`: modes of (M, J_tᵀK_xJ_t + Σ G_j e_j e_jᵀ).

        One LAPACK call (``dsygvd``: Cholesky M = LLᵀ, then the eigen-decomposition
        of L⁻¹KL⁻ᵀ) gives λ and the M-orthonormal mode shapes Φ (ΦᵀMΦ = I,
        ΦᵀKΦ = diag(λ)); then Q = MΦ satisfies QQᵀ = M and Q diag(λ) Qᵀ = K.
        """
        K = (J_t.T * k_x) @ J_t
        for j, g in zip(ns_index, g_ns.tolist() if hasattr(g_ns, 'tolist') else g_ns):
            K[j, j] += g
        # K.T is K (symmetric) in Fortran order: LAPACK works on it in place, without a copy.
        lam, phi, info = lapack.dsygvd(K.T, M, overwrite_a=1)
        if info > N_V:
            raise InfeasibleError(
                f'damping: M is not positive definite (dpotrf info {info - N_V})'
            )
        if info != 0:
            raise InfeasibleError(f'damping: eigen-decomposition failed (info {info})')
        B = M @ phi  # Q of ref. [40]: Q Qᵀ = M, Q diag(λ) Qᵀ = K
        if not isinstance(zeta_x, float):
            # Energy of mode i (shape φ_i) per task axis and null-space joint.
            e_task = k_x[:, None] * (J_t @ phi) ** 2
            e_ns = np.array([g * phi[j] ** 2 for j, g in zip(ns_index, g_ns)]).reshape(-1, 7)
            zetas = np.concatenate((zeta_x, np.full(len(ns_index), zeta_ns)))
            zeta = zetas[np.argmax(np.vstack((e_task, e_ns)), axis=0)]
            d = 2.0 * zeta * np.sqrt(np.maximum(lam, 0.0))
            return self._add_floor((B * d) @ B.T)
        z2 = 2.0 * zeta_x
        d = np.array([z2 * math.sqrt(max(x, 0.0)) for x in lam.tolist()])
        return self._add_floor((B * d) @ B.T)


def make_damping(config: DampingConfig) -> Damping:
    """Return the damping rule named by ``config.method``."""
    if config.method == 'scalar':
        return ScalarDamping(config)
    return DoubleDiagonalizationDamping(config)


__all__ = ['Damping', 'DoubleDiagonalizationDamping', 'ScalarDamping', 'make_damping']
