"""All contact forces on one wheelset: Hertz normal force, creep (FASTSIM) or regularised Coulomb
friction, and the flange force. Equations: `model/MODEL.md`, section 4.

`WheelsetContact` is built once from the geometry and the material data (the Hertz and Kalker
constants of every contact are fixed by the reference curvatures); its `forces` method, and the
compiled `wheelset_forces` behind it, return the resultant force and moment about the wheelset
centre for a pose (z, y, phi, psi) and its rate. Both the Exudyn model and the independent
reference ODE call this, so they share one validated force law.

Contact geometry: the cone on tubes of `contact.geometry` (Hertz and Kalker constants fixed per
support by the reference curvatures), or, with ``profile`` (a
`contact.profile_search.ProfileGeometry`), the 3D profile search with up to two candidates per
support and their Hertz and Kalker constants from their own curvatures at every evaluation
(`profile_candidates`; model/PROFILES.md). Both go through the same contact law (`_contact_load`).

The Exudyn model's compiled call is built per variant (`bogie_kernel`: each wheelset's creep law
and geometry, irregularities or not, roller bearings or not, as constants of the call): numba
compiles only the kernels a case uses, and caches each variant on disk.

Tangential laws (``tangential``; their facts -- kernel mode, creep-driven, free-rolling, limits --
are the registry `contact.creep_laws`, which `_contact_load` dispatches on):
  ``"fastsim"``  creepages from the relative velocity at the contact point divided by the speed V,
                Kalker's FASTSIM (the driven wheelset on rollers or on a track);
  ``"fastrip"``  the same creepages, FaStrip (strip theory + FASTSIM slip direction,
                `contact/fastrip.py`): closer to Kalker's exact theory in partial slip;
  ``"exact_table"`` the same creepages, Kalker's exact theory by table look-up for the rig's
                cone-on-roller ellipse (`contact/exact_table.py`; refuses other a/b, Poisson
                ratios and real profiles);
  ``"coulomb"``  F_t = -mu N v_t / sqrt(|v_t|^2 + v_eps^2) (the rear wheelset standing on its rails:
                creepage is undefined at V = 0); slope mu N / v_eps at rest;
  ``"none"``     frictionless (energy-conservation tests).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from contact import geometry as geo
from contact import creep_laws as cl
from contact.hertz import hertz_ellipse
from contact import irregularities as irr
from contact.kalker import creep_coefficients, creep_coefficients_nb
from contact import profile_search as psr
from contact import hertz_table
from contact.bearing import DEFECT_COLUMNS as NDC, _bearing_core

TANGENTIAL = {name: law.mode for name, law in cl.LAWS.items()}   # name -> kernel mode (contact/creep_laws.py)
FASTSIM, FASTRIP, EXACT_TABLE, COULOMB = cl.FASTSIM, cl.FASTRIP, cl.EXACT_TABLE, cl.COULOMB
CREEP_DRIVEN = cl.CREEP_DRIVEN
REC = ("N", "approach", "xi", "eta", "spin", "Fx", "Fy", "Mz", "a", "b", "Px", "Py", "Pz")
NREC = len(REC)

# The contact geometry of a compiled variant (`wheelset_forces`' argument ``geometry``): the cone
# on tubes of contact.geometry, or the 3D profile search
CONE, PROFILES = 0, 1


@njit(cache=True)
def flange_force(u, stiffness, clearance):
    """Ahmadian-Yang piecewise-linear flange force on the wheelset for lateral position u."""
    if u > clearance:
        return -stiffness * (u - clearance)
    if u < -clearance:
        return -stiffness * (u + clearance)
    return 0.0


@njit(cache=True)
def regularised_coulomb(vt1, vt2, normal_force, mu, v_eps):
    """Regularised Coulomb friction: F = -mu N v / sqrt(|v|^2 + v_eps^2) (components t1, t2)."""
    s = mu * normal_force / math.sqrt(vt1 * vt1 + vt2 * vt2 + v_eps * v_eps)
    return -s * vt1, -s * vt2


@njit(cache=True)
def support_series_force(d, kh, ks):
    """Normal force of a Hertz contact N = kh d_H^1.5 in series with a linear support spring
    N = ks d_s, for the total approach d = d_H + d_s > 0 (ks <= 0: rigid support, d_H = d).
    d_H solves x + (kh / ks) x^1.5 = d; the left side is convex and increasing, so Newton from
    x = d (an upper bound) decreases monotonically to the root."""
    if ks <= 0.0:
        return kh * d * math.sqrt(d)
    c = kh / ks
    x = d
    for _ in range(100):
        r = math.sqrt(x)
        g = x + c * x * r - d
        dx = g / (1.0 + 1.5 * c * r)
        x -= dx
        if dx <= 1e-15 * x:
            break
    return kh * x * math.sqrt(x)


@njit(cache=True)
def _contact_load(gap, px, py, pz, nx_, ny_, nz_, t1x, t1y, t1z, t2x, t2y, t2z, kh_k, a1_k, b1_k,
                  l1_k, l2_k, l3_k, rx, ry, rz, vz, vy, wt0, wt1, wt2, sx, sz, os, vsx_k, V, mu,
                  cn, v_eps, mode, nx, ny, klin, ks):
    """Normal and tangential force of one contact, all in scalars (a call without arrays costs
    no reference counting): gap (irregularities included), point P - c = (rx, ry, rz), frame n,
    t1, t2, Hertz constant kh_k, semi-axes a1_k, b1_k at 1 N, FASTSIM flexibilities l*_k per unit
    a; wheelset rates (vz, vy) and total angular velocity wt; P relative to the support axis
    (sx, sz), its rate os and the support's x-speed vsx_k. Returns (N, approach, xi, eta, spin,
    Fx, Fy, Mz, a, b, F (3)); N = 0 for an open or unloaded contact."""
    if gap >= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dlt = -gap
    # material velocities at P: wheel and support
    vw0 = wt1 * rz - wt2 * ry
    vw1 = wt2 * rx - wt0 * rz + vy
    vw2 = wt0 * ry - wt1 * rx + vz
    dv0 = vw0 - os * sz - vsx_k
    dv1 = vw1
    dv2 = vw2 + os * sx
    vn = dv0 * nx_ + dv1 * ny_ + dv2 * nz_
    if klin > 0.0:
        N = klin * dlt - cn * vn
    else:
        N = support_series_force(dlt, kh_k, ks) - cn * vn
    if N <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    a = a1_k * N ** (1.0 / 3.0)
    b = b1_k * N ** (1.0 / 3.0)
    v1 = dv0 * t1x + dv1 * t1y + dv2 * t1z
    v2 = dv0 * t2x + dv1 * t2y + dv2 * t2z
    fx, fy, mz = 0.0, 0.0, 0.0
    xi, eta, spin = 0.0, 0.0, 0.0
    if CREEP_DRIVEN[mode]:       # creep laws: creepages and spin over V
        xi, eta = v1 / V, v2 / V
        spin = (wt0 * nx_ + (wt1 - os) * ny_ + wt2 * nz_) / V
        la, lb, lc = l1_k * a, l2_k * a, l3_k * a
        fx, fy, mz = creep_forces(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny)
    elif mode == COULOMB:
        fx, fy = regularised_coulomb(v1, v2, N, mu, v_eps)
    F0 = N * nx_ + fx * t1x + fy * t2x
    F1 = N * ny_ + fx * t1y + fy * t2y
    F2 = N * nz_ + fx * t1z + fy * t2z
    return N, dlt, xi, eta, spin, fx, fy, mz, a, b, F0, F1, F2


# packed profile constants (`ProfileContact.pack`): a header, the supports' crown radii, then the
# wheel, support and Hertz tables
_PH = 9   # stride h e_star nu Gk n_sup len_W len_S len_H


@njit(cache=True)
def profile_candidates(k, kind, sigma, centre, c, A, prof, cand, mat):
    """Contact candidates of support k from the profile search (`contact.profile_search`) with
    their Hertz and Kalker constants from the candidate's own curvatures: cand[j] the CAND
    columns, mat[j] = (K_H, a1, b1, L1/a, L2/a, L3/a) (as the arrays kh, a1, ... of the cone).
    Returns the number of candidates."""
    stride, h, es, nu, gk = int(prof[0]), prof[1], prof[2], prof[3], prof[4]
    ns, lw, ls, lh = int(prof[5]), int(prof[6]), int(prof[7]), int(prof[8])
    o = _PH + ns
    W = prof[o:o + lw]
    S = prof[o + lw:o + lw + ls]
    H = prof[o + lw + ls:o + lw + ls + lh]
    nc = psr.search(kind, sigma, centre, prof[_PH + k], h, c, A, W, S, stride, cand)
    for j in range(nc):
        kh, a1, b1 = hertz_table.constants(cand[j, 13], cand[j, 14], es, H)
        c11, c22, c23, _ = creep_coefficients_nb(a1 / b1, nu)
        mat[j, 0], mat[j, 1], mat[j, 2] = kh, a1, b1
        mat[j, 3] = 8.0 / (3.0 * gk * c11)
        mat[j, 4] = 8.0 / (3.0 * gk * c22)
        mat[j, 5] = math.pi * math.sqrt(a1 / b1) / (4.0 * gk * c23)
    return nc


# ---------------------------------------------------------------------------------------------
# Choices made when the contact call is compiled. A compiled caller that passes the creep-law
# mode, the geometry (CONE, PROFILES) or the irregularity flag as a constant (numba types a
# constant argument as a Literal: the variants of `bogie_kernel` and `wheelset_kernel`) compiles
# only the code of its choice: a cone case with FASTSIM never compiles the profile search,
# FaStrip or the exact-theory table. A value known only at run time (a direct call of
# `wheelset_forces` from Python) compiles every choice and picks one per call.


def creep_forces(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny):
    """(Fx, Fy, Mz) of the creep-driven law ``mode`` from its registered kernel
    (contact/creep_laws.py; arguments as `contact.fastsim.fastsim_kernel`), zeros for a law
    without one (none, coulomb). Callable from Python and from compiled code."""
    kernel = cl.by_mode(mode).kernel_function()
    if kernel is None:
        return 0.0, 0.0, 0.0
    return kernel(a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny)


def _law_call(kernel):
    """creep_forces with ``kernel`` (None: zeros), as the function numba compiles."""
    if kernel is None:
        def impl(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny):
            return 0.0, 0.0, 0.0
    else:
        def impl(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny):
            return kernel(a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny)
    return impl


def _law_chain(laws):
    """creep_forces for a mode known at run time: the kernels of ``laws`` tried in turn."""
    if not laws:
        return njit(_law_call(None))
    m, kernel, rest = laws[0].mode, laws[0].kernel_function(), _law_chain(laws[1:])

    def impl(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny):
        if mode == m:
            return kernel(a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny)
        return rest(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny)
    return njit(impl)


@overload(creep_forces, prefer_literal=True, inline="always")
def _creep_forces_compiled(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny):
    if isinstance(mode, types.IntegerLiteral):
        return _law_call(cl.by_mode(mode.literal_value).kernel_function())
    chain = _law_chain([law for law in cl.LAWS.values() if law.kernel])

    def impl(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny):
        return chain(mode, a, b, xi, eta, spin, N, mu, la, lb, lc, nx, ny)
    return impl


def support_candidates(geometry, k, kind, sigma, centre, c, A, prof, cand, mat):
    """The number of contact candidates of support k: PROFILES (or, for a run-time geometry, a
    non-empty prof) runs the profile search, `profile_candidates`, into cand, mat; CONE: 1 (the
    cone's one candidate is `candidate`'s own contact point)."""
    if geometry == PROFILES or (geometry != CONE and prof.shape[0] > 0):
        return profile_candidates(k, kind[k], sigma[k], centre[k], c, A, prof, cand, mat)
    return 1


@overload(support_candidates, prefer_literal=True, inline="always")
def _support_candidates_compiled(geometry, k, kind, sigma, centre, c, A, prof, cand, mat):
    choice = geometry.literal_value if isinstance(geometry, types.IntegerLiteral) else None
    if choice == PROFILES:
        def impl(geometry, k, kind, sigma, centre, c, A, prof, cand, mat):
            return profile_candidates(k, kind[k], sigma[k], centre[k], c, A, prof, cand, mat)
    elif choice == CONE:
        def impl(geometry, k, kind, sigma, centre, c, A, prof, cand, mat):
            return 1
    else:
        def impl(geometry, k, kind, sigma, centre, c, A, prof, cand, mat):
            if prof.shape[0] > 0:
                return profile_candidates(k, kind[k], sigma[k], centre[k], c, A, prof, cand, mat)
            return 1
    return impl


@njit(cache=True, inline="always")
def cone_candidate(k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh, a1, b1,
                   l1a, l2a, l3a):
    """The one contact candidate of support k for the cone on tubes (`contact.geometry`):
    (gap, P (3), n (3), t1 (3), t2 (3), K_H, a1, b1, L1/a, L2/a, L3/a), the constants those of
    the reference curvatures (kh[k], ...)."""
    (gap, px, py, pz, nx, ny, nz, t1x, t1y, t1z, t2x, t2y, t2z) = geo.contact_point_scalars(
        kind[k], sigma[k], alpha[k], centre[k, 0], centre[k, 1], centre[k, 2], rm[k], rc[k],
        c[0], c[1], c[2], A[0, 1], A[1, 1], A[2, 1], r0, e0, gamma)
    return (gap, px, py, pz, nx, ny, nz, t1x, t1y, t1z, t2x, t2y, t2z,
            kh[k], a1[k], b1[k], l1a[k], l2a[k], l3a[k])


@njit(cache=True, inline="always")
def profile_candidate(j, cand, mat):
    """Candidate j of the profile search (cand, mat of `profile_candidates`) in the layout of
    `cone_candidate`."""
    return (cand[j, 0], cand[j, 1], cand[j, 2], cand[j, 3], cand[j, 4], cand[j, 5], cand[j, 6],
            cand[j, 7], cand[j, 8], cand[j, 9], cand[j, 10], cand[j, 11], cand[j, 12],
            mat[j, 0], mat[j, 1], mat[j, 2], mat[j, 3], mat[j, 4], mat[j, 5])


def candidate(geometry, j, k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh, a1, b1,
              l1a, l2a, l3a, prof, cand, mat):
    """Contact candidate j of support k as (gap, P, n, t1, t2, K_H, a1, b1, L1/a, L2/a, L3/a):
    geometry CONE `cone_candidate`, PROFILES `profile_candidate` (after `support_candidates`);
    any other value: PROFILES if the packed profile constants prof are not empty."""
    if geometry == PROFILES or (geometry != CONE and prof.shape[0] > 0):
        return profile_candidate(j, cand, mat)
    return cone_candidate(k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh, a1, b1,
                          l1a, l2a, l3a)


@overload(candidate, prefer_literal=True, inline="always")
def _candidate_compiled(geometry, j, k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma,
                        kh, a1, b1, l1a, l2a, l3a, prof, cand, mat):
    choice = geometry.literal_value if isinstance(geometry, types.IntegerLiteral) else None
    if choice == PROFILES:
        def impl(geometry, j, k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh, a1,
                 b1, l1a, l2a, l3a, prof, cand, mat):
            return profile_candidate(j, cand, mat)
    elif choice == CONE:
        def impl(geometry, j, k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh, a1,
                 b1, l1a, l2a, l3a, prof, cand, mat):
            return cone_candidate(k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh,
                                  a1, b1, l1a, l2a, l3a)
    else:
        def impl(geometry, j, k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh, a1,
                 b1, l1a, l2a, l3a, prof, cand, mat):
            if prof.shape[0] > 0:
                return profile_candidate(j, cand, mat)
            return cone_candidate(k, kind, sigma, alpha, centre, rm, rc, c, A, r0, e0, gamma, kh,
                                  a1, b1, l1a, l2a, l3a)
    return impl


@njit(cache=True)
def _irregular_gap(gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s, harm_w, flat,
                   rough_th, rough_dr):
    """The gap of contact k's candidate at (px, pz) with the support's out-of-roundness
    (harmonics, roughness table) and the wheel's (harmonics, flat) at time t."""
    if harm_s.shape[1] > 0 or rough_th.shape[0] > 0:     # support out-of-roundness
        th = math.atan2(px - centre[k, 0], pz - centre[k, 2]) - omega_s[k] * t
        gap -= irr.harmonic_deviation(th, harm_s[k]) + \
            irr.table_deviation(th, rough_th, rough_dr[k])
    if harm_w.shape[1] > 0 or flat[k, 0] > 0.0:          # wheel out-of-roundness, flat
        thw = math.atan2(px - c[0], pz - c[2]) - Omega * t
        gap += irr.flat_dip(thw, r0, flat[k, 0], flat[k, 1], flat[k, 2]) - \
            irr.harmonic_deviation(thw, harm_w[k])
    return gap


def irregular_gap(irregular, gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s, harm_w,
                  flat, rough_th, rough_dr):
    """`_irregular_gap`; irregular = 0: the case has no irregularity (the gap unchanged, the
    irregularities not compiled)."""
    if irregular == 0:
        return gap
    return _irregular_gap(gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s, harm_w, flat,
                          rough_th, rough_dr)


@overload(irregular_gap, prefer_literal=True, inline="always")
def _irregular_gap_compiled(irregular, gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s,
                            harm_w, flat, rough_th, rough_dr):
    if isinstance(irregular, types.IntegerLiteral) and irregular.literal_value == 0:
        def impl(irregular, gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s, harm_w,
                 flat, rough_th, rough_dr):
            return gap
    else:
        def impl(irregular, gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s, harm_w,
                 flat, rough_th, rough_dr):
            return _irregular_gap(gap, k, px, pz, c, centre, omega_s, Omega, t, r0, harm_s,
                                  harm_w, flat, rough_th, rough_dr)
    return impl


def has_irregularities(harm_s, harm_w, flat, rough_th):
    """1 if a wheelset's contacts have any irregularity (support or wheel harmonics, a roughness
    table, a wheel flat), else 0: the ``irregular`` flag of its compiled variant."""
    return int(harm_s.shape[1] > 0 or harm_w.shape[1] > 0 or len(rough_th) > 0
               or bool(np.any(np.asarray(flat)[:, 0] > 0.0)))


@njit(cache=True)
def wheelset_forces(q4, v4, x_ws, kind, sigma, alpha, centre, rm, rc, omega_s, kh, a1, b1,
                    l1a, l2a, l3a, r0, e0, gamma, Omega, V, mu, cn, v_eps, kf, cf, mode,
                    nx, ny, klin, ks, t, vsx, harm_s, harm_w, flat, rough_th, rough_dr,
                    out_f, out_m, rec, prof, geometry=-1, irregular=-1):
    """Resultant contact force out_f and moment out_m (about the wheelset centre, global axes).

    q4 = (z, y, phi, psi), v4 their rates. rec[k] receives the REC quantities of contact k.
    klin > 0 replaces the Hertz law by a linear contact spring N = klin * approach (tests).
    ks > 0: the support (roller, rail) yields along the contact normal like a linear spring ks in
    series with the Hertz contact (`support_series_force`); ks = 0: rigid support.
    t: time (for the material angles of irregularities); vsx[k]: x-velocity of support k's surface
    (a rail seen from a bogie moving at V: -V); harm_s[k], harm_w[k]: harmonic radius deviations
    (rows A, n, phase) of support k and of the wheel at contact k; flat[k] = (depth, length,
    angle) of a wheel flat; rough_th, rough_dr[k]: roughness table of support k.
    prof: packed profile constants (`ProfileContact.pack`); empty: the cone on tubes of
    `contact.geometry` with the constant kh, a1, ... per support. With profiles every support has
    up to two candidates (tread, flange) with their own Hertz and Kalker constants; rec[k] then
    holds the sums of N, Fx, Fy, Mz over them and the approach, creepages, semi-axes and contact
    point of the one with the largest N (of the smallest gap if none is loaded).
    geometry (CONE, PROFILES) and irregular (0: no irregularity at any contact, 1: some) as
    constants of a compiled caller, with a constant mode, compile only that variant's code
    (`bogie_kernel`); the defaults (-1), or values known at run time, compile every law and
    geometry and decide from mode, prof and the irregularity arrays.
    Returns the flange force (N, along e_y).
    """
    z, y, phi, psi = q4[0], q4[1], q4[2], q4[3]
    c = np.empty(3)
    c[0], c[1], c[2] = x_ws, y, z
    A = geo.wheelset_rotation(phi, psi)
    e2 = A[:, 1]
    # omega (geo.wheelset_angular_velocity, spin excluded) on scalars, plus the spin
    w0, w1, w2 = v4[2], -math.sin(phi) * v4[3], math.cos(phi) * v4[3]
    wt0, wt1, wt2 = w0 + Omega * e2[0], w1 + Omega * e2[1], w2 + Omega * e2[2]
    for i in range(3):
        out_f[i] = 0.0
        out_m[i] = 0.0
    nrow = psr.NC_MAX if prof.shape[0] > 0 else 0
    cand = np.empty((nrow, psr.NCAND))
    mat = np.empty((nrow, 6))
    for k in range(kind.shape[0]):
        for j in range(NREC):
            rec[k, j] = 0.0
        ncand = support_candidates(geometry, k, kind, sigma, centre, c, A, prof, cand, mat)
        nbest = 0.0
        for jc in range(ncand):
            (gap, px, py, pz, nx_, ny_, nz_, t1x, t1y, t1z, t2x, t2y, t2z, kh_k, a1_k, b1_k, l1_k,
             l2_k, l3_k) = candidate(geometry, jc, k, kind, sigma, alpha, centre, rm, rc, c, A, r0,
                                     e0, gamma, kh, a1, b1, l1a, l2a, l3a, prof, cand, mat)
            if jc == 0:
                rec[k, 10], rec[k, 11], rec[k, 12] = px, py, pz
            gap = irregular_gap(irregular, gap, k, px, pz, c, centre, omega_s, Omega, t, r0,
                                harm_s, harm_w, flat, rough_th, rough_dr)
            rx, ry, rz = px - c[0], py - c[1], pz - c[2]
            (N, dlt, xi, eta, spin, fx, fy, mz, a, b, F0, F1, F2) = _contact_load(
                gap, px, py, pz, nx_, ny_, nz_, t1x, t1y, t1z, t2x, t2y, t2z, kh_k, a1_k, b1_k,
                l1_k, l2_k, l3_k, rx, ry, rz, v4[0], v4[1], wt0, wt1, wt2, px - centre[k, 0],
                pz - centre[k, 2], omega_s[k], vsx[k], V, mu, cn, v_eps, mode, nx, ny, klin, ks)
            if N <= 0.0:
                continue
            out_f[0] += F0
            out_f[1] += F1
            out_f[2] += F2
            out_m[0] += ry * F2 - rz * F1 + mz * nx_
            out_m[1] += rz * F0 - rx * F2 + mz * ny_
            out_m[2] += rx * F1 - ry * F0 + mz * nz_
            # rec[k]: sums of N, Fx, Fy, Mz; the rest from the candidate with the largest N
            rec[k, 0] += N
            rec[k, 5] += fx
            rec[k, 6] += fy
            rec[k, 7] += mz
            if N > nbest:
                nbest = N
                rec[k, 1], rec[k, 2], rec[k, 3], rec[k, 4] = dlt, xi, eta, spin
                rec[k, 8], rec[k, 9] = a, b
                rec[k, 10], rec[k, 11], rec[k, 12] = px, py, pz
    # flange: lateral position of the point (0, 0, -r0) of the wheelset relative to the support
    ff = 0.0
    if kf > 0.0:
        u = y - r0 * A[1, 2]
        ff = flange_force(u, kf, cf)
        if ff != 0.0:
            pz = -r0 * A[2, 2]
            px = -r0 * A[0, 2]
            out_f[1] += ff
            # r x (0, ff, 0) with r = (px, py, pz)
            out_m[0] += -pz * ff
            out_m[2] += px * ff
    return ff


class WheelsetContact:
    """Contacts of one wheelset with its supports, ready for repeated evaluation.

    Parameters: ``layout`` from `contact.geometry.support_layout`; wheel data r0, e0, gamma;
    material (young, poisson, shear modulus G); friction mu; ``tangential`` law; ``speed`` V
    (m/s, the surface speed of the rollers; the wheelset spin is Omega = spin_rate);
    flange stiffness and clearance; normal damping cn (N s/m); v_eps for the Coulomb law.

    ``profile``: a `contact.profile_search.ProfileGeometry` (profiled wheel and supports): the
    contacts come from the 3D profile search with the Hertz and Kalker constants of every
    candidate's own curvatures (`profile_candidates`), the support layout is the profile
    layout's, and the flange spring is off (the flange is part of the wheel profile). The
    arrays kh, a1, b1, l1a, ... then hold the constants of the centred wheelset's lowest
    candidate per support (the static start's estimate).
    """

    def __init__(self, layout, x_ws, r0, e0, gamma, young, poisson, shear_modulus, mu,
                 tangential, speed, spin_rate, roller_radius, flange_stiffness,
                 flange_clearance, normal_damping=0.0, v_eps=1e-3,
                 wheel_transverse_radius=math.inf, nx=40, ny=12, linear_stiffness=0.0,
                 rail_speed=0.0, excitation=None, support_stiffness=0.0, creep_reduction=1.0,
                 profile=None):
        law = cl.law(tangential)
        if not mu > 0:
            raise ValueError(f"mu (friction coefficient) must be > 0, got {mu!r}")
        if law.creep_driven and not speed > 0:
            raise ValueError(f"speed must be > 0 m/s for creep forces ({tangential}), got {speed!r}")
        if law.mode == COULOMB and not v_eps > 0:
            raise ValueError(f"v_eps must be > 0 m/s, got {v_eps!r}")
        if int(nx) < 2 or int(ny) < 2:
            raise ValueError(f"FASTSIM grid nx, ny must be >= 2, got {nx!r}, {ny!r}")
        if flange_stiffness < 0 or flange_clearance < 0:
            raise ValueError("flange_stiffness and flange_clearance must be >= 0")
        self.layout, self.x_ws = layout, float(x_ws)
        self.r0, self.e0, self.gamma = float(r0), float(e0), float(gamma)
        if not 0.0 < creep_reduction <= 1.0:
            raise ValueError(f"creep_reduction must be in (0, 1], got {creep_reduction!r}")
        self.creep_reduction = float(creep_reduction)
        Gk = shear_modulus * self.creep_reduction   # FASTSIM: f = k G a b C (Kalker's x k)
        self.profile = profile
        self.prof = np.zeros(0)
        if profile is not None:
            law.check_profiles()
            layout = self.layout = profile.support_layout()
            self.prof = pack_profiles(profile, young, poisson, Gk)
            flange_stiffness = 0.0
        n = layout.n
        self.kh, self.a1, self.b1 = np.empty(n), np.empty(n), np.empty(n)
        self.l1a, self.l2a, self.l3a = np.empty(n), np.empty(n), np.empty(n)
        self.curvatures = []
        for k in range(n):
            if profile is None:
                A, B = geo.hertz_curvatures(layout, k, r0, gamma, wheel_transverse_radius)
            else:
                A, B = profile.reference_curvatures(k)
            unit = hertz_ellipse(A, B, 1.0, young, poisson)
            self.kh[k] = 1.0 / unit.approach ** 1.5
            self.a1[k], self.b1[k] = unit.a, unit.b
            law.check_patch(unit.a, unit.b, poisson, name=f"contact {k}")
            c11, c22, c23, _ = creep_coefficients(unit.a, unit.b, poisson)
            self.l1a[k] = 8.0 / (3.0 * Gk * c11)
            self.l2a[k] = 8.0 / (3.0 * Gk * c22)
            self.l3a[k] = math.pi * math.sqrt(unit.a / unit.b) / (4.0 * Gk * c23)
        self.omega_s = np.array([(-speed / roller_radius if kk == geo.ROLLER else 0.0)
                                 for kk in layout.kind])
        # a rail seen from the bogie moving at rail_speed moves backwards
        self.vsx = np.array([(-rail_speed if kk == geo.RAIL else 0.0) for kk in layout.kind])
        self.set_excitation(excitation)
        self.Omega, self.V = float(spin_rate), float(speed)
        self.mu, self.cn, self.v_eps = float(mu), float(normal_damping), float(v_eps)
        self.kf, self.cf = float(flange_stiffness), float(flange_clearance)
        self.mode = law.mode
        self.law = law
        self.nx, self.ny = int(nx), int(ny)
        if linear_stiffness < 0:
            raise ValueError(f"linear_stiffness must be >= 0 N/m, got {linear_stiffness!r}")
        self.klin = float(linear_stiffness)
        if not (support_stiffness >= 0 and math.isfinite(support_stiffness)):
            raise ValueError(f"support_stiffness must be >= 0 N/m (0 = rigid), got {support_stiffness!r}")
        self.ks = float(support_stiffness)
        self.f, self.m = np.zeros(3), np.zeros(3)
        self.rec = np.zeros((n, NREC))
        L = layout
        self._pre = (self.x_ws, L.kind, L.sigma, L.alpha, np.ascontiguousarray(L.centre), L.rm,
                      L.rc, self.omega_s, self.kh, self.a1, self.b1, self.l1a, self.l2a, self.l3a,
                      self.r0, self.e0, self.gamma, self.Omega, max(self.V, 1e-12), self.mu,
                      self.cn, self.v_eps, self.kf, self.cf, self.mode, self.nx, self.ny, self.klin,
                      self.ks)
        self._post = (self.vsx, self.harm_s, self.harm_w, self.flat, self.rough_th, self.rough_dr)

    def set_excitation(self, excitation=None):
        """Irregularities (see contact/irregularities.py). ``excitation`` is a dict with optional
        keys, each a list over this wheelset's contacts selected by ``supports`` (indices or "all"):

        ``support_harmonics``: [{"supports": "all", "amplitude": m, "order": n, "phase": rad}, ...]
        ``wheel_harmonics``:   [{"wheel": "L"|"R", "amplitude": m, "order": n, "phase": rad}, ...]
        ``wheel_flat``:        {"wheel": "L"|"R", "depth": m, "length": m, "angle": rad}
        ``roughness``:         {"supports": [...], "theta": array, "dr": array}
        """
        ex = dict(excitation or {})
        n = self.layout.n
        unknown = set(ex) - {"support_harmonics", "wheel_harmonics", "wheel_flat", "roughness"}
        if unknown:
            raise ValueError(f"excitation: unknown keys {sorted(unknown)}")

        def sel(spec):
            s = spec.get("supports", "all")
            idx = list(range(n)) if s == "all" else [int(i) for i in s]
            for i in idx:
                if not 0 <= i < n:
                    raise ValueError(f"excitation supports index {i} outside 0..{n - 1}")
            return idx

        def wheel_sel(spec):
            w = spec.get("wheel", "L")
            if w not in ("L", "R"):
                raise ValueError(f"excitation wheel must be 'L' or 'R', got {w!r}")
            s = 1.0 if w == "L" else -1.0
            return [k for k in range(n) if self.layout.sigma[k] == s]

        def harm(specs, chooser):
            H = max(1, len(specs)) if specs else 0
            arr = np.zeros((n, H, 3))
            for j, spec in enumerate(specs or []):
                a, order = float(spec["amplitude"]), float(spec["order"])
                if order < 1 or order != int(order):
                    raise ValueError(f"excitation order must be a positive integer, got {order!r}")
                if not abs(a) < 0.01:
                    raise ValueError(f"excitation amplitude must lie in (-0.01, 0.01) m, got {a!r}")
                for k in chooser(spec):
                    arr[k, j] = (a, order, float(spec.get("phase", 0.0)))
            return irr.tabulate_contacts(arr)     # many harmonics: one periodic table each
        self.harm_s = harm(ex.get("support_harmonics"), sel)
        self.harm_w = harm(ex.get("wheel_harmonics"), wheel_sel)
        self.flat = np.zeros((n, 3))
        if ex.get("wheel_flat"):
            f = ex["wheel_flat"]
            d, L = float(f["depth"]), float(f["length"])
            if not (0 < d < 0.005):
                raise ValueError(f"wheel_flat depth must lie in (0, 0.005) m, got {d!r}")
            if not (0 < L < 0.2):
                raise ValueError(f"wheel_flat length must lie in (0, 0.2) m, got {L!r}")
            for k in wheel_sel(f):
                self.flat[k] = (d, L, float(f.get("angle", 0.0)))
        self.rough_th = np.zeros(0)
        self.rough_dr = np.zeros((n, 0))
        if ex.get("roughness"):
            r = ex["roughness"]
            th, dr = np.asarray(r["theta"], float), np.asarray(r["dr"], float)
            if th.shape != dr.shape or th.ndim != 1 or len(th) < 2:
                raise ValueError("roughness theta and dr must be 1-D arrays of equal length >= 2")
            self.rough_th = th
            self.rough_dr = np.zeros((n, len(th)))
            for k in sel(r):
                self.rough_dr[k] = dr
        self._post = (self.vsx, self.harm_s, self.harm_w, self.flat, self.rough_th, self.rough_dr)
        self._kernel = None

    def forces(self, q4, v4, t=0.0):
        """(force, moment about the centre, per-contact record, flange force) for pose q4, rate v4
        at time t. q4, v4: float arrays (numpy); t: float. The returned arrays are reused by the
        next call; copy them to keep them.
        """
        if self._kernel is None:      # compiled for this contact's variant only
            self._kernel = wheelset_kernel(*wheelset_variant(self))
        ff = self._kernel(q4, v4, *self._pre, t, *self._post, self.f, self.m, self.rec, self.prof)
        return self.f, self.m, self.rec, ff

    def approach_for_force(self, k, normal_force):
        """Approach (m) of contact k that carries ``normal_force``: (N / K_H)^(2/3) (Hertz), plus
        N / k_s with a flexible support."""
        if self.klin > 0:
            return normal_force / self.klin
        support = normal_force / self.ks if self.ks > 0 else 0.0
        return (normal_force / self.kh[k]) ** (2.0 / 3.0) + support

    def potential(self, q4):
        """Elastic energy stored in the normal contacts and the flange spring (J)."""
        z, y, phi, psi = (float(v) for v in q4)
        c = np.array([self.x_ws, y, z])
        A = geo.wheelset_rotation(phi, psi)
        L = self.layout
        e = 0.0
        gaps, khs = [], []
        for k in range(L.n):
            if self.profile is None:
                gaps.append(geo.contact_point(int(L.kind[k]), float(L.sigma[k]),
                                              float(L.alpha[k]), L.centre[k], float(L.rm[k]),
                                              float(L.rc[k]), c, A, self.r0, self.e0,
                                              self.gamma)[0])
                khs.append(self.kh[k])
            else:     # every candidate (its K_H varies with the pose: not a potential then)
                cand = np.zeros((psr.NC_MAX, psr.NCAND))
                mat = np.zeros((psr.NC_MAX, 6))
                nc = profile_candidates(k, int(L.kind[k]), float(L.sigma[k]), L.centre[k], c, A,
                                        self.prof, cand, mat)
                gaps += list(cand[:nc, 0])
                khs += list(mat[:nc, 0])
        for gap, kh in zip(gaps, khs):
            if gap < 0:
                if self.klin > 0:
                    e += 0.5 * self.klin * gap ** 2
                else:   # Hertz 0.4 K_H d_H^2.5 plus the support spring N^2 / (2 k_s)
                    N = support_series_force(-gap, kh, self.ks)
                    dH = (N / kh) ** (2.0 / 3.0)
                    e += 0.4 * kh * dH ** 2.5 + (0.5 * N * N / self.ks if self.ks > 0 else 0.0)
        u = y - self.r0 * A[1, 2]
        if self.kf > 0 and abs(u) > self.cf:
            e += 0.5 * self.kf * (abs(u) - self.cf) ** 2
        return e


def pack_profiles(profile, young, poisson, shear_creep):
    """The packed profile constants read by `profile_candidates`: header (stride, h, E*, nu, k G,
    number of supports, lengths of the three tables), the supports' crown radii, the wheel and
    support tables (`contact.profile_search.ProfileTable.pack`) and the Hertz table
    (`contact.hertz_table.table`)."""
    lay = profile.layout
    W, S, H = profile.wheel.pack(), profile.support.table.pack(), hertz_table.table()
    es = young / (2.0 * (1.0 - poisson * poisson))
    head = [profile.stride, profile.h, es, poisson, shear_creep, lay.n, len(W), len(S), len(H)]
    return np.ascontiguousarray(np.concatenate((np.asarray(head, float), lay.rtop, W, S, H)))


# ---------------------------------------------------------------------------------------------
# the same force law with its constants packed into one array (the hot path of the Exudyn model:
# a compiled call with four arrays instead of forty arguments costs a few microseconds less)

_NSCAL = 16   # scalars after the 4-entry header: x_ws r0 e0 gamma Omega V mu cn v_eps kf cf mode nx ny klin ks


def pack_constants(wc):
    """All constants of WheelsetContact ``wc`` in one float array (layout read by `unpack_call`)."""
    (x_ws, kind, sigma, alpha, centre, rm, rc, omega_s, kh, a1, b1, l1a, l2a, l3a, r0, e0, gamma,
     Omega, V, mu, cn, v_eps, kf, cf, mode, nx, ny, klin, ks) = wc._pre
    vsx, harm_s, harm_w, flat, rough_th, rough_dr = wc._post
    n = len(kind)
    head = [n, harm_s.shape[1], harm_w.shape[1], len(rough_th)]
    scal = [x_ws, r0, e0, gamma, Omega, V, mu, cn, v_eps, kf, cf, mode, nx, ny, klin, ks]
    parts = [np.asarray(head, float), np.asarray(scal, float), np.asarray(kind, float)]
    parts += [np.ravel(np.asarray(a, float)) for a in (sigma, alpha, centre, rm, rc, omega_s, kh,
                                                       a1, b1, l1a, l2a, l3a, vsx, harm_s,
                                                       harm_w, flat, rough_th, rough_dr)]
    parts += [np.array([float(len(wc.prof))]), np.asarray(wc.prof, float)]   # profiles (0: cone)
    return np.ascontiguousarray(np.concatenate(parts))


@njit(cache=True, inline="always")
def unpack_call(q4, v4, t, P, out, mode, geometry, irregular):
    """`wheelset_forces` with the constants P of `pack_constants`; out = [force (3), moment (3),
    records (n x NREC, row-major), flange force]. q4, v4 may be longer than 4 (first 4 used).
    mode, geometry, irregular: the variant (`wheelset_variant`; constants of the compiled caller,
    the mode packed in P is not read)."""
    n, hs, hw, nr = int(P[0]), int(P[1]), int(P[2]), int(P[3])
    o = 4
    x_ws, r0, e0, gamma, Omega = P[o], P[o + 1], P[o + 2], P[o + 3], P[o + 4]
    V, mu, cn, v_eps, kf, cf = P[o + 5], P[o + 6], P[o + 7], P[o + 8], P[o + 9], P[o + 10]
    nx, ny, klin, ks = int(P[o + 12]), int(P[o + 13]), P[o + 14], P[o + 15]
    o += _NSCAL
    kind = np.empty(n, np.int64)
    for k in range(n):
        kind[k] = int(P[o + k])
    o += n
    sigma = P[o:o + n]
    o += n
    alpha = P[o:o + n]
    o += n
    centre = P[o:o + 3 * n].reshape((n, 3))
    o += 3 * n
    rm = P[o:o + n]
    rc = P[o + n:o + 2 * n]
    omega_s = P[o + 2 * n:o + 3 * n]
    kh = P[o + 3 * n:o + 4 * n]
    a1 = P[o + 4 * n:o + 5 * n]
    b1 = P[o + 5 * n:o + 6 * n]
    l1a = P[o + 6 * n:o + 7 * n]
    l2a = P[o + 7 * n:o + 8 * n]
    l3a = P[o + 8 * n:o + 9 * n]
    vsx = P[o + 9 * n:o + 10 * n]
    o += 10 * n
    harm_s = P[o:o + n * hs * 3].reshape((n, hs, 3))
    o += n * hs * 3
    harm_w = P[o:o + n * hw * 3].reshape((n, hw, 3))
    o += n * hw * 3
    flat = P[o:o + 3 * n].reshape((n, 3))
    o += 3 * n
    rough_th = P[o:o + nr]
    o += nr
    rough_dr = P[o:o + n * nr].reshape((n, nr))
    o += n * nr
    npf = int(P[o])
    prof = P[o + 1:o + 1 + npf]
    rec = out[6:6 + n * NREC].reshape((n, NREC))
    ff = wheelset_forces(q4, v4, x_ws, kind, sigma, alpha, centre, rm, rc, omega_s, kh, a1, b1,
                         l1a, l2a, l3a, r0, e0, gamma, Omega, V, mu, cn, v_eps, kf, cf, mode,
                         nx, ny, klin, ks, t, vsx, harm_s, harm_w, flat, rough_th, rough_dr,
                         out[0:3], out[3:6], rec, prof, geometry, irregular)
    out[6 + n * NREC] = ff
    return ff


# ---------------------------------------------------------------------------------------------
# both wheelsets of the Exudyn model in one compiled call (model/contact_loads.py); here, in the
# contact package, so that the package's numba-cache invalidation covers it. The two thin layers
# between it and `wheelset_forces` (`unpack_call`, `_wheelset_generalized`) are inlined by numba
# (inline="always"): numba optimises a caller together with the code of all its callees, so each
# separate layer re-optimised the whole contact kernel once more on a cold compile (measured: the
# first call's compile 16.9-20.5 s of CPU against 22.8-23.9 s; the same machine code results,
# bitwise the same trajectory).
#
# One compiled call per variant (`bogie_kernel`): the creep law and geometry of each wheelset,
# irregularities or not, roller bearings or not, are constants of the call, so a case compiles
# only the kernels it uses (the nominal case: the cone, FASTSIM and Coulomb; no profile search,
# FaStrip, exact-theory table or irregularities). Each variant is a closure over those integers
# only: numba caches it on disk (its cache key includes the closure's values).


@njit(cache=True, inline="always")
def _wheelset_generalized(q, qt, t, P, out, G, Q, FM, mode, geometry, irregular):
    """Contacts of one wheelset (constants P, see contact.wheelset.pack_constants) plus its
    gyroscopic moment (model.contact_loads.gyroscopic_moment), projected on its coordinates
    (z, y, phi, psi) of Q: Q = (F_z, F_y, M_x, M . Rx(phi) e_z). G[0:4] are the indices of
    those coordinates in q, qt and Q, G[4] the spin inertia, G[5] the spin rate (the wheelset's
    six numbers are passed as a slice, not an offset: a constant offset would be compiled once
    per value). FM = (force, total moment, flange force). mode, geometry, irregular: the
    wheelset's variant (constants of the caller)."""
    i0, i1, i2, i3 = int(G[0]), int(G[1]), int(G[2]), int(G[3])
    spin_inertia, spin_rate = G[4], G[5]
    q4 = (q[i0], q[i1], q[i2], q[i3])     # tuples: no array allocated per evaluation
    v4 = (qt[i0], qt[i1], qt[i2], qt[i3])
    unpack_call(q4, v4, t, P, out, mode, geometry, irregular)
    mx, my, mz = out[3], out[4], out[5]
    if spin_rate != 0.0:
        phi, psi, phit, psit = q4[2], q4[3], v4[2], v4[3]
        sf, cf, sp, cp = math.sin(phi), math.cos(phi), math.sin(psi), math.cos(psi)
        w0, w1, w2 = phit, -sf * psit, cf * psit
        e0, e1, e2 = -sp, cf * cp, sf * cp
        kg = -spin_inertia * spin_rate
        mx += kg * (w1 * e2 - w2 * e1)
        my += kg * (w2 * e0 - w0 * e2)
        mz += kg * (w0 * e1 - w1 * e0)
    FM[0], FM[1], FM[2], FM[3], FM[4], FM[5] = out[0], out[1], out[2], mx, my, mz
    FM[6] = out[out.shape[0] - 1]
    Q[i0] = out[2]
    Q[i1] = out[1]
    Q[i2] = mx
    Q[i3] = math.cos(q4[2]) * mz - math.sin(q4[2]) * my


@njit(cache=True)
def max_abs(q):
    """max |q| over all coordinates (nan if any is nan): the divergence watch."""
    qmax = 0.0
    for i in range(q.shape[0]):
        a = abs(q[i])
        if a > qmax or a != a:
            qmax = a
    return qmax


def wheelset_variant(wc):
    """(creep-law mode, geometry, irregular) of WheelsetContact ``wc``: the constants its
    compiled call is specialised on (`bogie_kernel`, `wheelset_kernel`)."""
    return (int(wc.mode), PROFILES if len(wc.prof) > 0 else CONE,
            has_irregularities(wc.harm_s, wc.harm_w, wc.flat, wc.rough_th))


_BOGIE_KERNELS = {}


def bogie_kernel(front, rear, irregular, bearings=False):
    """The compiled call of both wheelsets for one variant: front, rear = (creep-law mode,
    geometry) of each wheelset (CONE or PROFILES), irregular = 1 if any contact has an
    irregularity (0: none is compiled), bearings: with the axle-box roller bearings.

    ``kernel(W, t, h)``: generalized contact forces Q of both wheelsets (and the bearings) in one
    compiled call per evaluation, everything in the workspace W (`workspace`): h = 0 for the
    engine's coordinates, WS_PATH for the 21 state coordinates, whose q, q_t, Q, G (and BT) W
    holds. P0, out0, P1, out1: each wheelset's packed constants (`pack_constants`) and output;
    G = (the indices of z, y, phi, psi in q, spin inertia, spin rate) of wheelset 1, then of
    wheelset 2 (12 numbers); FM (2 x 7) receives each wheelset's force, total moment (global axes)
    and flange force; the bearings' BT, BC, BD, FB as `bearings_generalized`. Only the wheelset
    (and box) entries of Q are written. Returns max |q| over all coordinates (nan if any is nan):
    the divergence watch."""
    (m0, g0), (m1, g1) = (tuple(int(v) for v in front), tuple(int(v) for v in rear))
    key = (m0, g0, m1, g1, int(irregular), bool(bearings))
    for mode in (m0, m1):
        cl.by_mode(mode)                        # ValueError for an unknown mode
    if g0 not in (CONE, PROFILES) or g1 not in (CONE, PROFILES):
        raise ValueError(f"geometry must be CONE ({CONE}) or PROFILES ({PROFILES}), got {g0}, {g1}")
    if key not in _BOGIE_KERNELS:
        kernel = (_bogie_bearings_kernel if bearings else _bogie_kernel)(*key[:5])
        if not variant_cached(kernel):
            import contact
            contact.announce_variant(describe_variant((m0, g0), (m1, g1), irregular, bearings))
        _BOGIE_KERNELS[key] = kernel
    return _BOGIE_KERNELS[key]


def variant_cached(kernel):
    """True if numba's on-disk cache holds a compiled call of the variant ``kernel`` (one of
    `bogie_kernel`), False if its first call will compile it (True when this cannot be told:
    no cache, numba's JIT disabled)."""
    try:
        import hashlib
        from numba.core.serialize import dumps
        # numba's cache key of a closure: its code, argument types and the closure's values
        mark = hashlib.sha256(dumps(tuple(c.cell_contents for c in kernel.py_func.__closure__)))
        index = kernel._cache._cache_file._load_index()
        return any(key[2][1] == mark.hexdigest() for key in index)
    except Exception:      # numba internals (a private API) or no cache: do not guess
        return True


def bogie_variants():
    """Every `bogie_kernel` variant a parameter file and a rig can select, as its arguments
    (front, rear, irregular, bearings): the front's law a parameter-file law ([contact]
    tangential), on the cone or (if the law covers them) on profiles; the rear standing on its
    rails (Coulomb) or rolling with the front's law (contact.rigs); with or without
    irregularities and roller bearings."""
    out = []
    for law in cl.LAWS.values():
        if not law.parameter_file:
            continue
        for geometry in ((CONE, PROFILES) if law.profiles else (CONE,)):
            for rear in (cl.COULOMB, law.mode):
                for irregular in (0, 1):
                    for bearings in (False, True):
                        out.append(((law.mode, geometry), (rear, geometry), irregular, bearings))
    return out


def describe_variant(front, rear, irregular, bearings=False):
    """Words for a `bogie_kernel` variant, e.g. "front fastsim on the cone, rear coulomb on the
    cone"."""
    where = {CONE: "the cone", PROFILES: "profiles"}
    text = ", ".join(f"{side} {cl.by_mode(m).name} on {where[g]}"
                     for side, (m, g) in (("front", front), ("rear", rear)))
    return text + (", irregularities" if irregular else "") + (", roller bearings" if bearings
                                                                else "")


# The workspace of the compiled call (`workspace_layout`): one float array W holding the state,
# the generalized forces, the packed constants and every output, so that a call from Python hands
# numba three arguments (W, t, h) instead of ten or fourteen arrays (numba checks and unpacks
# every array argument at each call: about 40 ns each). W[0:WS_HEAD] is the header: for the
# engine's coordinates (h = 0) and for the 21 state coordinates (h = WS_PATH) the offsets of
# q, q_t, Q (n entries each), G (12) and the bearing table BT (nb x NBT); then, shared, the
# offsets and lengths of P0, out0, P1, out1, FM (2 x 7), BC (nb x nbc), BD (nd x DEFECT_COLUMNS),
# FB (nb x 3) and nb, nbc, nd.
WS_PATH = 6          # header entries per coordinate path: q, n, qt, Q, G, BT
WS_SHARED = 2 * WS_PATH
WS_HEAD = WS_SHARED + 15


@njit(cache=True, inline="always")
def _ws_path(W, h):
    """(q, q_t, Q, G, BT offset) of coordinate path h (0 or WS_PATH) of workspace W."""
    qo, n, qto, Qo, Go = int(W[h]), int(W[h + 1]), int(W[h + 2]), int(W[h + 3]), int(W[h + 4])
    return W[qo:qo + n], W[qto:qto + n], W[Qo:Qo + n], W[Go:Go + 12], int(W[h + 5])


@njit(cache=True, inline="always")
def _ws_wheelsets(W):
    """(P0, out0, P1, out1, FM0, FM1) of workspace W."""
    o = WS_SHARED
    p0, l0, u0, k0 = int(W[o]), int(W[o + 1]), int(W[o + 2]), int(W[o + 3])
    p1, l1, u1, k1 = int(W[o + 4]), int(W[o + 5]), int(W[o + 6]), int(W[o + 7])
    fm = int(W[o + 8])
    return (W[p0:p0 + l0], W[u0:u0 + k0], W[p1:p1 + l1], W[u1:u1 + k1], W[fm:fm + 7],
            W[fm + 7:fm + 14])


@njit(cache=True, inline="always")
def _ws_bearings(W, bto):
    """(BT, BC, BD, FB) of workspace W, BT at offset bto."""
    o = WS_SHARED
    bco, bdo, fbo = int(W[o + 9]), int(W[o + 10]), int(W[o + 11])
    nb, nbc, nd = int(W[o + 12]), int(W[o + 13]), int(W[o + 14])
    return (W[bto:bto + nb * NBT].reshape((nb, NBT)), W[bco:bco + nb * nbc].reshape((nb, nbc)),
            W[bdo:bdo + nd * NDC].reshape((nd, NDC)), W[fbo:fbo + 3 * nb].reshape((nb, 3)))


def workspace(n_engine, P0, n_out0, P1, n_out1, G21, GE, bearings=None):
    """The workspace W of a `bogie_kernel` call and named views of its parts: q, q_t, Q of the
    engine's n_engine coordinates ("qE", "qtE", "QE"; q and q_t adjacent) and of the 21 state
    coordinates ("q21", "qt21", "Q21"), "P0", "out0", "P1", "out1" (P0, P1 copied in; outputs
    of n_out0, n_out1 entries), "FM" (2 x 7), and with bearings = (BT21, BTE, BC, BD) also "BT21",
    "BTE", "BC", "BD" (copied in) and "FB" (nb x 3). Returns (W, views)."""
    parts = [("qE", n_engine), ("qtE", n_engine), ("QE", n_engine), ("q21", 21), ("qt21", 21),
             ("Q21", 21), ("GE", 12), ("G21", 12), ("P0", len(P0)), ("out0", n_out0),
             ("P1", len(P1)), ("out1", n_out1), ("FM", 14)]
    nb = nbc = nd = 0
    if bearings is not None:
        BT21, BTE, BC, BD = bearings
        nb, nbc, nd = BC.shape[0], BC.shape[1], BD.shape[0]
        parts += [("BT21", nb * NBT), ("BTE", nb * NBT), ("BC", nb * nbc), ("BD", nd * NDC),
                  ("FB", 3 * nb)]
    off, o = {}, WS_HEAD
    for name, n in parts:
        off[name] = (o, n)
        o += n
    W = np.zeros(o)
    v = {name: W[a:a + n] for name, (a, n) in off.items()}
    bt = {k: float(off[k][0]) if k in off else 0.0 for k in ("BTE", "BT21")}
    W[0:WS_PATH] = (off["qE"][0], n_engine, off["qtE"][0], off["QE"][0], off["GE"][0], bt["BTE"])
    W[WS_PATH:WS_SHARED] = (off["q21"][0], 21, off["qt21"][0], off["Q21"][0], off["G21"][0],
                            bt["BT21"])
    W[WS_SHARED:WS_HEAD] = (*off["P0"], *off["out0"], *off["P1"], *off["out1"], off["FM"][0],
                            off.get("BC", (0, 0))[0], off.get("BD", (0, 0))[0],
                            off.get("FB", (0, 0))[0], nb, nbc, nd)
    v["P0"][:], v["P1"][:], v["GE"][:], v["G21"][:] = P0, P1, GE, G21
    v["FM"] = v["FM"].reshape((2, 7))
    if bearings is not None:
        v["BT21"][:], v["BTE"][:] = np.ravel(BT21), np.ravel(BTE)
        v["BC"][:], v["BD"][:] = np.ravel(BC), np.ravel(BD)
        for k, shape in (("BT21", (nb, NBT)), ("BTE", (nb, NBT)), ("BC", (nb, nbc)),
                         ("BD", (nd, NDC)), ("FB", (nb, 3))):
            v[k] = v[k].reshape(shape)
    return W, v


def _bogie_kernel(m0, g0, m1, g1, x):
    @njit(cache=True)
    def bogie_forces(W, t, h):
        q, qt, Q, G, bto = _ws_path(W, h)
        P0, out0, P1, out1, FM0, FM1 = _ws_wheelsets(W)
        _wheelset_generalized(q, qt, t, P0, out0, G[0:6], Q, FM0, m0, g0, x)
        _wheelset_generalized(q, qt, t, P1, out1, G[6:12], Q, FM1, m1, g1, x)
        return max_abs(q)
    return bogie_forces


def _bogie_bearings_kernel(m0, g0, m1, g1, x):
    @njit(cache=True)
    def bogie_forces_bearings(W, t, h):
        q, qt, Q, G, bto = _ws_path(W, h)
        P0, out0, P1, out1, FM0, FM1 = _ws_wheelsets(W)
        _wheelset_generalized(q, qt, t, P0, out0, G[0:6], Q, FM0, m0, g0, x)
        _wheelset_generalized(q, qt, t, P1, out1, G[6:12], Q, FM1, m1, g1, x)
        qmax = max_abs(q)
        BT, BC, BD, FB = _ws_bearings(W, bto)
        bearings_generalized(q, qt, t, BT, BC, BD, Q, FB)
        return qmax
    return bogie_forces_bearings


_WHEELSET_KERNELS = {}


def wheelset_kernel(mode, geometry, irregular):
    """`wheelset_forces` compiled for one variant (`wheelset_variant`): same arguments (the
    ``mode`` argument is not read, the variant's mode is used), only that variant's code."""
    key = (int(mode), int(geometry), int(irregular))
    cl.by_mode(key[0])
    if key not in _WHEELSET_KERNELS:
        _WHEELSET_KERNELS[key] = _wheelset_kernel(*key)
    return _WHEELSET_KERNELS[key]


def _wheelset_kernel(m, g, x):
    @njit(cache=True)
    def wheelset_forces_variant(q4, v4, x_ws, kind, sigma, alpha, centre, rm, rc, omega_s, kh,
                                a1, b1, l1a, l2a, l3a, r0, e0, gamma, Omega, V, mu, cn, v_eps,
                                kf, cf, mode, nx, ny, klin, ks, t, vsx, harm_s, harm_w, flat,
                                rough_th, rough_dr, out_f, out_m, rec, prof):
        return wheelset_forces(q4, v4, x_ws, kind, sigma, alpha, centre, rm, rc, omega_s, kh, a1,
                               b1, l1a, l2a, l3a, r0, e0, gamma, Omega, V, mu, cn, v_eps, kf, cf,
                               m, nx, ny, klin, ks, t, vsx, harm_s, harm_w, flat, rough_th,
                               rough_dr, out_f, out_m, rec, prof, g, x)
    return wheelset_forces_variant


# ---------------------------------------------------------------------------------------------
# the axle-box roller bearings of the Exudyn model (MODEL.md, "Axle-box roller bearing"), in the
# same compiled call as the contacts

# columns of the bearing table BT (one row per axle box)
BT_COLUMNS = ("z_ws", "y_ws", "phi_ws", "psi_ws", "z_box", "y_box", "y_journal", "shaft_rate",
              "cage_rate", "defect_start", "defect_stop")
NBT = len(BT_COLUMNS)


@njit(cache=True)
def bearings_generalized(q, qt, t, BT, BC, BD, Q, FB):
    """Roller-bearing forces (contact.bearing law) of the axle boxes projected on the wheelset
    and box coordinates of Q (added to the wheelset entries, written to the box entries).

    Row k of BT (columns BT_COLUMNS): the indices in q, qt, Q of its wheelset's (z, y, phi, psi)
    and of its box's (z, y); the journal's lateral position y_j (+-b) in wheelset axes; the
    inner-ring (shaft) and cage rates (rad/s; the angles are rate x t, zero at t = 0); the rows
    [start, stop) of its defects in BD. BC[k]: the bearing constants (BearingGeometry.pack(), the
    Palmgren constant per corner). Journal J = c + A (0, y_j, 0), A = Rx(phi) Rz(psi), velocity
    c_t + omega x (J - c), omega = phi_t e_x + psi_t Rx(phi) e_z; box centre (x, y_j + y_box,
    z_box). The box follows the journal longitudinally (no x coordinate): d_x = v_x = 0 and the
    law's F_x is dropped. F = (0, F_y, F_z) on the journal: wheelset Q += (F_z, F_y, M_x,
    M . Rx(phi) e_z) with M = (J - c) x F; box Q = (-F_z, -F_y). FB[k] = the law's (F_x, F_y, F_z)."""
    dummy = np.empty((0, 0))
    for k in range(BT.shape[0]):
        iz, iy, ip, ips = int(BT[k, 0]), int(BT[k, 1]), int(BT[k, 2]), int(BT[k, 3])
        bz, by = int(BT[k, 4]), int(BT[k, 5])
        yj, om, oc = BT[k, 6], BT[k, 7], BT[k, 8]
        d0, d1 = int(BT[k, 9]), int(BT[k, 10])
        phi, psi, phit, psit = q[ip], q[ips], qt[ip], qt[ips]
        sf, cf, sp, cp = math.sin(phi), math.cos(phi), math.sin(psi), math.cos(psi)
        rx, ry, rz = -yj * sp, yj * cf * cp, yj * sf * cp         # J - c = y_j A e_y
        w0, w1, w2 = phit, -sf * psit, cf * psit
        d = (0.0, q[iy] + ry - yj - q[by], q[iz] + rz - q[bz])      # tuples: no allocation
        v = (0.0, qt[iy] + (w2 * rx - w0 * rz) - qt[by], qt[iz] + (w0 * ry - w1 * rx) - qt[bz])
        fx, fy, fz = _bearing_core(d, v, oc * t, om * t, oc, om, BC[k], BD[d0:d1], dummy, False)
        mx, my, mz = ry * fz - rz * fy, -rx * fz, rx * fy
        Q[iz] += fz
        Q[iy] += fy
        Q[ip] += mx
        Q[ips] += cf * mz - sf * my
        Q[bz] = -fz
        Q[by] = -fy
        FB[k, 0], FB[k, 1], FB[k, 2] = fx, fy, fz
