"""Surface irregularities fed into the contact kinematics: roller out-of-roundness, wheel flats,
roughness profiles along the roller circumference.

Each is a radius deviation dr(theta) (m, positive = more material) of the roller or the wheel at the
material angle theta of the contact point. The contact gap becomes gap - dr_roller + dip_wheel
(MODEL.md section 4); the contact point and the normal are those of the round bodies (deviations
are micrometres to a millimetre, the radii 175 and 460 mm).

Material angles: a body turning at angular velocity omega about e_y carries the material point seen
at geometric angle theta_c (atan2 of the x and z components of the contact point relative to the
axis) at time t with theta = theta_c - omega t.

* harmonics (out-of-roundness, eccentricity = order 1, polygonisation = order n):
  dr = sum_j A_j cos(n_j theta + phase_j)
* wheel flat of depth d and length L centred at angle theta_f (the usual rounded dip):
  dip = d/2 (1 + cos(2 pi s / L)) for |s| < L/2, s = r0 * wrap(theta - theta_f) the arc length
* roughness table (angle in [0, 2 pi), dr): periodic linear interpolation.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def wrap(theta):
    """Angle in (-pi, pi]."""
    return theta - TWO_PI * math.floor((theta + math.pi) / TWO_PI)


@njit(cache=True)
def harmonic_deviation(theta, harm):
    """sum_j A_j cos(n_j theta + phase_j); harm rows (A, n, phase)."""
    s = 0.0
    for j in range(harm.shape[0]):
        if harm[j, 0] != 0.0:
            s += harm[j, 0] * math.cos(harm[j, 1] * theta + harm[j, 2])
    return s


@njit(cache=True)
def flat_dip(theta, radius, depth, length, theta_f):
    """Radius reduction of a wheel flat (m) at material angle theta."""
    if depth <= 0.0 or length <= 0.0:
        return 0.0
    s = radius * wrap(theta - theta_f)
    if abs(s) >= 0.5 * length:
        return 0.0
    return 0.5 * depth * (1.0 + math.cos(TWO_PI * s / length))


@njit(cache=True)
def table_deviation(theta, table_theta, table_dr):
    """Periodic linear interpolation of a roughness table over [0, 2 pi)."""
    n = table_theta.shape[0]
    if n == 0:
        return 0.0
    th = theta - TWO_PI * math.floor(theta / TWO_PI)
    return np.interp(th, np.concatenate((table_theta, table_theta[:1] + TWO_PI)),
                     np.concatenate((table_dr, table_dr[:1])))


MAX_ROUGHNESS = 0.01   # m, |dr| allowed in a roughness table (the contact excitation's bound)


def load_roughness(path):
    """Read a roughness file: two columns, angle (rad) and radius deviation (m), separated by
    spaces, tabs or commas; '#' starts a comment. At least two rows, angles strictly increasing
    within [0, 2 pi), |dr| < MAX_ROUGHNESS. Every error names the file and the line."""
    th, dr = [], []
    with open(path, encoding="utf-8") as fh:
        for n, line in enumerate(fh, 1):
            text = line.split("#", 1)[0].replace(",", " ").split()
            if not text:
                continue
            if len(text) != 2:
                raise ValueError(f"roughness file {path}, line {n}: need two columns (angle rad, "
                                 f"dr m), got {len(text)}")
            try:
                a, d = float(text[0]), float(text[1])
            except ValueError:
                raise ValueError(f"roughness file {path}, line {n}: not two numbers: "
                                 f"{line.strip()!r}") from None
            if not (math.isfinite(a) and math.isfinite(d)):
                raise ValueError(f"roughness file {path}, line {n}: values must be finite")
            if not 0.0 <= a < TWO_PI:
                raise ValueError(f"roughness file {path}, line {n}: angle {a:g} rad outside [0, 2 pi)")
            if th and a <= th[-1]:
                raise ValueError(f"roughness file {path}, line {n}: angle {a:g} rad does not "
                                 f"increase (previous {th[-1]:g} rad)")
            if not abs(d) < MAX_ROUGHNESS:
                raise ValueError(f"roughness file {path}, line {n}: dr = {d:g} m outside "
                                 f"(-{MAX_ROUGHNESS:g}, {MAX_ROUGHNESS:g}) m")
            th.append(a)
            dr.append(d)
    if len(th) < 2:
        raise ValueError(f"roughness file {path}: need at least two rows (angle rad, dr m), "
                         f"got {len(th)}")
    return np.array(th, dtype=float), np.array(dr, dtype=float)
