"""Orientation error on SO(3) for the task-space controller (hot path, plain floats).

The orientation error is the rotation vector of R_e = R·R_desᵀ, expressed in
the odom frame: e = log(R_e) ∈ R³, ‖e‖ ∈ [0, π]. Never Euler angles.

With ω and ω_des the measured and desired angular velocities (odom axes),
Ṙ_e = [ω − R_e ω_des]× R_e, so ė = J_l(e)⁻¹ (ω − R_e ω_des) with the SO(3)
left Jacobian J_l(e) = I + a[e]× + b[e]×², a = (1 − cos t)/t², b = (t − sin t)/t³,
t = ‖e‖. Writing the rotation rows of the kinematic condition (eq. 40) as
J_ω S v_ref = R_e ω_des − J_l(e) Ω_rot e makes ė = −Ω_rot e + J_l⁻¹ J_ω S s
exactly, and the matching stiffness term of eq. 37 is J_ωᵀ J_l(e)⁻ᵀ K_rot e;
then the Lyapunov derivative (eq. 43) holds without small-angle approximation.

All functions take and return 3-tuples of floats (cheaper than numpy at this size).
"""

from __future__ import annotations

import math

_SMALL = 1e-4
"""Angle [rad] below which the coefficients use their Taylor series."""
_NEAR_PI = 1e-6
"""Distance to π [rad] below which the logarithm uses the symmetric part of R."""


def cross(a, b) -> tuple:
    """Cross product a × b of two 3-sequences."""
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


def rotation_vector(R) -> tuple:
    """Return log(R) as a rotation vector (3-tuple), angle in [0, π].

    Args:
        R: Rotation matrix (3x3, numpy array or nested sequence).
    """
    r = R.ravel().tolist() if hasattr(R, 'ravel') else [x for row in R for x in row]
    return rotation_vector_flat(r)


def rotation_vector_flat(r) -> tuple:
    """Return log(R) as :func:`rotation_vector` does, for R given row-major as 9 floats."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    c = 1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)
    t = math.acos(c)
    wx, wy, wz = r21 - r12, r02 - r20, r10 - r01
    if t < _SMALL:
        k = 0.5 + t * t / 12.0
        return (k * wx, k * wy, k * wz)
    if math.pi - t > _NEAR_PI:
        k = t / (2.0 * math.sin(t))
        return (k * wx, k * wy, k * wz)
    # Near π: axis from the symmetric part B = (R + I)/2 = a aᵀ.
    diag = (0.5 * (r00 + 1.0), 0.5 * (r11 + 1.0), 0.5 * (r22 + 1.0))
    i = max(range(3), key=lambda j: diag[j])
    sym = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
    ai = math.sqrt(max(diag[i], 0.0))
    axis = [0.5 * (sym[i][j] + sym[j][i]) / (2.0 * ai) if j != i else ai for j in range(3)]
    n = math.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    if axis[0] * wx + axis[1] * wy + axis[2] * wz < 0.0:
        n = -n
    return (t * axis[0] / n, t * axis[1] / n, t * axis[2] / n)


def _coefficients(t: float) -> tuple:
    """Return a, b (J_l), c (J_l⁻¹) and a'(t)/t, b'(t)/t for the angle t."""
    t2 = t * t
    if t < _SMALL:
        a = 0.5 - t2 / 24.0
        b = 1.0 / 6.0 - t2 / 120.0
        c = 1.0 / 12.0 + t2 / 720.0
        da = -1.0 / 12.0 + t2 / 180.0
        db = -1.0 / 60.0 + t2 / 1260.0
        return a, b, c, da, db
    st, ct = math.sin(t), math.cos(t)
    t3 = t2 * t
    a = (1.0 - ct) / t2
    b = (t - st) / t3
    c = (1.0 - t * st / (2.0 * (1.0 - ct))) / t2
    da = (t * st - 2.0 * (1.0 - ct)) / (t3 * t)
    db = ((1.0 - ct) / t3 - 3.0 * (t - st) / (t3 * t)) / t
    return a, b, c, da, db


def jacobian_coefficients(e) -> tuple:
    """Return the coefficients (a, b, c, a'/t, b'/t) of e, to pass as ``coeffs`` below.

    J_l = I + a[e]× + b[e]×², J_l⁻¹ = I − ½[e]× + c[e]×², and the derivatives
    of a and b divided by t = ‖e‖ (one evaluation per cycle instead of one per call).
    """
    return _coefficients(math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2))


def left_jacobian_times(e, x, coeffs=None) -> tuple:
    """Return J_l(e)·x (``coeffs`` from :func:`jacobian_coefficients`, optional)."""
    a, b, _, _, _ = coeffs or jacobian_coefficients(e)
    ex = cross(e, x)
    eex = cross(e, ex)
    return (x[0] + a * ex[0] + b * eex[0], x[1] + a * ex[1] + b * eex[1],
            x[2] + a * ex[2] + b * eex[2])


def left_jacobian_inverse_times(e, x, coeffs=None) -> tuple:
    """Return J_l(e)⁻¹·x = x − ½ e×x + c e×(e×x)."""
    _, _, c, _, _ = coeffs or jacobian_coefficients(e)
    ex = cross(e, x)
    eex = cross(e, ex)
    return (x[0] - 0.5 * ex[0] + c * eex[0], x[1] - 0.5 * ex[1] + c * eex[1],
            x[2] - 0.5 * ex[2] + c * eex[2])


def left_jacobian_inverse_transpose_times(e, x, coeffs=None) -> tuple:
    """Return J_l(e)⁻ᵀ·x = x + ½ e×x + c e×(e×x)."""
    _, _, c, _, _ = coeffs or jacobian_coefficients(e)
    ex = cross(e, x)
    eex = cross(e, ex)
    return (x[0] + 0.5 * ex[0] + c * eex[0], x[1] + 0.5 * ex[1] + c * eex[1],
            x[2] + 0.5 * ex[2] + c * eex[2])


def left_jacobian_dot_times(e, e_dot, x, coeffs=None) -> tuple:
    """Return (d/dt J_l(e))·x for the rate ė (x held constant).

    d/dt J_l = ȧ[e]× + a[ė]× + ḃ[e]×² + b([ė]×[e]× + [e]×[ė]×),
    ȧ = (a'(t)/t)(eᵀė), ḃ = (b'(t)/t)(eᵀė).
    """
    a, b, _, da, db = coeffs or jacobian_coefficients(e)
    ede = e[0] * e_dot[0] + e[1] * e_dot[1] + e[2] * e_dot[2]
    a_dot = da * ede
    b_dot = db * ede
    ex = cross(e, x)
    edx = cross(e_dot, x)
    eex = cross(e, ex)
    ed_ex = cross(e_dot, ex)
    e_edx = cross(e, edx)
    return (
        a_dot * ex[0] + a * edx[0] + b_dot * eex[0] + b * (ed_ex[0] + e_edx[0]),
        a_dot * ex[1] + a * edx[1] + b_dot * eex[1] + b * (ed_ex[1] + e_edx[1]),
        a_dot * ex[2] + a * edx[2] + b_dot * eex[2] + b * (ed_ex[2] + e_edx[2]),
    )


__all__ = [
    'cross',
    'jacobian_coefficients',
    'left_jacobian_dot_times',
    'left_jacobian_inverse_times',
    'left_jacobian_inverse_transpose_times',
    'left_jacobian_times',
    'rotation_vector',
    'rotation_vector_flat',
]
