"""Contact geometry of the rig: a conical wheel against tube-shaped supports.

Conventions and equations: `model/MODEL.md`, section 4. A support is a tube of radius ``Rc``
(the transverse crown radius) around a centre curve: a circle of radius ``Rm`` about an axis
parallel to e_y (a roller) or a straight line parallel to e_x (a rail). The wheel is a cone about
the axle e_2 = A e_y with radius r(s) = r0 - gamma (sigma s - e0).

For a point Q of the centre curve the signed distance from the cone is exact,
D = (rho_Q - r(s_Q)) / sqrt(1 + gamma^2); the contact belongs to the curve point where D is
stationary along the curve (the common normal, dD/dt = 0: a minimum of D on a rail or a roller
whose crown radius is smaller than its radius, a maximum when the crown radius is larger), found
by three Newton steps on the curve parameter from the reference contact. Everything here is plain float arithmetic compiled with
numba, because the model evaluates it at every right-hand-side evaluation.

The rig layouts (two-roller cradle, one roller, track) are produced by `support_layout`, so the
three configurations share this code.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

ROLLER = 0
RAIL = 1

# ---------------------------------------------------------------------------------------------
# input checks


def contact_angle(wheel_radius: float, roller_radius: float, spacing: float) -> float:
    """Contact angle delta of the two-roller cradle, sin(delta) = d / (2 (r0 + rR)).

    ``spacing`` is the distance d between the axes of the front and the rear roller under one
    wheel; it must lie in (2 rR, 2 (r0 + rR)) (rollers not overlapping, wheel not falling through).
    """
    if not wheel_radius > 0:
        raise ValueError(f"wheel_radius must be > 0 m, got {wheel_radius!r}")
    if not roller_radius > 0:
        raise ValueError(f"roller_radius must be > 0 m, got {roller_radius!r}")
    lo, hi = 2.0 * roller_radius, 2.0 * (wheel_radius + roller_radius)
    if not (lo < spacing < hi):
        raise ValueError(
            f"roller_spacing must lie in ({lo:.4g}, {hi:.4g}) m = (2 r_R, 2 (r0 + r_R)), got {spacing!r}")
    return math.asin(spacing / (2.0 * (wheel_radius + roller_radius)))


def static_roller_force(wheel_load: float, delta: float) -> float:
    """Normal force on each of the two rollers under a wheel of vertical load Q: Q / (2 cos delta)."""
    if wheel_load < 0:
        raise ValueError(f"wheel_load must be >= 0 N, got {wheel_load!r}")
    return wheel_load / (2.0 * math.cos(delta))


# ---------------------------------------------------------------------------------------------
# layout of the supports


class Supports:
    """What every layout of a wheelset's supports has: arrays of length n_supports, `kind`
    (ROLLER or RAIL) among them."""

    @property
    def n(self) -> int:
        return len(self.kind)


@dataclass(frozen=True)
class SupportLayout(Supports):
    """Supports of one wheelset (arrays of length n_supports).

    kind: ROLLER or RAIL; sigma: +1 left wheel, -1 right wheel; alpha: angle of the reference contact
    point from the bottom of the wheel (positive forward); centre: roller-axis point (ROLLER) or
    tube-centre line point (RAIL) in global coordinates; rm: radius of the tube-centre circle
    (0 for a rail); rc: crown radius of the tube; radius: rolling radius of the support at the
    reference contact (inf for a rail).
    """

    kind: np.ndarray
    sigma: np.ndarray
    alpha: np.ndarray
    centre: np.ndarray
    rm: np.ndarray
    rc: np.ndarray
    radius: np.ndarray


def support_layout(config: str, x_ws: float, r0: float, e0: float, gamma: float,
                   roller_radius: float = 0.175, roller_spacing: float = 0.5,
                   roller_crown: float = 0.3, rail_crown: float = 0.3) -> SupportLayout:
    """Place the supports of a wheelset at longitudinal position ``x_ws``.

    config: ``"two-roller"`` (each wheel on a front and a rear roller, contact angle from the
    spacing), ``"one-roller"`` (one roller under each wheel, delta = 0) or ``"track"`` (a rail
    under each wheel). The reference contact lies on the tape circle (s = +-e0) of the wheel in
    the reference pose, with zero gap.
    """
    for name, val in (("r0", r0), ("e0", e0), ("roller_radius", roller_radius),
                      ("roller_crown", roller_crown), ("rail_crown", rail_crown)):
        if not val > 0:
            raise ValueError(f"{name} must be > 0 m, got {val!r}")
    if not 0 <= gamma < 0.5:
        raise ValueError(f"gamma (cone slope) must lie in [0, 0.5), got {gamma!r}")
    if config == "two-roller":
        delta = contact_angle(r0, roller_radius, roller_spacing)
        alphas, kind = (delta, -delta), ROLLER
    elif config == "one-roller":
        alphas, kind = (0.0,), ROLLER
    elif config == "track":
        alphas, kind = (0.0,), RAIL
    else:
        raise ValueError(f"config must be 'two-roller', 'one-roller' or 'track', got {config!r}")
    rc = roller_crown if kind == ROLLER else rail_crown
    cg = 1.0 / math.sqrt(1.0 + gamma * gamma)
    rows = []
    for sigma in (1.0, -1.0):
        for alpha in alphas:
            er = np.array([math.sin(alpha), 0.0, -math.cos(alpha)])
            p0 = np.array([x_ws, sigma * e0, 0.0]) + r0 * er
            n0 = -(er + sigma * gamma * np.array([0.0, 1.0, 0.0])) * cg
            q0 = p0 - rc * n0
            if kind == ROLLER:
                rm = roller_radius - rc * cg
                centre = q0 + rm * er
                radius = roller_radius
            else:
                rm, centre, radius = 0.0, q0, math.inf
            rows.append((kind, sigma, alpha, centre, rm, rc, radius))
    return SupportLayout(
        kind=np.array([r[0] for r in rows], dtype=np.int64),
        sigma=np.array([r[1] for r in rows]),
        alpha=np.array([r[2] for r in rows]),
        centre=np.array([r[3] for r in rows]),
        rm=np.array([r[4] for r in rows]),
        rc=np.array([r[5] for r in rows]),
        radius=np.array([r[6] for r in rows]),
    )


def hertz_curvatures(layout: SupportLayout, k: int, r0: float, gamma: float,
                     wheel_transverse_radius: float = math.inf) -> tuple[float, float]:
    """Hertz gap coefficients (A along rolling, B transverse) of support k, in 1/m.

    A = (cos(gamma')/r0 + 1/r_support) / 2, B = (1/Rc + 1/R_wheel) / 2; cos(gamma')/r0 is the normal
    curvature of the cone in the rolling direction.
    """
    cg = 1.0 / math.sqrt(1.0 + gamma * gamma)
    a_coef = 0.5 * (cg / r0 + (0.0 if math.isinf(layout.radius[k]) else 1.0 / layout.radius[k]))
    b_coef = 0.5 * (1.0 / layout.rc[k] + (0.0 if math.isinf(wheel_transverse_radius)
                                          else 1.0 / wheel_transverse_radius))
    return a_coef, b_coef


# ---------------------------------------------------------------------------------------------
# compiled kernels


@njit(cache=True)
def wheelset_rotation(phi, psi):
    """A = Rx(phi) Rz(psi) as a 3x3 array."""
    cf, sf, cp, sp = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    A = np.empty((3, 3))
    A[0, 0], A[0, 1], A[0, 2] = cp, -sp, 0.0
    A[1, 0], A[1, 1], A[1, 2] = cf * sp, cf * cp, -sf
    A[2, 0], A[2, 1], A[2, 2] = sf * sp, sf * cp, cf
    return A


@njit(cache=True)
def _centre_point(kind, cx, cy, cz, rm, t):
    if kind == ROLLER:
        return cx - rm * math.sin(t), cy, cz + rm * math.cos(t)
    return cx + t, cy, cz


@njit(cache=True)
def contact_point(kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma):
    """Contact of the cone (wheelset centre c, rotation A) with one support.

    Returns (gap, P, n, t1, t2): gap < 0 means penetration; P the contact point; n the unit
    normal from the support into the wheel; t1 rolling direction, t2 = n x t1.
    (`contact_point_scalars` with the vectors as arrays.)
    """
    (gap, px, py, pz, nx, ny, nz, t1x, t1y, t1z, t2x, t2y, t2z) = contact_point_scalars(
        kind, sigma, alpha, centre[0], centre[1], centre[2], rm, rc, c[0], c[1], c[2],
        A[0, 1], A[1, 1], A[2, 1], r0, e0, gamma)
    n = np.empty(3)
    n[0], n[1], n[2] = nx, ny, nz
    P = np.empty(3)
    P[0], P[1], P[2] = px, py, pz
    t1 = np.empty(3)
    t1[0], t1[1], t1[2] = t1x, t1y, t1z
    t2 = np.empty(3)
    t2[0], t2[1], t2[2] = t2x, t2y, t2z
    return gap, P, n, t1, t2


@njit(cache=True, inline="always")
def _cone_distance_s(qx, qy, qz, c0, c1, c2, e20, e21, e22, sigma, r0, e0, gamma, cg):
    wx, wy, wz = qx - c0, qy - c1, qz - c2
    s = wx * e20 + wy * e21 + wz * e22
    rho = math.sqrt(max(wx * wx + wy * wy + wz * wz - s * s, 0.0))
    return (rho - r0 + gamma * (sigma * s - e0)) * cg


@njit(cache=True)
def contact_point_scalars(kind, sigma, alpha, cx, cy, cz, rm, rc, c0, c1, c2, e20, e21, e22, r0,
                          e0, gamma):
    """`contact_point` on scalars, without an array: support centre (cx, cy, cz), wheelset
    centre (c0, c1, c2), axle direction e2 = A e_y = (e20, e21, e22). Returns (gap, P, n, t1,
    t2) as 13 floats (the arithmetic of `contact_point`, which calls it: bitwise the same)."""
    cg = 1.0 / math.sqrt(1.0 + gamma * gamma)
    if kind == ROLLER:
        t, h = alpha, 1e-4
    else:
        t, h = c0 - cx, 1e-4
    for _ in range(3):
        qx, qy, qz = _centre_point(kind, cx, cy, cz, rm, t - h)
        dm = _cone_distance_s(qx, qy, qz, c0, c1, c2, e20, e21, e22, sigma, r0, e0, gamma, cg)
        qx, qy, qz = _centre_point(kind, cx, cy, cz, rm, t)
        d0 = _cone_distance_s(qx, qy, qz, c0, c1, c2, e20, e21, e22, sigma, r0, e0, gamma, cg)
        qx, qy, qz = _centre_point(kind, cx, cy, cz, rm, t + h)
        dp = _cone_distance_s(qx, qy, qz, c0, c1, c2, e20, e21, e22, sigma, r0, e0, gamma, cg)
        d2 = (dp - 2.0 * d0 + dm) / (h * h)
        # the contact is the *stationary* point of D (common normal, m . Q'(t) = 0). With a crown
        # radius larger than the roller radius (rm < 0) it is a maximum of D along the circle,
        # so the sign of d2 must not stop the iteration; only a degenerate d2 = 0 does.
        if d2 == 0.0:
            break
        t -= 0.5 * (dp - dm) / h / d2
    qx, qy, qz = _centre_point(kind, cx, cy, cz, rm, t)
    D = _cone_distance_s(qx, qy, qz, c0, c1, c2, e20, e21, e22, sigma, r0, e0, gamma, cg)
    # radial unit vector of the wheel through Q and the cone normal
    wx, wy, wz = qx - c0, qy - c1, qz - c2
    s = wx * e20 + wy * e21 + wz * e22
    rx, ry, rz = wx - s * e20, wy - s * e21, wz - s * e22
    rho = math.sqrt(rx * rx + ry * ry + rz * rz)
    rx, ry, rz = rx / rho, ry / rho, rz / rho
    n0 = -(rx + sigma * gamma * e20) * cg
    n1 = -(ry + sigma * gamma * e21) * cg
    n2 = -(rz + sigma * gamma * e22) * cg
    f = 0.5 * (rc + D)
    # t1 = e_y x n / |.|, t2 = n x t1
    inv = 1.0 / math.sqrt(n2 * n2 + n0 * n0)
    t10, t11, t12 = n2 * inv, 0.0, -n0 * inv
    return (D - rc, qx + f * n0, qy + f * n1, qz + f * n2, n0, n1, n2, t10, t11, t12,
            n1 * t12 - n2 * t11, n2 * t10 - n0 * t12, n0 * t11 - n1 * t10)


@njit(cache=True)
def wheelset_angular_velocity(phi, phi_t, psi_t):
    """omega = phi_t e_x + psi_t Rx(phi) e_z (spin excluded)."""
    w = np.empty(3)
    w[0], w[1], w[2] = phi_t, -math.sin(phi) * psi_t, math.cos(phi) * psi_t
    return w


def contact_geometry(layout: SupportLayout, k: int, pose, x_ws: float, r0: float, e0: float,
                     gamma: float):
    """Python convenience wrapper: gap, P, n, t1, t2 of support k for pose (z, y, phi, psi)."""
    z, y, phi, psi = (float(v) for v in pose)
    c = np.array([x_ws, y, z])
    A = wheelset_rotation(phi, psi)
    return contact_point(int(layout.kind[k]), float(layout.sigma[k]), float(layout.alpha[k]),
                         layout.centre[k], float(layout.rm[k]), float(layout.rc[k]), c, A,
                         r0, e0, gamma)
