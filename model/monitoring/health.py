"""The health estimate of a recording against a library of the twin's signatures.

Features (`features(signals, rate_hz, freqs)`), per axle-box channel, all in dB:

* ``band:<lo>-<hi>``  band power of the Welch PSD (Hann, half-overlapping segments of half the
  record rounded down to a power of two) in the bands BANDS (Hz): octaves from 10 Hz to 2 kHz.
  The suspension faults (weak spring, Lenoir friction, loose box) move them through the body and
  wheelset modes and the static load shift: a softer front spring raises the diagonal rear box
  by 5-10 dB below 40 Hz and lowers it around 100-200 Hz, which a single 20-100 Hz band would
  average away; a loose box moves its own 1-2 kHz box modes;
* ``env<lo>-<hi>:<fault>``  squared-envelope line level of a bearing fault's lines in the band
  (ENVELOPE_BANDS, Hz; model.monitoring.signals.squared_envelope_spectrum): 10 x the mean log10
  `find_line` level of the lines of ENVELOPE_COMBS (outer race: BPFO and its 2nd and 3rd
  harmonics; inner race: BPFI and its +-shaft sidebands; roller: 2xBSF and its +-FTF sidebands),
  each within +-LINE_TOL (roller slip), its background without the fault's own sideband comb
  (model.monitoring.detectors.envelope_level);
* ``kurt:<lo>-<hi>``  the kurtosis (dB) of the band-passed signal in KURTOSIS_BANDS: a spall's
  impacts, whichever race;
* ``order:wheel`` / ``order:roller``  the power at the first ORDER_COUNT harmonics of the wheel
  (roller) rate over the median power between them (Hann amplitude spectrum).

A library (`Library`) is a table of feature rows of twin runs with their labels (fault,
location, severity, speed_kmh, load_t, seed and unit if the dataset has it) at one or more
operating points. `posterior(x, library, speed_kmh, load_t)`:

* operating point: the library's nearest (speed, load); the healthy rows there give the fleet's
  scatter per feature: that of one recording of an unseen bogie unit, sqrt(s_b^2 + s_w^2) of
  the between-unit and within-unit variance components (`_scatter`), when a ``unit`` column
  holds at least 3 units, else across the seeds' runs, floored at SIGMA_FLOOR_DB;
* hypotheses: "none" and every fault@location of the library, each with a severity grid
  (SEVERITY_GRID points from GRID_START of the smallest library severity to the largest plus
  EXTRAPOLATE of the last step, within the fault's allowed range `severity_limits`), the
  feature mean of a grid severity interpolated linearly (in dB) between the library
  severities' means, with the healthy mean as the anchor at severity 0, and extended by the
  last segment's slope; each faulty run counts relative to its own unit's healthy runs at the
  operating point (`_unit_paired`: the fault's change on a unit, without that unit's offset
  from the fleet), where the library has them;
* likelihood: Student-t per feature (nu = healthy groups - 1, at least 3) with scale the fleet
  scatter x sqrt(1 + 1 / n) (n: runs behind the mean), summed over the features and divided by
  d / d_eff: the features of the four channels and of neighbouring bands are correlated, so
  their independent product would be overconfident. d_eff is the effective number of
  independent features, the participation ratio (sum lambda)^2 / sum lambda^2 of the healthy
  runs' correlation matrix (Bretherton, Widmann, Dymnikov, Wallace and Blade 1999, "The
  effective number of spatial degrees of freedom of a time-varying field", J. Climate
  12:1990-2009, eq. 5), with at least MIN_RUNS_EFFECTIVE healthy runs; with fewer, d / d_eff
  = TEMPER (an estimate: about one channel's worth of evidence of four);
* prior: flat over the hypotheses (none and each fault@location equal), uniform over the
  severity grid, unless `prior` gives weights per hypothesis (the calibrated weight of "none":
  `calibrate`);
* result: probabilities per hypothesis (summing to 1 with "none"), the most probable one, its
  severity (posterior median) and 90 % interval (5 % and 95 % quantiles of its severity
  posterior on the grid, tempered by the fault's calibrated temperature, `calibrate_severity`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BANDS = ((1.0, 10.0), (10.0, 20.0), (20.0, 40.0), (40.0, 80.0), (80.0, 160.0), (160.0, 320.0),
         (320.0, 640.0), (640.0, 1000.0), (1000.0, 1400.0), (1400.0, 2000.0))
                                  # Hz: octaves from 10 Hz, split at the housed box modes
                                  # (1.15-1.21 kHz, MODEL.md 3.1); below 10 Hz one band (a 1.3 s
                                  # record resolves 2.5 Hz)
ENVELOPE_BANDS = ((500.0, 2000.0), (1500.0, 2040.0))
                                  # Hz: the squared envelope's bands: above the roughness bulk,
                                  # and above the housed box modes, where a spall's impacts stand
                                  # out most against the fleet (scenarios/IDENTIFY.md)
ENVELOPE_COMBS = {"outer": (("BPFO", "2xBPFO", "3xBPFO"), ()),
                  "inner": (("BPFI", "BPFI-shaft", "BPFI+shaft"), ("shaft",)),
                  "roller": (("2xBSF", "2xBSF-FTF", "2xBSF+FTF"), ("FTF",))}
                                  # each bearing fault's lines and its modulating rotations
                                  # (MODEL.md 3.1: an inner-race spall turns with the shaft, a
                                  # roller spall with the cage)
KURTOSIS_BANDS = ((1000.0, 2000.0),)
LINE_TOL = 0.02                   # relative: 1-2 % roller slip
ORDER_COUNT = 10
SIGMA_FLOOR_DB = 0.3
SEVERITY_GRID = 61
GRID_START = 0.75                 # the grid starts at this fraction of the smallest library
                                  # severity (tests/test_identify.py, scenarios/IDENTIFY.md)
EXTRAPOLATE = 0.5                 # the grid runs on past the largest library severity by this
                                  # fraction of its last step (a run at the library's largest
                                  # severity must be able to lie inside its interval)
TEMPER = 4.0                      # without enough healthy runs for the effective number: the
                                  # four channels see one bogie, about one channel's evidence
MIN_RUNS_EFFECTIVE = 10           # healthy runs needed to estimate the effective number
LIKELIHOOD = "multivariate"       # the features' joint Student-t with the fleet's correlation
                                  # ("independent": per feature, tempered by d / d_eff)
FALSE_ALARM = 0.05                # the healthy recordings of unseen units called faulty, the
                                  # rate the prior weight of "none" is calibrated to (`calibrate`)
PAIRED_SIGNATURES = True          # a fault's signature relative to its own unit's healthy runs
                                  # (`_unit_paired`); False: the faulty runs' raw means
SKIP_S = 0.2                      # s: a twin run starts at its static equilibrium plus a small
                                  # perturbation and rings for about 0.2 s (the dataset's
                                  # transient_note); the library's features leave it out
HEALTHY = "none"
LABELS = ("case", "key", "fault", "location", "severity", "severity_unit", "speed_kmh",
          "load_t", "seed", "unit", "signal_sha256")


def feature_names(channels=("ab1L", "ab1R", "ab2L", "ab2R")):
    env = [f"env{lo:g}-{hi:g}:{n}" for lo, hi in ENVELOPE_BANDS for n in ENVELOPE_COMBS]
    per = ([f"band:{lo:g}-{hi:g}" for lo, hi in BANDS] + env
           + [f"kurt:{lo:g}-{hi:g}" for lo, hi in KURTOSIS_BANDS] + ["order:wheel", "order:roller"])
    return [f"{c}:{p}" for c in channels for p in per]


def _db(x):
    return 10.0 * math.log10(max(float(x), 1e-30))


def channel_features(x, rate_hz, freqs):
    """The features of one channel (list, in the order of feature_names)."""
    from scipy.signal import welch
    from model.monitoring.signals import bandpass
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    nper = 2 ** int(math.floor(math.log2(max(n // 2, 16))))
    f, P = welch(x, rate_hz, nperseg=nper)
    out = []
    for lo, hi in BANDS:
        m = (f >= lo) & (f < hi)
        out.append(_db(np.trapezoid(P[m], f[m])) if m.sum() >= 2 else float("nan"))
    out += _comb_levels(x, rate_hz, freqs)
    for lo, hi in KURTOSIS_BANDS:
        xb = bandpass(x, rate_hz, (lo, min(hi, 0.45 * rate_hz)))
        out.append(_db(np.mean(xb ** 4) / max(np.mean(xb ** 2) ** 2, 1e-300)))
    w = np.hanning(n)
    A2 = np.abs(np.fft.rfft(x * w)) ** 2
    df = rate_hz / n
    for key in ("wheel", "roller"):
        f0 = freqs[key]
        e = b = 0.0
        for k in range(1, ORDER_COUNT + 1):
            i = int(round(k * f0 / df))
            lo, hi2 = int(round((k - 0.5) * f0 / df)), int(round((k + 0.5) * f0 / df))
            if hi2 >= A2.size or i < 2:
                break
            e += A2[max(i - 1, 0):i + 2].max()
            around = np.r_[A2[max(lo, 1):max(i - 1, 1)], A2[i + 2:hi2 + 1]]
            if around.size:
                b += np.median(around)
        out.append(_db(e / b) if b > 0 else float("nan"))
    return out


def _comb_levels(x, rate_hz, freqs):
    """Per bearing line set (ENVELOPE_COMBS) and envelope band (ENVELOPE_BANDS): 10 x the mean
    log10 find_line level of the squared-envelope spectrum at the set's lines, each line's
    background without the set's own sideband comb (model.monitoring.detectors.line_set_level,
    the baseline envelope detector's level); one envelope spectrum per band serves its sets."""
    from model.monitoring.detectors import line_set_level
    from model.monitoring.signals import squared_envelope_spectrum
    out = []
    for lo, hi in ENVELOPE_BANDS:
        try:
            f, S = squared_envelope_spectrum(x, rate_hz, (lo, min(hi, 0.45 * rate_hz)))
        except ValueError:
            out += [float("nan")] * len(ENVELOPE_COMBS)
            continue
        for lines, mod in ENVELOPE_COMBS.values():
            fl = [freqs[n] for n in lines if n in freqs]
            cm = [freqs[m] for m in mod if m in freqs]
            try:
                v = 10.0 * line_set_level(f, S, fl, LINE_TOL, cm)
            except ValueError:
                v = float("nan")
            out.append(v)
    return out


def features(signals, rate_hz, freqs):
    """Feature vector (numpy, feature_names order) of a recording (4 x n, m/s^2) with the
    characteristic frequencies freqs (Hz: wheel, roller, shaft, BPFO, BPFI, 2xBSF) of its
    operating point (model.monitoring.faults.expected_frequencies)."""
    return np.array([v for x in signals for v in channel_features(x, rate_hz, freqs)])


# --------------------------------------------------------------------------------------------
@dataclass
class Library:
    """Feature rows of twin runs: X (runs x features, dB), names, labels (dict of arrays, LABELS
    that exist), meta (the library's description)."""
    X: np.ndarray
    names: list
    labels: dict
    meta: dict

    @classmethod
    def from_table(cls, df, meta=None):
        """From a pandas DataFrame with the label columns and the feature columns."""
        names = [c for c in df.columns if c not in LABELS]
        labels = {c: df[c].to_numpy() for c in LABELS if c in df.columns}
        return cls(df[names].to_numpy(dtype=float), names, labels, meta or {})

    def operating_points(self):
        return sorted(set(zip(self.labels["speed_kmh"].astype(float),
                              self.labels["load_t"].astype(float))))


def nearest_point(library, speed_kmh, load_t):
    pts = library.operating_points()
    return min(pts, key=lambda p: (abs(p[1] - load_t), abs(p[0] - speed_kmh)))


def _scatter(Xh, groups):
    """(scatter per feature, number of independent groups, what they are).

    With bogie units (at least 3), the scatter is that of one recording of a unit the library
    has not seen: sqrt(s_b^2 + s_w^2), the between-unit and the within-unit (seed) variance
    components of the one-way random-effects model (the ANOVA estimates: s_w^2 the pooled
    within-unit variance, s_b^2 = var(unit means) - s_w^2 / m, m the harmonic mean of the runs per
    unit, floored at 0); with one run per unit, the runs' variance. The standard deviation of the
    unit means alone would leave out (1 - 1/m) of the seed scatter a single recording has."""
    if groups is not None:
        g = np.asarray(groups)
        ug = [u for u in dict.fromkeys(g.tolist())]
        if len(ug) >= 3 and len(ug) < len(g):
            M = np.array([np.nanmean(Xh[g == u], axis=0) for u in ug])
            m = np.array([(g == u).sum() for u in ug], dtype=float)
            resid = np.concatenate([Xh[g == u] - M[i] for i, u in enumerate(ug)])
            var_w = np.nansum(resid ** 2, axis=0) / max(len(g) - len(ug), 1)
            var_b = np.maximum(np.nanvar(M, axis=0, ddof=1) - var_w / (len(m) / np.sum(1 / m)),
                               0.0)
            return np.sqrt(var_b + var_w), len(ug), "units"
        if len(ug) >= 3:
            return np.nanstd(Xh, axis=0, ddof=1), len(ug), "units"
    return np.nanstd(Xh, axis=0, ddof=1), Xh.shape[0], "seeds"


def _unit_paired(X, L, at, h, mu_h):
    """(feature rows with each faulty run's unit offset removed, the number of runs paired).

    A faulty library run of bogie unit u at the operating point is taken relative to that
    unit's own healthy runs there and placed on the fleet's healthy mean: x - mean_h(u) + mu_h.
    The fault's signature is then the change the fault makes on a unit, not that change plus the
    offsets of the one or two units that carry it in the library (the 300-2000 Hz band levels
    differ between units by several dB, mostly through the wheels' roughness). Runs of units
    without healthy runs at the point, and libraries without a ``unit`` label, are left as
    they are."""
    if "unit" not in L:
        return X, 0
    units = L["unit"].astype(str)
    out = X.copy()
    paired = 0
    faulty = at & ~h
    for u in set(units[faulty]):
        hu = h & (units == u)
        if not hu.any():
            continue
        off = np.nanmean(X[hu], axis=0) - mu_h
        sel = faulty & (units == u)
        out[sel] = X[sel] - np.where(np.isfinite(off), off, 0.0)
        paired += int(sel.sum())
    return out, paired


def _shrunk_correlation(X):
    """(correlation matrix shrunk towards the identity, the shrinkage) of the runs X (n x d):
    R* = (1 - a) R + a mu I with mu = tr(R) / d and the Ledoit-Wolf intensity a = min(1, b^2 /
    d^2), b^2 = sum_k |z_k z_k^T - R|_F^2 / n^2, d^2 = |R - mu I|_F^2 (O. Ledoit, M. Wolf, "A
    well-conditioned estimator for large-dimensional covariance matrices", J. Multivariate
    Anal. 88 (2004) 365-411, lemma 3.2 and section 3.3, on the standardised runs z_k)."""
    X = np.asarray(X, dtype=float)
    n, d = X.shape
    sdv = X.std(axis=0)
    Z = (X - X.mean(axis=0)) / np.where(sdv > 0, sdv, 1.0)
    R = Z.T @ Z / n
    mu = np.trace(R) / d
    delta2 = float(np.sum((R - mu * np.eye(d)) ** 2))
    beta2 = float(sum(np.sum((np.outer(z, z) - R) ** 2) for z in Z)) / n ** 2
    a = 1.0 if delta2 <= 0 else min(1.0, beta2 / delta2)
    return (1 - a) * R + a * mu * np.eye(d), a


def _t_logpdf(z, nu):
    from scipy.special import gammaln
    return (gammaln((nu + 1) / 2) - gammaln(nu / 2) - 0.5 * math.log(nu * math.pi)
            - (nu + 1) / 2 * np.log1p(z * z / nu))


def _interp_rows(grid, xs, rows):
    """Piecewise-linear interpolation of the rows (len(xs) x features) at grid, extended
    linearly beyond the last anchor by the last segment's slope."""
    out = np.empty((grid.size, rows.shape[1]))
    for j in range(rows.shape[1]):
        out[:, j] = np.interp(grid, xs, rows[:, j])
        hi = grid > xs[-1]
        if hi.any():
            slope = (rows[-1, j] - rows[-2, j]) / (xs[-1] - xs[-2])
            out[hi, j] = rows[-1, j] + slope * (grid[hi] - xs[-1])
    return out


def posterior(x, library, speed_kmh, load_t, prior=None, severity_limits=None,
              severity_temper=None):
    """The posterior of feature vector x (library.names order) at the operating point; returns a
    dict (see the module docstring): probabilities, fault, location, severity,
    severity_interval, severity_grid / severity_posterior of the most probable fault@location,
    predicted (its mean features) and healthy (mean, scatter), operating point and counts."""
    L = library.labels
    v0, m0 = nearest_point(library, speed_kmh, load_t)
    at = (L["speed_kmh"].astype(float) == v0) & (L["load_t"].astype(float) == m0)
    fault = L["fault"].astype(str)
    h = at & (fault == HEALTHY)
    if h.sum() < 3:
        raise ValueError(f"the library has {int(h.sum())} healthy runs at {v0:g} km/h, "
                         f"{m0:g} t; at least 3 are needed for the fleet's scatter")
    Xh = library.X[h]
    groups = L["unit"][h] if "unit" in L else None
    sd, n_groups, kind = _scatter(Xh, groups)
    sd = np.where(np.isfinite(sd), np.maximum(sd, SIGMA_FLOOR_DB), np.nan)
    mu_h = np.nanmean(Xh, axis=0)
    use = np.isfinite(x) & np.isfinite(sd) & np.isfinite(mu_h)
    nu = max(n_groups - 1, 3)
    temper, d_eff = TEMPER, None
    ok = use & np.all(np.isfinite(Xh), axis=0) & (np.nanstd(Xh, axis=0) > 0)
    enough = Xh.shape[0] >= MIN_RUNS_EFFECTIVE and ok.sum() >= 2
    if LIKELIHOOD == "multivariate" and enough:
        use = ok
        Rs, _ = _shrunk_correlation(Xh[:, use])
        S = Rs * np.outer(sd[use], sd[use])
        Sinv = np.linalg.inv(S)
        logdet = float(np.linalg.slogdet(S)[1])
        d_use = int(use.sum())
        temper = 1.0

        def loglik(mu, n):
            f = 1 + 1 / n
            e = x[use] - mu[use]
            m2 = float(e @ Sinv @ e) / f
            return -0.5 * (nu + d_use) * math.log1p(m2 / nu) - 0.5 * (logdet + d_use * math.log(f))
    else:
        if enough:
            lam = np.linalg.eigvalsh(np.corrcoef(Xh[:, ok].T))
            d_eff = float(lam.sum() ** 2 / np.sum(lam ** 2))
            temper = max(1.0, float(use.sum()) / d_eff)

        def loglik(mu, n):
            z = (x[use] - mu[use]) / (sd[use] * math.sqrt(1 + 1 / n))
            return float(np.sum(_t_logpdf(z, nu) - np.log(sd[use] * math.sqrt(1 + 1 / n)))) / temper

    hyps = {HEALTHY: {"loglik": np.array([loglik(mu_h, h.sum())]), "grid": np.array([0.0]),
                      "means": [mu_h]}}
    loc = L["location"].astype(str)
    sev = L["severity"].astype(float)
    Xf, paired = _unit_paired(library.X, L, at, h, mu_h) if PAIRED_SIGNATURES else (library.X, 0)
    for name, where in sorted(set(zip(fault[at & (fault != HEALTHY)],
                                      loc[at & (fault != HEALTHY)]))):
        rows = at & (fault == name) & (loc == where)
        svals = sorted(set(sev[rows]))
        means = [np.nanmean(Xf[rows & (sev == s)], axis=0) for s in svals]
        counts = [int((rows & (sev == s)).sum()) for s in svals]
        anchors_s = np.array([0.0] + svals)
        anchors_m = np.array([mu_h] + means)
        top = svals[-1] + EXTRAPOLATE * (svals[-1] - anchors_s[-2])
        if severity_limits and name in severity_limits:
            top = min(top, severity_limits[name][1])
        grid = np.linspace(GRID_START * svals[0], max(top, svals[-1]), SEVERITY_GRID)
        mus = _interp_rows(grid, anchors_s, anchors_m)
        n_eff = np.interp(grid, svals, counts)
        hyps[f"{name}@{where}"] = {"loglik": np.array([loglik(m, n) for m, n in zip(mus, n_eff)]),
                                   "grid": grid, "means": mus, "fault": name, "location": where}
    prior = prior or {}
    logp = {}
    for k, hv in hyps.items():
        w = float(prior.get(k, 1.0))
        logp[k] = hv["loglik"] + (math.log(w) if w > 0 else -np.inf) - math.log(hv["grid"].size)
    top = max(float(np.max(v)) for v in logp.values())
    mass = {k: float(np.sum(np.exp(v - top))) for k, v in logp.items()}
    tot = sum(mass.values())
    probs = {k: m / tot for k, m in mass.items()}
    best = max(probs, key=probs.get)
    out = {"probabilities": probs, "operating_point": {"library_speed_kmh": v0,
                                                       "library_load_t": m0},
           "healthy_runs": int(h.sum()), "scatter_groups": n_groups, "scatter_over": kind,
           "features_used": int(use.sum()), "healthy_mean": mu_h, "scatter": sd,
           "temper": temper, "effective_features": d_eff, "paired_fault_runs": paired,
           "hypotheses": {}}
    for k, hv in hyps.items():
        p = np.exp(logp[k] - np.max(logp[k]))
        out["hypotheses"][k] = {"grid": hv["grid"], "posterior": p / p.sum()}
    T = float((severity_temper or {}).get(hyps[best].get("fault"), 1.0))
    out["severity_temper"] = T
    if best == HEALTHY:
        out.update(fault=HEALTHY, location="-", severity=0.0, severity_interval=[0.0, 0.0],
                   predicted=mu_h)
    else:
        hv = hyps[best]
        p = out["hypotheses"][best]["posterior"]
        q = severity_quantiles(hv["grid"], p, T)
        i = int(np.argmax(p))
        out.update(fault=hv["fault"], location=hv["location"], severity=q[1],
                   severity_interval=[q[0], q[2]], predicted=hv["means"][i])
    return out


def severity_limits() -> dict:
    """{fault name: (lowest, highest allowed severity)} of the fault registry
    (model.monitoring.faults.FAULTS), the bounds the severity grids stay within."""
    from model.monitoring.faults import FAULTS
    return {n: (ft.lo, ft.hi) for n, ft in FAULTS.items()}


def severity_quantiles(grid, p, temper=1.0):
    """[5 %, 50 %, 95 %] quantiles of the severity posterior p on the grid, tempered: p^(1/T)
    renormalised (T = temper >= 1 widens it; `calibrate_severity`)."""
    lp = np.log(np.maximum(np.asarray(p, dtype=float), 1e-300)) / max(float(temper), 1.0)
    w = np.exp(lp - lp.max())
    c = np.cumsum(w / w.sum())
    return [float(grid[min(int(np.searchsorted(c, a)), c.size - 1)]) for a in (0.05, 0.5, 0.95)]


SEVERITY_COVERAGE = 0.90          # the 90 % severity interval's target coverage
SEVERITY_TEMPERS = (1, 1.5, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128)


def calibrate_severity(library, severity_limits=None, coverage=SEVERITY_COVERAGE,
                       tempers=SEVERITY_TEMPERS):
    """The temperature T of the severity posterior per fault such that the tempered 90 % interval
    holds the true severity of the library's runs of that fault in at least `coverage` of them,
    each run scored against the library without its bogie unit (its own fault@location's
    posterior over the severity grid, whatever the call), over every operating point. The
    library's severity signatures are means of a few runs each, and the posterior, from many
    correlated features, takes their noise for information: untempered, its interval is too
    narrow for a unit it has not seen, the more so where the features stop growing with the
    severity (the spalls beyond about 1 mm, MODEL.md 3.1). T = the smallest of `tempers` that
    reaches the coverage (the largest if none does). Returns {fault: {"severity_temper",
    "coverage", "coverage_untempered", "runs", "left_out_by"}}."""
    L = library.labels
    fault = L["fault"].astype(str)
    by = "unit" if "unit" in L and len(set(L["unit"].astype(str))) >= 3 else "run"
    runs = {}
    for i in np.flatnonzero(fault != HEALTHY):
        try:
            post = posterior_left_out(library, i, by, severity_limits)
        except ValueError:
            continue
        hv = post["hypotheses"].get(f"{fault[i]}@{L['location'][i]}")
        if hv is not None:
            runs.setdefault(fault[i], []).append((hv["grid"], hv["posterior"],
                                                  float(L["severity"][i])))
    out = {}
    for name, rs in sorted(runs.items()):
        cover = {}
        for T in tempers:          # stops at the first that reaches the coverage, else the last
            cover[T] = sum(lo <= s <= hi for grid, p, s in rs
                           for lo, _, hi in [severity_quantiles(grid, p, T)]) / len(rs)
            if cover[T] >= coverage:
                break
        out[name] = {"severity_temper": float(T), "coverage": cover[T],
                     "coverage_untempered": cover[tempers[0]], "runs": len(rs),
                     "left_out_by": by}
    return out


# --------------------------------------------------------------------------------------------
def fault_odds(post):
    """log(mass of the most probable fault@location / mass of "none") of a posterior, the
    statistic the call "none" or a fault is decided by (with "none"'s prior weight w the call is
    a fault exactly when it exceeds log w)."""
    pr = dict(post["probabilities"])
    pn = pr.pop(HEALTHY)
    return math.log(max(pr.values()) / max(pn, 1e-300)) if pr else -math.inf


def calibrate(library, false_alarm=FALSE_ALARM, severity_limits=None):
    """The prior weight of "none" per operating point such that healthy recordings of units the
    library has not seen are called faulty at the rate false_alarm: each healthy run's
    `fault_odds` against the library without its unit (leave one unit out; without units, one
    run out), and log w = the k-th smallest of the n odds, k = ceil((1 - false_alarm)(n + 1))
    (the rank bound of the baseline diagnosis' thresholds: for exchangeable runs a new healthy
    recording exceeds it with probability 1 - k / (n + 1) <= false_alarm; with n < 1 /
    false_alarm - 1 runs, k = n and the rate is 1 / (n + 1), `expected_false_alarm`). Returns
    {"V@M": {"none_log_weight", "healthy_runs", "left_out_by", "false_alarm", "odds"}}; the
    flat prior (log w = 0) where there are fewer than 3 groups to leave out."""
    L = library.labels
    out = {}
    groups = L["unit"].astype(str) if "unit" in L else None
    for v0, m0 in library.operating_points():
        at = (L["speed_kmh"].astype(float) == v0) & (L["load_t"].astype(float) == m0)
        h = np.flatnonzero(at & (L["fault"].astype(str) == HEALTHY))
        by = "unit" if groups is not None and len(set(groups[h])) >= 3 else "run"
        odds = []
        for i in h:
            try:
                odds.append(fault_odds(posterior_left_out(library, i, by, severity_limits)))
            except ValueError:
                continue
        n = len(odds)
        thr, k = rank_bound(odds, false_alarm) if n else (0.0, 0)
        out[f"{v0:g}@{m0:g}"] = {"none_log_weight": thr if n >= 3 else 0.0,
                                 "expected_false_alarm": 1 - k / (n + 1) if n else None,
                                 "healthy_runs": n, "left_out_by": by,
                                 "false_alarm": false_alarm, "odds": [float(o) for o in odds]}
    return out


def posterior_left_out(library, i, by="unit", severity_limits=None):
    """The posterior of library run i against the library without its bogie unit (by "unit")
    or without the run alone (by "run"), at the run's own operating point; ValueError as
    `posterior`'s."""
    L = library.labels
    if by == "unit":
        units = L["unit"].astype(str)
        keep = units != units[i]
    else:
        keep = np.arange(library.X.shape[0]) != i
    sub = Library(library.X[keep], library.names, {k: a[keep] for k, a in L.items()}, {})
    return posterior(library.X[i], sub, float(L["speed_kmh"][i]), float(L["load_t"][i]), None,
                     severity_limits)


def rank_bound(values, false_alarm):
    """(the k-th smallest of the n values, k), k = ceil((1 - false_alarm)(n + 1)) at most n: the
    distribution-free bound a new exchangeable value exceeds with probability 1 - k / (n + 1)
    (the baseline diagnosis' rank threshold, scenarios/diagnosis.py `threshold`)."""
    srt = np.sort(np.asarray(values, dtype=float))
    k = min(math.ceil((1 - false_alarm) * (srt.size + 1) - 1e-9), srt.size)
    return float(srt[k - 1]), k
