"""Rotation helpers on SO(3) used by the trajectory classes (numpy only).

Conventions:

- A rotation vector ``r`` (3,) [rad] encodes the rotation ``exp([r]x)`` of angle
  ``|r|`` about the axis ``r / |r|``.
- ``exp3(r)`` is Rodrigues' formula, ``log3(R)`` its inverse with ``|r| <= pi``.
- The *left Jacobian* ``J_l(r)`` maps the rate of a rotation vector to the
  angular velocity in the outer (fixed) frame: for ``R(t) = R_0 exp(r(t))``,
  ``omega = R_0 J_l(r) r_dot`` and
  ``alpha = R_0 (J_l(r) r_ddot + J_l_dot(r, r_dot) r_dot)``; with
  ``J_l(r) = I + a(th) [r]x + b(th) [r]x^2``, ``a = (1 - cos th) / th^2``,
  ``b = (th - sin th) / th^3``, ``th = |r|``.
- Quaternions are ``(x, y, z, w)`` as in geometry_msgs/Quaternion.

Every function is exact up to floating-point rounding; near ``th = 0`` the
coefficients switch to their Taylor series (error below 1e-15).
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.exceptions import TrajectoryError

_EYE3 = np.eye(3)
_EYE3.flags.writeable = False
_SMALL = 0.1
"""Angle [rad] below which the Jacobian coefficients use Taylor series."""


def skew(w) -> np.ndarray:
    """Return the skew-symmetric matrix ``[w]x`` (3, 3) with ``[w]x v = w x v``."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    return np.array(((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0)))


def vee(K) -> np.ndarray:
    """Return ``w`` (3,) from the skew-symmetric part of ``K`` (3, 3)."""
    return 0.5 * np.array((K[2, 1] - K[1, 2], K[0, 2] - K[2, 0], K[1, 0] - K[0, 1]))


def _coefficients(theta: float) -> tuple[float, float, float]:
    """Return ``(sin th / th, (1 - cos th) / th^2, (th - sin th) / th^3)``."""
    if theta < _SMALL:
        t2 = theta * theta
        s = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0))
        a = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0))
        b = 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0))
        return s, a, b
    st, ct = math.sin(theta), math.cos(theta)
    return st / theta, (1.0 - ct) / theta**2, (theta - st) / theta**3


def _coefficient_derivatives(theta: float) -> tuple[float, float]:
    """Return ``(a'(th) / th, b'(th) / th)`` for the coefficients of :func:`left_jacobian`."""
    if theta < _SMALL:
        t2 = theta * theta
        da = -1.0 / 12.0 + t2 / 180.0 - t2 * t2 / 6720.0 + t2**3 / 453600.0
        db = -1.0 / 60.0 + t2 / 1260.0 - t2 * t2 / 60480.0 + t2**3 / 4989600.0
        return da, db
    st, ct = math.sin(theta), math.cos(theta)
    da = (theta * st - 2.0 + 2.0 * ct) / theta**4
    db = ((1.0 - ct) * theta - 3.0 * (theta - st)) / theta**5
    return da, db


def exp3(r) -> np.ndarray:
    """Return the rotation matrix (3, 3) of the rotation vector ``r`` (3,) [rad]."""
    K = skew(r)
    s, a, _ = _coefficients(math.sqrt(float(r[0]) ** 2 + float(r[1]) ** 2 + float(r[2]) ** 2))
    return _EYE3 + s * K + a * (K @ K)


def log3(R) -> np.ndarray:
    """Return the rotation vector ``r`` (3,), ``|r| <= pi``, of the rotation matrix ``R``.

    Robust near ``pi`` (the axis is then taken from the symmetric part of ``R``).
    """
    R = np.asarray(R, dtype=float)
    cos_t = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    theta = math.acos(cos_t)
    w = vee(R)  # = sin(th) * axis
    if theta < _SMALL:
        s, _, _ = _coefficients(theta)
        return w / s
    if theta < math.pi - 1e-3:
        return w * (theta / math.sin(theta))
    # Near pi: axis from (R + R^T) / 2 = cos th I + (1 - cos th) n n^T.
    B = (0.5 * (R + R.T) - cos_t * _EYE3) / (1.0 - cos_t)
    k = int(np.argmax(np.diag(B)))
    n = B[:, k] / math.sqrt(max(B[k, k], 1e-300))
    n /= np.linalg.norm(n)
    if float(n @ w) < 0.0:
        n = -n
    # Refine the angle with both sine and cosine information.
    theta = math.atan2(float(n @ w), cos_t)
    return n * theta


def left_jacobian(r) -> np.ndarray:
    """Return the left Jacobian ``J_l(r)`` (3, 3) of SO(3) (see the module docstring)."""
    K = skew(r)
    _, a, b = _coefficients(float(np.linalg.norm(r)))
    return _EYE3 + a * K + b * (K @ K)


def left_jacobian_inverse(r) -> np.ndarray:
    """Return ``J_l(r)^-1`` (3, 3); singular at ``|r| = 2 pi k``, k >= 1.

    ``J_l^-1 = I - [r]x / 2 + c [r]x^2`` with
    ``c = (1 - (th / 2) cot(th / 2)) / th^2``.

    Raises:
        TrajectoryError: If ``|r|`` is within 1e-6 rad of ``2 pi k``, k >= 1.
    """
    K = skew(r)
    theta = float(np.linalg.norm(r))
    if theta < _SMALL:
        t2 = theta * theta
        c = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2**3 / 1209600.0
    else:
        half = 0.5 * theta
        if abs(math.sin(half)) < 1e-6:
            raise TrajectoryError(
                f'rotation vector of angle {theta:.6f} rad is at a singularity (2*pi*k) of '
                'the exponential chart'
            )
        c = (1.0 - half * math.cos(half) / math.sin(half)) / (theta * theta)
    return _EYE3 - 0.5 * K + c * (K @ K)


def left_jacobian_dot_times(r, r_dot) -> np.ndarray:
    """Return ``d/dt(J_l(r)) r_dot`` (3,) for a rotation vector moving with rate ``r_dot``.

    With ``th_dot = r.r_dot / th``:
    ``J_l_dot r_dot = a' th_dot (r x r_dot) + b' th_dot r x (r x r_dot)
    + b r_dot x (r x r_dot)``.
    """
    r = np.asarray(r, dtype=float)
    r_dot = np.asarray(r_dot, dtype=float)
    theta = float(np.linalg.norm(r))
    _, _, b = _coefficients(theta)
    da, db = _coefficient_derivatives(theta)
    rr = float(r @ r_dot)
    c1 = np.cross(r, r_dot)
    return (da * rr) * c1 + (db * rr) * np.cross(r, c1) + b * np.cross(r_dot, c1)


def rate_to_angular(R_base, r, r_dot, r_ddot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Map a rotation-vector state to ``(R, omega, alpha)`` for ``R = R_base exp(r)``.

    Written with scalar arithmetic (it runs once per control cycle).

    Args:
        R_base: Chart base rotation (3, 3).
        r: Rotation vector (3,) [rad].
        r_dot: Its rate (3,) [rad/s].
        r_ddot: Its second derivative (3,) [rad/s^2].

    Returns:
        ``R`` (3, 3), angular velocity ``omega`` (3,) [rad/s] and angular
        acceleration ``alpha`` (3,) [rad/s^2], both in the frame ``R_base`` is
        expressed in.
    """
    x, y, z = np.asarray(r, dtype=float).tolist()
    dx, dy, dz = np.asarray(r_dot, dtype=float).tolist()
    ex, ey, ez = np.asarray(r_ddot, dtype=float).tolist()
    theta = math.sqrt(x * x + y * y + z * z)
    s, a, b = _coefficients(theta)
    da, db = _coefficient_derivatives(theta)
    xx, yy, zz, t2 = x * x, y * y, z * z, x * x + y * y + z * z
    axy, axz, ayz = a * x * y, a * x * z, a * y * z
    sx, sy, sz = s * x, s * y, s * z
    # omega_chart = J_l r_dot = r_dot + a (r x r_dot) + b r x (r x r_dot)
    c1x, c1y, c1z = y * dz - z * dy, z * dx - x * dz, x * dy - y * dx
    d1x, d1y, d1z = y * c1z - z * c1y, z * c1x - x * c1z, x * c1y - y * c1x
    # J_l r_ddot
    c2x, c2y, c2z = y * ez - z * ey, z * ex - x * ez, x * ey - y * ex
    d2x, d2y, d2z = y * c2z - z * c2y, z * c2x - x * c2z, x * c2y - y * c2x
    # J_l_dot r_dot = a' th_dot (r x r_dot) + b' th_dot r x (r x r_dot) + b r_dot x (r x r_dot)
    rr = x * dx + y * dy + z * dz
    ka, kb = da * rr, db * rr
    c3x, c3y, c3z = dy * c1z - dz * c1y, dz * c1x - dx * c1z, dx * c1y - dy * c1x
    # Columns 0-2: exp(r) = I + s K + a K^2 (K^2 = r r^T - th^2 I); column 3: omega; 4: alpha.
    M = np.array(
        (
            (
                1.0 + a * (xx - t2), axy - sz, axz + sy,
                dx + a * c1x + b * d1x,
                ex + a * c2x + b * d2x + ka * c1x + kb * d1x + b * c3x,
            ),
            (
                axy + sz, 1.0 + a * (yy - t2), ayz - sx,
                dy + a * c1y + b * d1y,
                ey + a * c2y + b * d2y + ka * c1y + kb * d1y + b * c3y,
            ),
            (
                axz - sy, ayz + sx, 1.0 + a * (zz - t2),
                dz + a * c1z + b * d1z,
                ez + a * c2z + b * d2z + ka * c1z + kb * d1z + b * c3z,
            ),
        )
    )
    out = R_base @ M
    return out[:, :3], out[:, 3], out[:, 4]


def angular_to_rate(R_base, r, omega, alpha) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`rate_to_angular`: ``(r_dot, r_ddot)`` from ``(omega, alpha)``.

    Args:
        R_base: Chart base rotation (3, 3).
        r: Rotation vector (3,) [rad] of ``R_base^T R``.
        omega: Angular velocity (3,) [rad/s], frame of ``R_base``.
        alpha: Angular acceleration (3,) [rad/s^2], frame of ``R_base``.

    Raises:
        TrajectoryError: If ``r`` is at a chart singularity.
    """
    Jinv = left_jacobian_inverse(r)
    r_dot = Jinv @ (R_base.T @ np.asarray(omega, dtype=float))
    r_ddot = Jinv @ (R_base.T @ np.asarray(alpha, dtype=float) - left_jacobian_dot_times(r, r_dot))
    return r_dot, r_ddot


def nearest_equivalent(r, r_near) -> np.ndarray:
    """Return the rotation vector equivalent to ``r`` (same rotation) closest to ``r_near``.

    The candidates are ``n (|r| + 2 pi k)`` for integer ``k``, ``n = r / |r|``;
    used to unwrap a sequence of rotation vectors so consecutive ones differ
    by the shortest rotation.
    """
    r = np.asarray(r, dtype=float)
    r_near = np.asarray(r_near, dtype=float)
    theta = float(np.linalg.norm(r))
    if theta < 1e-12:
        # Identity: candidates are 2 pi k along any axis; pick along r_near.
        norm_near = float(np.linalg.norm(r_near))
        if norm_near < math.pi:
            return np.zeros(3)
        axis = r_near / norm_near
        k = round(norm_near / (2.0 * math.pi))
        return axis * (2.0 * math.pi * k)
    axis = r / theta
    # Project r_near on the axis: best angle along the axis is near that value.
    along = float(axis @ r_near)
    best = r
    best_d = float(np.linalg.norm(r - r_near))
    k0 = round((along - theta) / (2.0 * math.pi))
    for k in (k0 - 1, k0, k0 + 1):
        cand = axis * (theta + 2.0 * math.pi * k)
        d = float(np.linalg.norm(cand - r_near))
        if d < best_d - 1e-12:
            best, best_d = cand, d
    return best


def check_rotation(name: str, R, tol: float = 1e-6) -> np.ndarray:
    """Return ``R`` projected onto SO(3) after checking it is a rotation within ``tol``.

    Raises:
        TrajectoryError: If ``R`` is not 3x3, not finite, not orthonormal within
            ``tol`` (max abs entry of ``R^T R - I``) or has determinant -1.
    """
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise TrajectoryError(f'{name}: expected a 3x3 rotation, got shape {R.shape}')
    if not np.isfinite(R).all():
        raise TrajectoryError(f'{name}: rotation holds non-finite entries')
    err = float(np.max(np.abs(R.T @ R - _EYE3)))
    if err > tol:
        raise TrajectoryError(
            f'{name}: rotation is not orthonormal (max |R^T R - I| = {err:.3g} > {tol:g})'
        )
    if np.linalg.det(R) <= 0.0:
        raise TrajectoryError(f'{name}: rotation has determinant {np.linalg.det(R):.3g}, not +1')
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def quaternion_xyzw_to_matrix(q, name: str = 'quaternion', tol: float = 1e-3) -> np.ndarray:
    """Return the rotation matrix of a unit quaternion ``(x, y, z, w)``.

    Args:
        q: Quaternion (4,), order x, y, z, w (geometry_msgs convention).
        name: Name used in error messages.
        tol: Allowed deviation of ``|q|`` from 1; the quaternion is normalised.

    Raises:
        TrajectoryError: On a bad shape, non-finite entries or ``| |q| - 1 | > tol``.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (4,):
        raise TrajectoryError(f'{name}: expected 4 numbers (x, y, z, w), got shape {q.shape}')
    if not np.isfinite(q).all():
        raise TrajectoryError(f'{name}: quaternion holds non-finite entries')
    n = float(np.linalg.norm(q))
    if abs(n - 1.0) > tol:
        raise TrajectoryError(f'{name}: quaternion norm is {n:.6g}, expected 1 (within {tol:g})')
    x, y, z, w = q / n
    return np.array(
        (
            (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
        )
    )


def matrix_to_quaternion_xyzw(R) -> np.ndarray:
    """Return the unit quaternion ``(x, y, z, w)``, ``w >= 0``, of a rotation matrix (3, 3).

    Shepperd's method (branch on the largest diagonal term), in plain floats:
    accurate at every angle and cheap enough for the 1 kHz state messages.
    """
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w = 0.25 * s
        x = (R[2, 1] - R[1, 2]) / s
        y = (R[0, 2] - R[2, 0]) / s
        z = (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        w = (R[2, 1] - R[1, 2]) / s
        x = 0.25 * s
        y = (R[0, 1] + R[1, 0]) / s
        z = (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        w = (R[0, 2] - R[2, 0]) / s
        x = (R[0, 1] + R[1, 0]) / s
        y = 0.25 * s
        z = (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        w = (R[1, 0] - R[0, 1]) / s
        x = (R[0, 2] + R[2, 0]) / s
        y = (R[1, 2] + R[2, 1]) / s
        z = 0.25 * s
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return np.array((x / n, y / n, z / n, w / n))


def rotation_about_z(angle: float) -> np.ndarray:
    """Return the rotation (3, 3) by ``angle`` [rad] about z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array(((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))


def make_pose(R, p) -> np.ndarray:
    """Return the homogeneous transform (4, 4) with rotation ``R`` (3, 3) and position ``p``."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _coefficients_many(theta: np.ndarray):
    """Vectorised ``(a, b, a'/th, b'/th)`` for an array of angles (M,)."""
    small = theta < _SMALL
    t = np.where(small, 1.0, theta)  # avoid division by zero in the closed forms
    st, ct = np.sin(t), np.cos(t)
    a = (1.0 - ct) / t**2
    b = (t - st) / t**3
    da = (t * st - 2.0 + 2.0 * ct) / t**4
    db = ((1.0 - ct) * t - 3.0 * (t - st)) / t**5
    t2 = theta * theta
    a_s = 0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0))
    b_s = 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0))
    da_s = -1.0 / 12.0 + t2 / 180.0 - t2 * t2 / 6720.0 + t2**3 / 453600.0
    db_s = -1.0 / 60.0 + t2 / 1260.0 - t2 * t2 / 60480.0 + t2**3 / 4989600.0
    return (
        np.where(small, a_s, a),
        np.where(small, b_s, b),
        np.where(small, da_s, da),
        np.where(small, db_s, db),
    )


def rates_to_angular_many(r, r_dot, r_ddot) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised chart-frame ``(omega, alpha)`` (M, 3) from rotation-vector states (M, 3).

    Same map as :func:`rate_to_angular` with ``R_base = I``; the norms of the
    results equal those in any frame, which is what limit checks need.
    """
    r, r_dot, r_ddot = (np.asarray(x, dtype=float) for x in (r, r_dot, r_ddot))
    theta = np.linalg.norm(r, axis=-1)
    a, b, da, db = (x[:, None] for x in _coefficients_many(theta))
    rr = np.einsum('mi,mi->m', r, r_dot)[:, None]
    c1 = np.cross(r, r_dot)
    omega = r_dot + a * c1 + b * np.cross(r, c1)
    c2 = np.cross(r, r_ddot)
    j_rdd = r_ddot + a * c2 + b * np.cross(r, c2)
    jdot = (da * rr) * c1 + (db * rr) * np.cross(r, c1) + b * np.cross(r_dot, c1)
    return omega, j_rdd + jdot


def skew_many(w) -> np.ndarray:
    """Return the skew-symmetric matrices (M, 3, 3) of vectors ``w`` (M, 3)."""
    w = np.asarray(w, dtype=float)
    K = np.zeros(w.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -w[..., 2], w[..., 1]
    K[..., 1, 0], K[..., 1, 2] = w[..., 2], -w[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -w[..., 1], w[..., 0]
    return K


def left_jacobian_inverse_many(r) -> np.ndarray:
    """Vectorised :func:`left_jacobian_inverse` for rotation vectors ``r`` (M, 3).

    Raises:
        TrajectoryError: If any ``|r|`` is within 1e-6 rad of ``2 pi k``, k >= 1.
    """
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1)
    half = 0.5 * theta
    small = theta < _SMALL
    sin_half = np.sin(np.where(small, 1.0, half))
    bad = np.flatnonzero(~small & (np.abs(sin_half) < 1e-6))
    if bad.size:
        raise TrajectoryError(
            f'rotation vector {bad[0]} of angle {theta[bad[0]]:.6f} rad is at a singularity '
            '(2*pi*k) of the exponential chart'
        )
    t = np.where(small, 1.0, theta)
    c_big = (1.0 - np.where(small, 0.5, half) * np.cos(np.where(small, 0.5, half)) / sin_half) / (
        t * t
    )
    t2 = theta * theta
    c_small = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2**3 / 1209600.0
    c = np.where(small, c_small, c_big)[:, None, None]
    K = skew_many(r)
    return _EYE3 - 0.5 * K + c * (K @ K)


def angular_to_rates_many(R_base, r, omega, alpha) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`angular_to_rate` for M states: arrays (M, 3) in, (M, 3) out.

    Raises:
        TrajectoryError: If a rotation vector is at a chart singularity.
    """
    r = np.asarray(r, dtype=float)
    Jinv = left_jacobian_inverse_many(r)
    w_chart = np.asarray(omega, dtype=float) @ R_base  # rows: R_base^T omega
    a_chart = np.asarray(alpha, dtype=float) @ R_base
    r_dot = np.einsum('mij,mj->mi', Jinv, w_chart)
    _, jdot = rates_to_angular_many(r, r_dot, np.zeros_like(r))
    r_ddot = np.einsum('mij,mj->mi', Jinv, a_chart - jdot)
    return r_dot, r_ddot
