"""Model updating of one primary-suspension corner: its vertical spring rate k_pz and Lenoir
damping c_eq, estimated from a recording's features against the library's twin runs.

The parameters: theta = (ln(k_pz / k0), ln((c_eq + C_FLOOR c0) / c0)), k0 and c0 the parameter
set's nominal values. The damping's log is shifted by C_FLOOR c0 because a lost Lenoir link
(severity 1) has c_eq = 0 and a fully seized one 1.2 % of c0: the shift keeps theta finite there
and treats "no friction left" and "almost none" as neighbours, which they are for the bogie.

For every library run the corner's TRUE values (`run_corner_values`): the bogie unit's own
draw (model/monitoring/variability.py, the library's bench [variability] and parameter file,
through scenarios.common.dataset_case.unit_draw, the code path every dataset case runs) with the
run's fault (scenarios.common.dataset_case.fault_kwargs) replacing the unit's values at the
fault's corner, as `case_model` merges them.

Surrogate (`fit_surrogate`), at one operating point and corner, fitted on the healthy runs of
every unit and the runs of the suspension faults (SUSPENSION) at that corner: the features (dB)

    x = A phi(theta) + e,   phi = (1, t1, t2)              (order "linear")
                            phi = (1, t1, t2, t1^2, t1 t2, t2^2)  (order "quadratic")

by least squares; a faulty run is taken relative to its own unit's healthy runs (its features as
health._unit_paired does, its theta by the same shift: theta - theta_unit + mean healthy
theta), so the fit sees the fault's change on a unit and not the carrier units' offsets. The
residual e of a recording of an unseen unit: the surrogate's residuals on the healthy runs, their
per-feature scatter over units (health._scatter, the between- plus within-unit variance) and
their correlation shrunk by Ledoit-Wolf (health._shrunk_correlation): Sigma = D R* D, times
(1 + 1 / n) for a fit from n runs.

Prior (`prior`): Gaussian, theta ~ N(m0, P0), given the fault the health estimate calls
(PRIOR = "fault"): m0 the mean theta of that fault's library runs at the corner (each relative
to its unit's healthy theta, on the fleet's mean), P0 = PRIOR_WIDEN^2 (their covariance + the
healthy fleet's covariance): the fault's range of severities and an unseen unit's own scatter
in the directions the fault leaves alone (a weak spring's c_eq, a lost link's k_pz). The
fleet prior (PRIOR = "fleet", and where the library has fewer than 3 runs of the fault): m0 the
healthy mean, P0 diagonal, s_h^2 + (r / PRIOR_Z)^2, r the largest distance of a suspension
fault's value from m0, every library fault inside the prior's 90 % interval. Chosen on the
library's left-out units (scenarios/IDENTIFY.md): the fleet prior leaves the rear corners at
the prior's wide interval (median errors of k_pz 0.5-0.6), the fault's prior brings them to
0.1.

Posterior: p(theta | x) ~ N(theta; m0, P0) exp(-(x - A phi(theta))^T Sigma^-1 (x - A phi) /
(2 T)), T the calibrated temperature (`calibrate`). Linear: Gaussian, precision P0^-1 + B^T
Sigma^-1 B / T, mean from m0 + K (x - a - B m0) (`linear_gaussian`); quadratic: on a grid of
theta (GRID x GRID points over the prior's +-GRID_SD sd). Reported (`estimate`): per parameter
the posterior median (value) and mean in N/m or N s/m, and the 5 % and 95 % quantiles of its
marginal (the interval).

Calibration (`calibrate`): every suspension-fault run of the library at its own corner is
updated against the library without its bogie unit (with its own fault's prior: the right
call); T per corner is the smallest of TEMPERS for which the 90 % intervals hold the runs' true
k_pz and c_eq each in at least COVERAGE of them (per corner and fault too, for the record).

Limits: a corner whose features barely move (the rear corners carry 2.8-5.5 kN against 52-55 kN
at the front, scenarios/IDENTIFY.md) gives a surrogate with small slopes and a posterior close to
the prior: the update then gives the called fault's prior back (its range of severities and the
fleet's scatter), which is what such a recording can tell; `estimate` reports the prior's
interval beside the posterior's. The values hold for a fault the library holds: a recording of
another fault or a wrong call gets the called fault's prior.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PARAMETERS = ("k_pz", "c_eq")
UNITS = {"k_pz": "N/m", "c_eq": "N s/m"}
SUSPENSION = ("weak_spring", "lenoir_lost", "lenoir_seized")
HEALTHY = "none"
C_FLOOR = 1.0          # the damping's log shift, x the nominal c_eq (module docstring; 0.1, 0.3, 1
                       # and 3 compared on the library's left-out units: 1 and 3 alike, best)
ORDER = "linear"       # the surrogate's order in theta ("linear" or "quadratic"; chosen on the
                       # library's left-out units, scenarios/IDENTIFY.md)
GRID = 121             # points per parameter of the posterior grid (quadratic surrogate)
GRID_SD = 5.0          # the grid spans the prior mean +- GRID_SD prior standard deviations
COVERAGE = 0.90        # the 90 % interval's target coverage on the left-out library units
TEMPERS = (1, 1.5, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 256, 512, 1024)
MIN_HEALTHY = 10       # healthy runs needed at the operating point (the residual's covariance)
ERROR_FLOOR = 0.1      # c_eq's relative error is taken against at least this fraction of nominal
PRIOR = "fault"        # the prior: "fault" (given the called fault) or "fleet" (`prior`)
PRIOR_WIDEN = 1.5      # the fault-given prior's standard deviations x this (1, 1.5, 2 compared
                       # on the library's left-out units: 1 under-covers, 1.5 and 2 alike)
PRIOR_Z = 1.645        # the faults' farthest library value lies at this many prior sd (the 90 % bound)
MIN_FAULTY = 4         # suspension-fault runs needed at the corner (the surrogate's slopes)


class UpdateError(ValueError):
    """The library cannot support a model update (too few runs, no unit draws, ...): the
    message says what is missing."""


# --------------------------------------------------------------------------------------------
# theta and the corner's true values
def to_theta(k_pz, c_eq, params):
    """theta (n x 2) of k_pz (N/m) and c_eq (N s/m) arrays for the nominal set params."""
    k = np.asarray(k_pz, dtype=float)
    c = np.asarray(c_eq, dtype=float)
    return np.column_stack([np.log(k / params.k_pz),
                            np.log((c + C_FLOOR * params.c_eq) / params.c_eq)])


def from_theta(theta, params):
    """(k_pz, c_eq) of theta (... x 2): the inverse of `to_theta`; a theta2 below ln C_FLOOR
    (which the Gaussian prior and posterior allow) is c_eq = 0, no friction left."""
    t = np.asarray(theta, dtype=float)
    return (params.k_pz * np.exp(t[..., 0]),
            params.c_eq * np.maximum(np.exp(t[..., 1]) - C_FLOOR, 0.0))


def run_corner_values(labels, params, bench_text, params_sha256=None):
    """{corner: (n x 2) array of the true (k_pz, c_eq)} of every row of the library's labels:
    the bogie unit's draw from the bench's [variability] (scenarios.common.dataset_case
    unit_draw; a library without a ``unit`` label, or the unit "nominal": nothing drawn) with
    the row's fault applied at its corner (dataset_case.fault_kwargs, against the unit's
    parameter set, its corner values replacing the unit's there, as dataset_case.case_model
    does). bench_text: the bench file the library's runs were made with (its [variability]);
    params_sha256: the parameter file's sha256 (the draws' cache key; default: the object's
    identity)."""
    import hashlib
    from model.monitoring.variability import CORNERS, NOMINAL
    from scenarios.common.dataset_case import fault_kwargs, unit_draw
    n = len(labels["fault"])
    units = labels["unit"].astype(str) if "unit" in labels else np.array([NOMINAL] * n)
    spec0 = {"bench_text": bench_text or "",
             "bench_sha256": hashlib.sha256((bench_text or "").encode()).hexdigest(),
             "params_sha256": params_sha256 or f"object-{id(params)}"}
    draws = {}
    out = {c: np.empty((n, 2)) for c in CORNERS}
    for i in range(n):
        u = units[i]
        if u in ("nan", ""):
            u = NOMINAL
        if u not in draws:
            try:
                draws[u] = unit_draw({**spec0, "unit": u}, params)
            except ValueError as err:
                raise UpdateError(f"the unit draws of the library's bench [variability]: {err}") \
                    from None
        d = draws[u]
        name = str(labels["fault"][i])
        kw = fault_kwargs(name, float(labels["severity"][i]), str(labels["location"][i]),
                          d.params) if name != HEALTHY else {"corner_params": {}}
        for c in CORNERS:
            v = {**d.corner.get(c, {}), **(kw["corner_params"] or {}).get(c, {})}
            out[c][i] = (v.get("k_pz", d.params.k_pz), v.get("c_eq", d.params.c_eq))
    return out


# --------------------------------------------------------------------------------------------
# the surrogate
def design(theta, order=ORDER):
    """The surrogate's regressors phi(theta) (n x 3 linear, n x 6 quadratic)."""
    t = np.atleast_2d(np.asarray(theta, dtype=float))
    cols = [np.ones(t.shape[0]), t[:, 0], t[:, 1]]
    if order == "quadratic":
        cols += [t[:, 0] ** 2, t[:, 0] * t[:, 1], t[:, 1] ** 2]
    elif order != "linear":
        raise ValueError(f"surrogate order {order!r}; allowed: linear, quadratic")
    return np.column_stack(cols)


@dataclass
class Surrogate:
    """x = coef^T phi(theta) + e at one corner and operating point: coef (p x d used features),
    used (mask over the library's features), cov (d x d, the residual covariance of a recording
    of an unseen unit), prior_mean, prior_cov (2, 2 x 2), order, runs (healthy, faulty), the
    healthy theta spread, the corner and the operating point."""
    coef: np.ndarray
    used: np.ndarray
    cov: np.ndarray
    prior_mean: np.ndarray
    prior_cov: np.ndarray
    order: str
    healthy_runs: int
    faulty_runs: int
    healthy_sd: np.ndarray
    corner: str
    point: tuple
    prior_from: str = "the fleet and the faults' range"

    def mean(self, theta):
        return design(theta, self.order) @ self.coef

    def jacobian(self):
        """(a, B) of the linear surrogate: x = a + B theta."""
        return self.coef[0], self.coef[1:3].T


def fit_surrogate(X, labels, theta, corner, point, order=ORDER, prior_fault=None):
    """The Surrogate of the library's runs (X: runs x features, dB; labels: the library's label
    arrays; theta: runs x 2, the true theta of each run at `corner`) at operating point
    point = (speed_kmh, load_t). UpdateError when the library has fewer than MIN_HEALTHY healthy
    runs there or fewer than MIN_FAULTY suspension-fault runs at the corner. prior_fault: the
    fault the prior is conditioned on (`prior`), None for the fleet-and-faults prior."""
    from model.monitoring import health
    L = labels
    at = (L["speed_kmh"].astype(float) == point[0]) & (L["load_t"].astype(float) == point[1])
    fault = L["fault"].astype(str)
    h = at & (fault == HEALTHY)
    fz = at & np.isin(fault, SUSPENSION) & (L["location"].astype(str) == corner)
    if h.sum() < MIN_HEALTHY:
        raise UpdateError(f"{int(h.sum())} healthy runs at {point[0]:g} km/h, {point[1]:g} t; "
                          f"the model update needs at least {MIN_HEALTHY}")
    if fz.sum() < MIN_FAULTY:
        raise UpdateError(f"{int(fz.sum())} runs of the suspension faults ({', '.join(SUSPENSION)}) "
                          f"at {corner}, {point[0]:g} km/h; the model update needs at least "
                          f"{MIN_FAULTY}")
    Xh = X[h]
    used = np.all(np.isfinite(X[h | fz]), axis=0) & (np.nanstd(Xh, axis=0) > 0)
    if used.sum() < 1:
        raise UpdateError("no feature is finite in every run at the corner")
    mu_h = np.nanmean(Xh, axis=0)
    Xp = X.copy()
    Tp = np.asarray(theta, dtype=float).copy()
    if "unit" in L:             # each faulty run relative to its own unit's healthy runs
        units = L["unit"].astype(str)
        Xp, _ = health._unit_paired(X, L, at & (h | fz), h, mu_h)
        th_h = Tp[h].mean(axis=0)
        for u in set(units[fz]):
            hu = h & (units == u)
            if hu.any():
                sel = fz & (units == u)
                Tp[sel] = Tp[sel] - Tp[hu].mean(axis=0) + th_h
    rows = h | fz
    Phi = design(Tp[rows], order)
    if np.linalg.matrix_rank(Phi) < Phi.shape[1]:
        raise UpdateError(f"the library's runs at {corner} do not vary k_pz and c_eq enough for "
                          f"a {order} surrogate (rank {np.linalg.matrix_rank(Phi)} of "
                          f"{Phi.shape[1]})")
    Y = Xp[rows][:, used]
    coef, *_ = np.linalg.lstsq(Phi, Y, rcond=None)
    R = Xp[h][:, used] - design(Tp[h], order) @ coef       # the healthy runs' residuals
    groups = L["unit"][h] if "unit" in L else None
    sd, _, _ = health._scatter(R, groups)
    sd = np.maximum(sd, health.SIGMA_FLOOR_DB)
    Rs, _ = health._shrunk_correlation(R)
    cov = Rs * np.outer(sd, sd) * (1.0 + 1.0 / rows.sum())
    m0, P0, s_h, what = prior(np.asarray(theta, dtype=float), h, fz, fault, prior_fault, Tp)
    return Surrogate(coef, used, cov, m0, P0, order, int(h.sum()), int(fz.sum()), s_h, corner,
                     tuple(point), what)


def prior(theta, h, fz, fault, given=None, paired=None):
    """(mean, covariance, healthy spread, what it is) of the Gaussian prior on theta from the
    library's true theta: of the healthy runs h and the suspension-fault runs fz at the corner.

    given None (the fleet and the faults): mean the healthy mean m_h, covariance diagonal,
    s_h^2 + (r / PRIOR_Z)^2 per component (s_h the healthy spread, r the largest distance of a
    fault run from m_h: every library fault inside the prior's 90 % interval).
    given a fault name (PRIOR = "fault": the fault the health estimate calls): mean that
    fault's runs' mean theta at the corner, each run's theta relative to its own unit's
    healthy theta and placed on the fleet's mean (`paired`, as the surrogate's fit takes
    them: the carrier units' own offsets, in the directions the fault leaves alone, are not
    the fault's), covariance their covariance plus the fleet's healthy covariance (the fault's
    range of severities, an unseen unit's own scatter), times PRIOR_WIDEN^2; the fleet prior if
    the library has fewer than 3 runs of it there."""
    th_h = theta[h]
    m_h = th_h.mean(axis=0)
    C_h = np.cov(th_h.T) if h.sum() > 2 else np.zeros((2, 2))
    s_h = np.sqrt(np.diag(C_h))
    if given is not None:
        sel = fz & (fault == given)
        if sel.sum() >= 3:
            th_f = (theta if paired is None else paired)[sel]
            return (th_f.mean(axis=0),
                    PRIOR_WIDEN ** 2 * (np.cov(th_f.T) + C_h) + 1e-6 * np.eye(2), s_h,
                    f"given {given} ({int(sel.sum())} library runs of it there and the fleet's "
                    f"scatter, x {PRIOR_WIDEN:g})")
    reach = np.max(np.abs(theta[fz] - m_h), axis=0)
    return (m_h, np.diag(s_h ** 2 + (reach / PRIOR_Z) ** 2 + 1e-6), s_h,
            "over the fleet and the suspension faults' range")


# --------------------------------------------------------------------------------------------
# the inverse
def linear_gaussian(a, B, cov, x, m0, P0, temper=1.0):
    """(posterior mean, posterior covariance) of theta for x = a + B theta + e, e ~ N(0, T cov),
    theta ~ N(m0, P0): the Kalman form m0 + K (x - a - B m0), (I - K B) P0 with K = P0 B^T
    (B P0 B^T + T cov)^-1."""
    S = B @ P0 @ B.T + float(temper) * cov
    K = np.linalg.solve(S, B @ P0).T
    m = m0 + K @ (x - a - B @ m0)
    P = (np.eye(m0.size) - K @ B) @ P0
    return m, 0.5 * (P + P.T)


def posterior(sur, x, temper=1.0):
    """The posterior of theta given the recording's features x (the library's feature order):
    {"mean", "cov", "grid": (t1, t2) or None, "weights" (GRID x GRID) or None}. Linear: the
    closed form; quadratic: the grid."""
    x = np.asarray(x, dtype=float)[sur.used]
    ok = np.isfinite(x)
    if not ok.all():            # a feature the recording lacks: its marginal
        cov = sur.cov[np.ix_(ok, ok)]
        coef = sur.coef[:, ok]
        x = x[ok]
    else:
        cov, coef = sur.cov, sur.coef
    if sur.order == "linear":
        m, P = linear_gaussian(coef[0], coef[1:3].T, cov, x, sur.prior_mean, sur.prior_cov,
                               temper)
        return {"mean": m, "cov": P, "grid": None, "weights": None}
    sd0 = np.sqrt(np.diag(sur.prior_cov))
    t1 = np.linspace(sur.prior_mean[0] - GRID_SD * sd0[0], sur.prior_mean[0] + GRID_SD * sd0[0],
                     GRID)
    t2 = np.linspace(sur.prior_mean[1] - GRID_SD * sd0[1], sur.prior_mean[1] + GRID_SD * sd0[1],
                     GRID)
    T1, T2 = np.meshgrid(t1, t2, indexing="ij")
    th = np.column_stack([T1.ravel(), T2.ravel()])
    Lc = np.linalg.cholesky(cov)
    E = (x[None, :] - design(th, sur.order) @ coef)
    Z = np.linalg.solve(Lc, E.T)
    loglik = -0.5 * np.sum(Z * Z, axis=0) / float(temper)
    d = th - sur.prior_mean
    logprior = -0.5 * np.sum(d @ np.linalg.inv(sur.prior_cov) * d, axis=1)
    lp = loglik + logprior
    w = np.exp(lp - lp.max())
    w /= w.sum()
    m = w @ th
    D = th - m
    P = (D * w[:, None]).T @ D
    return {"mean": m, "cov": P, "grid": (t1, t2), "weights": w.reshape(GRID, GRID)}


def _marginal_quantiles(post, j, qs=(0.05, 0.5, 0.95)):
    """Quantiles of component j of theta under the posterior."""
    if post["grid"] is None:
        from scipy.stats import norm
        m, s = post["mean"][j], math.sqrt(max(post["cov"][j, j], 0.0))
        return [float(m + s * norm.ppf(q)) for q in qs]
    g = post["grid"][j]
    w = post["weights"].sum(axis=1 - j)
    c = np.cumsum(w)
    c = c / c[-1]
    return [float(np.interp(q, c, g)) for q in qs]


def _marginal_mean(post, j, fn):
    """E[fn(theta_j)] under the posterior."""
    if post["grid"] is None:
        from scipy.stats import norm
        m, s = post["mean"][j], math.sqrt(max(post["cov"][j, j], 0.0))
        z = norm.ppf((np.arange(400) + 0.5) / 400)
        return float(np.mean(fn(m + s * z)))
    w = post["weights"].sum(axis=1 - j)
    return float(w @ fn(post["grid"][j]))


def summary(post, params):
    """{k_pz: (median, [5 %, 95 %], mean), c_eq: (...)} in N/m and N s/m of a theta posterior
    (the marginal quantiles of theta mapped through the monotone `from_theta`)."""
    out = {}
    for j, name in enumerate(PARAMETERS):
        if name == "k_pz":
            def fn(t):
                return params.k_pz * np.exp(t)
        else:
            def fn(t):
                return params.c_eq * np.maximum(np.exp(t) - C_FLOOR, 0.0)
        lo, mid, hi = _marginal_quantiles(post, j)
        out[name] = (float(fn(mid)), [float(fn(lo)), float(fn(hi))], _marginal_mean(post, j, fn))
    return out


def estimate(sur, x, params, temper=1.0, how_extra=""):
    """The health.json entries {"k_pz": {...}, "c_eq": {...}} of the update of recording x:
    value (posterior median), posterior_mean, interval_90 (5 % and 95 % quantiles of the
    marginal), unit,
    nominal, prior_interval_90 (the prior's, for comparison: an interval close to it means the
    recording says little about the parameter), how."""
    post = posterior(sur, x, temper)
    prior = {"mean": sur.prior_mean, "cov": sur.prior_cov, "grid": None, "weights": None}
    s, s0 = summary(post, params), summary(prior, params)
    how = (f"model update from the library's runs: a {sur.order} surrogate of the features in "
           f"(ln k_pz, ln c_eq) at {sur.corner}, fitted on {sur.healthy_runs} healthy and "
           f"{sur.faulty_runs} suspension-fault runs at {sur.point[0]:g} km/h, "
           f"{sur.point[1]:g} t, the fleet's residual covariance, a Gaussian prior "
           f"{sur.prior_from}, temperature {temper:g}" + how_extra)
    return {name: {"value": s[name][0], "interval_90": s[name][1], "unit": UNITS[name],
                   "nominal": float(getattr(params, name)), "posterior_mean": s[name][2],
                   "prior_interval_90": s0[name][1], "how": how} for name in PARAMETERS}


# --------------------------------------------------------------------------------------------
# calibration on the library: leave one unit out
def left_out_runs(X, labels, values, params, order=ORDER):
    """[(corner, unit, fault, severity, speed, post(T) -> summary, truth (k, c))] of every
    suspension-fault run of the library updated at its own corner against the library without
    its bogie unit. values: `run_corner_values`. Runs whose left-out library cannot be fitted
    are skipped."""
    L = labels
    fault = L["fault"].astype(str)
    units = L["unit"].astype(str) if "unit" in L else np.array([str(i) for i in
                                                                range(len(fault))])
    out = []
    for i in np.flatnonzero(np.isin(fault, SUSPENSION)):
        c = str(L["location"][i])
        keep = units != units[i]
        sub = {k: a[keep] for k, a in L.items()}
        point = (float(L["speed_kmh"][i]), float(L["load_t"][i]))
        try:
            sur = fit_surrogate(X[keep], sub, to_theta(*values[c][keep].T, params), c, point,
                                order, fault[i] if PRIOR == "fault" else None)
        except UpdateError:
            continue
        out.append({"corner": c, "unit": units[i], "fault": fault[i],
                    "severity": float(L["severity"][i]), "speed_kmh": point[0],
                    "surrogate": sur, "x": X[i], "truth": tuple(values[c][i])})
    return out


def coverage(runs, params, temper):
    """(share of runs whose k_pz interval holds the truth, same for c_eq, median |relative
    error| of k_pz's and c_eq's value, the posterior median) at temperature temper; c_eq's error relative to the larger of the
    true c_eq and ERROR_FLOOR x nominal (a lost link's c_eq is 0)."""
    hit_k, hit_c, ek, ec = [], [], [], []
    for r in runs:
        s = summary(posterior(r["surrogate"], r["x"], temper), params)
        k, c = r["truth"]
        hit_k.append(s["k_pz"][1][0] <= k <= s["k_pz"][1][1])
        hit_c.append(s["c_eq"][1][0] <= c <= s["c_eq"][1][1])
        ek.append(abs(s["k_pz"][0] - k) / k)
        ec.append(abs(s["c_eq"][0] - c) / max(c, ERROR_FLOOR * params.c_eq))
    n = max(len(runs), 1)
    return (sum(hit_k) / n, sum(hit_c) / n, float(np.median(ek)) if ek else None,
            float(np.median(ec)) if ec else None)


def calibrate(X, labels, values, params, order=ORDER, target=COVERAGE, tempers=TEMPERS):
    """{"CORNER:FAULT": {"temper", "coverage_k_pz", "coverage_c_eq", "coverage_untempered": [k,
    c], "median_rel_error": [k, c], "runs", "left_out_by"}} and the same under "CORNER" for
    every fault together: the smallest temperature of `tempers` whose 90 % intervals hold the
    true k_pz and c_eq of the library's runs of that suspension fault at that corner (each run
    updated against the library without its unit) in at least `target` of them (the largest
    if none does). With PRIOR = "fault" each run's prior is that of its own fault (the right
    call); `temper_for` picks the corner's."""
    runs = left_out_runs(X, labels, values, params, order)
    out = {}
    groups = {}
    for r in runs:
        groups.setdefault(r["corner"], []).append(r)
        groups.setdefault(f"{r['corner']}:{r['fault']}", []).append(r)
    for key in sorted(groups):
        rc = groups[key]
        first = None
        for T in tempers:
            cov = coverage(rc, params, T)
            first = first or cov
            if cov[0] >= target and cov[1] >= target:
                break
        out[key] = {"temper": float(T), "coverage_k_pz": cov[0], "coverage_c_eq": cov[1],
                    "coverage_untempered": [first[0], first[1]],
                    "median_rel_error": [cov[2], cov[3]], "runs": len(rc),
                    "left_out_by": "unit" if "unit" in labels else "run"}
    return out


def temper_for(calibration, corner, fault=None):
    """The calibrated temperature of `calibrate`'s result for the corner: the one over every
    suspension fault there (48 runs of 6 units in the shipped library; the per-fault ones, 2
    units each, are listed for the record, too few units to set a temperature), else the
    called fault's; 1 without a calibration."""
    c = calibration or {}
    got = c.get(corner) or c.get(f"{corner}:{fault}")
    return float(got["temper"]) if got else 1.0
