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

Many harmonics (a roughness spectrum realised down to millimetre wavelengths has several hundred
orders per body) are evaluated from a periodic table instead of the direct sum: `tabulate` samples
the sum and its angle derivative once, exactly, on a uniform grid of TABLE_NODES points per
circumference (an inverse FFT), and `harmonic_deviation` interpolates that table with a cubic
Hermite polynomial (value and slope at both neighbouring nodes): O(1) per evaluation whatever the
number of harmonics. Interpolation error for an order n with amplitude A: at most
A (2 pi n / N)^4 / 384 (N nodes; the Hermite remainder f^(4) h^4 / 384): for n = 920 (a 3.15 mm
wavelength on a 460 mm wheel) and N = 2^14, 3.9e-5 A.

The contact filter (`contact_filter`) is the attenuation of roughness by the finite contact patch:
the model's contact is a point (the gap at one point), so the filter is applied to the amplitudes
of the realised roughness (model/monitoring/bench.py), once.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def wrap(theta):
    """Angle in (-pi, pi]."""
    return theta - TWO_PI * math.floor((theta + math.pi) / TWO_PI)


TABLE_NODES = 2 ** 14     # nodes per circumference of a tabulated harmonic set (`tabulate`)
TABLE_MIN_HARMONICS = 16  # a contact with more harmonics than this is tabulated


@njit(cache=True)
def harmonic_deviation(theta, harm):
    """sum_j A_j cos(n_j theta + phase_j); harm rows (A, n, phase), or a periodic table made by
    `tabulate` (first row (0, -N, 0), then N rows (dr, d dr / d theta, 0) at theta_i = 2 pi i / N),
    interpolated by a cubic Hermite polynomial."""
    if harm.shape[0] > 0 and harm[0, 1] < 0.0:
        nn = int(-harm[0, 1])
        h = TWO_PI / nn
        u = (theta - TWO_PI * math.floor(theta / TWO_PI)) / h
        i = int(u)
        if i >= nn:
            i = nn - 1
        x = u - i
        i1 = i + 1 if i + 1 < nn else 0
        p0, m0 = harm[1 + i, 0], harm[1 + i, 1] * h
        p1, m1 = harm[1 + i1, 0], harm[1 + i1, 1] * h
        y = 1.0 - x
        return (p0 * (1.0 + 2.0 * x) + m0 * x) * y * y + (p1 * (3.0 - 2.0 * x) - m1 * y) * x * x
    s = 0.0
    for j in range(harm.shape[0]):
        if harm[j, 0] != 0.0:
            s += harm[j, 0] * math.cos(harm[j, 1] * theta + harm[j, 2])
    return s


def tabulate(rows, nodes=TABLE_NODES):
    """The periodic table of a harmonic set for `harmonic_deviation`: rows (A, n, phase) (zero
    amplitude rows are padding) -> array (nodes + 1, 3), first row (0, -nodes, 0), then the exact
    sum and its angle derivative at theta_i = 2 pi i / nodes (inverse real FFT). Orders must be
    integers below nodes / 2."""
    rows = np.asarray(rows, float).reshape(-1, 3)
    rows = rows[rows[:, 0] != 0.0]
    order = np.rint(rows[:, 1]).astype(int)
    if np.any(order < 1) or np.any(order >= nodes // 2) or np.any(order != rows[:, 1]):
        raise ValueError(f"tabulate: orders must be integers in [1, {nodes // 2 - 1}]")
    spec = np.zeros(nodes // 2 + 1, complex)
    np.add.at(spec, order, 0.5 * nodes * rows[:, 0] * np.exp(1j * rows[:, 2]))
    out = np.zeros((nodes + 1, 3))
    out[0, 1] = -float(nodes)
    out[1:, 0] = np.fft.irfft(spec, nodes)
    out[1:, 1] = np.fft.irfft(1j * np.arange(spec.size) * spec, nodes)
    return out


def tabulate_contacts(harm, nodes=TABLE_NODES):
    """A harmonic array (contacts, H, 3) -> the tables (contacts, nodes + 1, 3) when H exceeds
    TABLE_MIN_HARMONICS (a contact without harmonics gets a zero table); else unchanged."""
    if harm.shape[1] <= TABLE_MIN_HARMONICS:
        return harm
    return np.ascontiguousarray(np.array([tabulate(h, nodes) for h in harm]))


def contact_filter(wavelength, a, b, alpha=0.5):
    """Power attenuation |H|^2 of roughness of this wavelength (m) by an elliptic contact patch
    with semi-axes a (rolling direction) and b (lateral), m: Remington's analytical filter
    (Remington 1987, "Wheel/rail rolling noise, I: Theoretical analysis", J. Acoust. Soc. Am.
    81(6), 1805-1823; Thompson 2009, "Railway Noise and Vibration", Elsevier, section 5.4)

        |H(ka)|^2 = 4 / (alpha' (ka)^2) * integral_0^atan(alpha') J1(ka sec psi)^2 d psi,

    k = 2 pi / wavelength, alpha' = alpha b / a. It is the patch average 2 J1(K a)/(K a) of a
    two-dimensional roughness component of wavenumber K = k sec psi, averaged over lateral
    wavenumbers spread uniformly up to alpha k (alpha: lateral correlation of the roughness); the
    elliptic patch follows from the circular one by scaling the lateral coordinate by b / a.
    Limits: 1 for ka -> 0; 4 / (pi sqrt(1 + alpha'^2) (ka)^3) for ka >> 1."""
    lam = np.atleast_1d(np.asarray(wavelength, float))
    ap = alpha * b / a
    out = np.empty(lam.shape)
    for i, L in enumerate(lam):
        ka = 2.0 * math.pi / L * a
        out[i] = 1.0 if ka < 1e-6 else _remington(float(ka), float(ap))
    return out if np.ndim(wavelength) else float(out[0])


@functools.lru_cache(maxsize=1 << 16)
def _remington(ka, ap):
    """`contact_filter` at one ka and alpha' (kept: the data set's cases of one operating point
    and unit share their patch, so every case after the first finds its orders here)."""
    from scipy import integrate, special
    val, _ = integrate.quad(lambda p: special.j1(ka / math.cos(p)) ** 2, 0.0, math.atan(ap),
                            limit=400)
    return 4.0 * val / (ap * ka * ka)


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
