"""Solving the split kinematic condition (eq. 52-53) and its time derivative.

The unknown u ∈ Rⁿ (n = 9 in tracking: body twist and η̇; n = 7 in
regulation: v and η̇) must satisfy the six task rows J u = b and fix the
null-space entries u_y = r (eq. 53). With u_y substituted, the remaining
6x6 system J_x u_x = b − J_y r is solved by LU (LAPACK dgetrf/dgetrs), and
differentiated analytically: with J̇ the time derivative of J along the
measured motion, J_x u̇_x = ḃ − J̇ u − J_y ṙ (same factorization).

When J_x is singular the coordinate split is not admissible: the chosen
q_x cannot realise every task direction; near such a configuration the split
solution asks for unbounded velocities. This happens structurally when the
arm's joint 1 is parallel to the platform yaw axis (an upright arm mount)
and joint 1 is not a null-space coordinate: then the platform yaw and joint 1
move the end effector the same way up to a translation. The fallback keeps
the task and relaxes the null space (task priority): u minimises
‖J u − b‖² + μ²‖u_y − r‖² + λ²‖u‖² (λ = 1e-3), from the normal
equations N u = Jᵀb + μ² E_yᵀ r, N = JᵀJ + μ² E_yᵀE_y + λ²I, and its exact
derivative N u̇ = J̇ᵀb + Jᵀḃ + μ²E_yᵀṙ − (J̇ᵀJ + JᵀJ̇) u (μ taken as
constant). It is used when the LU's |U_ii| ratio r falls below RCOND_MIN, with
μ = max(0.1, 30·r/RCOND_MIN): near the threshold it is close to the exact
split, and the null-space rows give way more the more J_x degenerates. The
cycle is flagged ``singular``; eq. 43/54 then hold only approximately.
"""

from __future__ import annotations

from operator import sub

import numpy as np
from scipy.linalg import lapack

RCOND_MIN = 0.02
"""Smallest |U_ii| / max |U_ii| of the LU factor (a cheap conditioning measure of
J_x) for which the exact split is used."""
NULL_SPACE_WEIGHT_MAX = 30.0
"""μ at RCOND_MIN: the fallback then nearly reproduces the exact split."""
NULL_SPACE_WEIGHT = 0.1
"""μ of a singular J_x: the null-space rows give way to the task."""
REGULARIZATION = 1e-3
"""λ: Tikhonov regularization of the fallback."""


def solve_split(
    J: np.ndarray,
    J_dot: np.ndarray,
    x_idx: np.ndarray,
    y_idx: np.ndarray,
    b: np.ndarray,
    b_dot: np.ndarray,
    r: np.ndarray,
    r_dot: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Solve J u = b with u[y_idx] = r, and the derivative of the solution.

    Args:
        J: Task Jacobian on u (6 x n).
        J_dot: Its time derivative (6 x n).
        x_idx: Indices of the 6 task coordinates in u.
        y_idx: Indices of the n − 6 null-space coordinates in u.
        b, b_dot: Task right-hand side (6,) and its derivative.
        r, r_dot: Null-space values (n − 6,) and their derivatives.

    Returns:
        (u, u_dot, singular): u and u̇ (n,), and whether the fallback was used.
    """
    n = J.shape[1]
    u = np.empty(n)
    u_dot = np.empty(n)
    Jy = J[:, y_idx]
    A = J[:, x_idx]
    lu, piv, info = lapack.dgetrf(A)
    d = [abs(x) for x in lu.diagonal().tolist()]
    if info == 0 and min(d) > RCOND_MIN * max(d):
        u[y_idx] = r
        ux, _ = lapack.dgetrs(lu, piv, b - Jy @ r)
        u[x_idx] = ux
        uxd, _ = lapack.dgetrs(lu, piv, b_dot - J_dot @ u - Jy @ r_dot)
        u_dot[x_idx] = uxd
        u_dot[y_idx] = r_dot
        return u, u_dot, False
    ratio = min(d) / max(d) if info == 0 and max(d) > 0.0 else 0.0
    mu = max(NULL_SPACE_WEIGHT, NULL_SPACE_WEIGHT_MAX * ratio / RCOND_MIN)
    mu2 = mu * mu
    N = J.T @ J
    N.flat[:: n + 1] += REGULARIZATION**2
    N[y_idx, y_idx] += mu2
    rhs = J.T @ b
    rhs[y_idx] += mu2 * r
    u = np.linalg.solve(N, rhs)
    rhs_d = J_dot.T @ b + J.T @ b_dot - (J_dot.T @ J + J.T @ J_dot) @ u
    rhs_d[y_idx] += mu2 * r_dot
    u_dot = np.linalg.solve(N, rhs_d)
    return u, u_dot, True


def solve_split_lists(
    J: np.ndarray,
    J_dot: np.ndarray,
    x_idx: np.ndarray,
    y_idx: np.ndarray,
    b,
    b_dot,
    r,
    r_dot,
) -> tuple[list, list, bool]:
    """:func:`solve_split` with the vectors as float sequences and the results as lists.

    The controller's per-cycle form (fewer small numpy operations); the same
    LU and the same fallback, so the results agree with :func:`solve_split`
    up to rounding (the test suite checks this).

    Args:
        J, J_dot, x_idx, y_idx: As for :func:`solve_split`.
        b, b_dot: Task right-hand side and its derivative, 6 floats each.
        r, r_dot: Null-space values and their derivatives, n − 6 floats each.

    Returns:
        (u, u_dot, singular) with u, u̇ as lists of n floats.
    """
    # J_y r and J_y ṙ in one product (6 x 2).
    jy_r, jy_rd = (J[:, y_idx] @ np.array((r, r_dot)).T).T.tolist()
    rhs = list(map(sub, b, jy_r))
    # dgesv = dgetrf + dgetrs: the LU of J_x and the first solution in one call.
    lu, piv, ux, info = lapack.dgesv(J[:, x_idx], rhs)
    d = list(map(abs, lu.diagonal().tolist()))
    if info != 0 or not min(d) > RCOND_MIN * max(d):
        u, u_dot, singular = solve_split(
            J, J_dot, x_idx, y_idx, np.array(b), np.array(b_dot), np.array(r), np.array(r_dot)
        )
        return u.tolist(), u_dot.tolist(), singular
    n = J.shape[1]
    xs = x_idx.tolist()
    ys = y_idx.tolist()
    u = [0.0] * n
    for k, val in zip(ys, r):
        u[k] = val
    for k, val in zip(xs, ux.tolist()):
        u[k] = val
    jdu = (J_dot @ np.array(u)).tolist()
    rhs_d = list(map(sub, map(sub, b_dot, jdu), jy_rd))
    uxd, _ = lapack.dgetrs(lu, piv, rhs_d)
    u_dot = [0.0] * n
    for k, val in zip(ys, r_dot):
        u_dot[k] = val
    for k, val in zip(xs, uxd.tolist()):
        u_dot[k] = val
    return u, u_dot, False


__all__ = ['NULL_SPACE_WEIGHT', 'RCOND_MIN', 'REGULARIZATION', 'solve_split', 'solve_split_lists']
