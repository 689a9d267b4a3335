"""The rig's speed from a recording: from the tach pulse, or from the wheel and roller orders.

The front wheelset rolls on the rig rollers without slip (up to the creepage, 1e-3), so its
rotation rate is f_w = V / (2 pi r_wheel) and each roller's f_R = V / (2 pi r_roller), V the
surface speed. Both bodies carry running-surface roughness, which a body of circumference C can
only hold at the wavelengths C / n (model/monitoring/bench.py): the axle-box spectrum is a set of lines at
the harmonics n f_w and n f_R. The ratio f_R / f_w = r_wheel / r_roller is fixed by the rig's
geometry (0.46 / 0.175 = 2.63 on BOGLAB), so the two combs together fix V: a comb at V / 2 has
every other line empty, one at 2 V misses half the lines, and only the true V places both combs.

* `speed_from_tach(tach, rate_hz, r_wheel)`: the tach gives one pulse per revolution of the front
  wheelset; f_w is the number of rising edges (mid-level crossings, interpolated) over their span.
* `speed_from_orders(signals, rate_hz, r_wheel, r_roller)`: the spectral peaks of the channels
  below PEAK_FMAX_HZ (Hann window, power summed over the channels; a peak is a local maximum
  PEAK_DB over a running low percentile of the spectrum) are matched against the roller comb
  and the wheel comb for every V on a grid (relative step a quarter bin at the highest peak).
  A comb's score: the matched peaks' weight (dB over background) - UNMATCHED_PENALTY x mean
  weight x its lines without a peak between its lowest and highest matched harmonic (the orders
  a body's roughness holds); the speed's score is the smaller of the two combs' (the true speed
  places lines on both; a fault's own harmonic comb fits one comb at a wrong speed, not the
  other). Refined on a grid ten times finer, then V by least squares through the roller comb's
  peaks (f_p = n_p V / (2 pi r_roller): the rollers are driven at V, while the wheel's effective
  rolling radius differs from r_wheel by the lateral position and the creepage, so its comb
  matches within WHEEL_REL_TOL). precision_kmh: half a bin over the root sum of squares of the
  matched harmonics' rates per unit speed (a few 0.01 km/h for a 1 s record).
  `estimate_speed` uses the tach if there is one, else the orders, and refuses an orders
  estimate whose combs explain less than MIN_EXPLAINED of the peaks, hold fewer than
  MIN_ROLLER_LINES / MIN_WHEEL_LINES lines, or leave MAX_SUBHARMONIC_GAIN of the peaks that the
  combs at a half or a third of the speed explain (a comb at twice the true speed holds every
  other line of the true one: the pick is then a multiple of the speed).
"""
from __future__ import annotations

import math

import numpy as np

PEAK_DB = 10.0            # a spectral peak: this far above the running background (dB)
BACKGROUND_BINS = 51      # width of the running background window (bins)
BACKGROUND_PERCENTILE = 20
UNMATCHED_PENALTY = 0.5   # weight of an empty comb line, in mean peak weights
# the wheel comb's rate over its nominal V / (2 pi r_wheel): its effective rolling radius differs
# by the lateral position and the creepage (0.05-0.13 % in healthy twin runs at 50 km/h)
WHEEL_REL_TOL = 1e-3
TOL_BINS = 0.5            # a peak matches a comb line within this many bins (parabolic peak
                          # position)
MIN_PEAKS = 6
# peaks above this are not used: the roughness lines lie below V / (shortest wavelength), while a
# bearing fault's impacts ring the box resonances (1-2 kHz) with a dense comb of their own
PEAK_FMAX_HZ = 600.0
V_RANGE_KMH = (5.0, 200.0)


def speed_from_tach(tach, rate_hz, r_wheel):
    """(speed km/h, wheel rate Hz, number of pulses) from a once-per-revolution pulse train;
    None if it has fewer than 3 rising edges."""
    x = np.asarray(tach, dtype=float)
    lo, hi = np.percentile(x, 1), np.percentile(x, 99)
    if not hi > lo:
        # a pulse train narrower than 1 % of the record (the dataset's tach: one sample per
        # revolution) has both percentiles at its base level: its extremes are the levels
        lo, hi = float(np.min(x)), float(np.max(x))
    if not hi > lo:
        return None
    mid = 0.5 * (lo + hi)
    i = np.flatnonzero((x[:-1] < mid) & (x[1:] >= mid))
    if i.size < 3:
        return None
    t = (i + (mid - x[i]) / (x[i + 1] - x[i])) / rate_hz
    f_w = (t.size - 1) / (t[-1] - t[0])
    return 3.6 * 2 * math.pi * r_wheel * f_w, f_w, int(t.size)


def spectral_peaks(signals, rate_hz):
    """(peak frequencies Hz, weights dB over background, bin width Hz) of the channel-summed
    Hann power spectrum."""
    from scipy.ndimage import percentile_filter
    x = np.atleast_2d(np.asarray(signals, dtype=float))
    x = x - x.mean(axis=1, keepdims=True)
    w = np.hanning(x.shape[1])
    P = (np.abs(np.fft.rfft(x * w, axis=1)) ** 2)
    P = (P / np.maximum(np.median(P, axis=1, keepdims=True), 1e-300)).sum(axis=0)
    L = 10 * np.log10(np.maximum(P, 1e-300))
    bg = percentile_filter(L, BACKGROUND_PERCENTILE, size=BACKGROUND_BINS, mode="nearest")
    E = L - bg
    df = rate_hz / x.shape[1]
    k = np.arange(2, E.size - 1)
    pk = k[(E[k] > PEAK_DB) & (L[k] >= L[k - 1]) & (L[k] > L[k + 1]) & (k * df <= PEAK_FMAX_HZ)]
    # sub-bin peak position (parabola through the log spectrum)
    a, b, c = L[pk - 1], L[pk], L[pk + 1]
    den = a - 2 * b + c
    off = np.where(den != 0, 0.5 * (a - c) / np.where(den != 0, den, 1), 0.0)
    return (pk + np.clip(off, -0.5, 0.5)) * df, E[pk], df


def _matched(f0, fp, df, rel=0.0):
    """(harmonic numbers, matched mask) of the peaks fp against the comb(s) f0 (broadcast):
    within TOL_BINS bins, or rel x the frequency if that is wider."""
    n = np.rint(fp / f0)
    return n, (n >= 1) & (np.abs(fp - n * f0) <= np.maximum(TOL_BINS * df, rel * fp))


def _comb_scores(k, v_kmh, fp, wp, df, pen, rel=0.0):
    """Score of the comb f0 = k V for every V of v_kmh: the weight of the peaks on it minus pen
    x its lines without a peak between its lowest and highest matched harmonic (a body's
    roughness is realised over a band of orders)."""
    n, m = _matched(np.asarray(v_kmh, dtype=float)[:, None] * k, fp[None, :], df, rel)
    cnt = m.sum(axis=1)
    lo = np.where(m, n, np.inf).min(axis=1)
    hi = np.where(m, n, -np.inf).max(axis=1)
    span = np.where(cnt > 0, hi - lo + 1, 0)
    return (m * wp[None, :]).sum(axis=1) - pen * np.maximum(span - cnt, 0)


def explained_near(v_kmh, fp, df, r_wheel, r_roller):
    """The largest fraction of the peaks fp (Hz; bin width df) that the roller and wheel combs
    explain together at a speed within +-SUBHARMONIC_SPAN of v_kmh."""
    kr, kw = 1 / (3.6 * 2 * math.pi * r_roller), 1 / (3.6 * 2 * math.pi * r_wheel)
    return max(float((_matched(w * kr, fp, df)[1]
                      | _matched(w * kw, fp, df, WHEEL_REL_TOL)[1]).sum()) / fp.size
               for w in v_kmh * np.exp(np.linspace(-SUBHARMONIC_SPAN, SUBHARMONIC_SPAN, 81)))


def subharmonic_gain(v_kmh, fp, df, r_wheel, r_roller, v_min=V_RANGE_KMH[0]):
    """How much more of the peaks the combs at v/2 or v/3 explain than those at v (each at its
    best within SUBHARMONIC_SPAN; sub-multiples below v_min not tried). At twice the true speed
    the combs hold only the even harmonics and the true speed's combs explain the odd ones too:
    the gain is the share of the peaks on odd harmonics, about a half; at the true speed only
    chance coincidences with the half-order lines add."""
    at_v = explained_near(v_kmh, fp, df, r_wheel, r_roller)
    return max(explained_near(v_kmh / k, fp, df, r_wheel, r_roller) - at_v
               if v_kmh / k >= v_min else 0.0 for k in (2, 3))


def speed_from_orders(signals, rate_hz, r_wheel, r_roller, v_range=V_RANGE_KMH):
    """(speed km/h, info) from the roller and wheel order lines of the channels; None if the
    spectrum has fewer than MIN_PEAKS peaks. Score of a speed: the smaller of the roller comb's
    and the wheel comb's (both bodies carry roughness, so the true speed places lines on both;
    a bearing fault's own harmonic comb, BPFO say, fits one comb at a wrong speed but not the
    other). The speed is the rollers' surface speed (their comb's least squares); the wheel comb
    matches within WHEEL_REL_TOL, its effective rolling radius differing from r_wheel by the
    lateral position and the creepage. info: peaks, roller_lines, wheel_lines (matched),
    precision_kmh, wheel_radius_ratio (effective rolling radius / r_wheel), subharmonic_gain
    (how much more of the peaks the combs at V/2 or V/3 explain than those at V, each at its
    best within +-SUBHARMONIC_SPAN: a comb at a multiple of the true speed holds only every
    second or third line, and the true speed's comb explains the peaks it leaves)."""
    fp, wp, df = spectral_peaks(signals, rate_hz)
    o = np.argsort(fp)
    fp, wp = fp[o], wp[o]
    if fp.size < MIN_PEAKS:
        return None
    kr, kw = 1 / (3.6 * 2 * math.pi * r_roller), 1 / (3.6 * 2 * math.pi * r_wheel)
    pen = UNMATCHED_PENALTY * wp.mean()

    def score(grid):
        return np.concatenate([np.minimum(_comb_scores(kr, g, fp, wp, df, pen),
                                          _comb_scores(kw, g, fp, wp, df, pen, WHEEL_REL_TOL))
                               for g in np.array_split(grid, max(1, grid.size // 1000))])

    step = 0.5 * TOL_BINS * df / (fp[-1] + df)
    grid = np.exp(np.arange(math.log(v_range[0]), math.log(v_range[1]), step))
    v = grid[int(np.argmax(score(grid)))]
    fine = v * np.exp(np.arange(-2 * step, 2 * step, step / 10))
    sf = score(fine)
    v = float(np.median(fine[sf >= sf.max() - 1e-9]))
    n, m = _matched(v * kr, fp, df)             # least squares: f_p = n_p V kr
    prec = float("nan")
    if m.sum() >= 2:
        a = n[m] * kr
        v = float(np.sum(a * fp[m]) / np.sum(a * a))
        prec = df / (2 * math.sqrt(np.sum(a * a)))
    nw, mw = _matched(v * kw, fp, df, WHEEL_REL_TOL)
    gain = subharmonic_gain(v, fp, df, r_wheel, r_roller, v_range[0])
    rho = 1.0
    if mw.sum() >= 2:
        a = nw[mw] * kw * v
        rho = float(np.sum(a * fp[mw]) / np.sum(a * a))
    return float(v), {"peaks": int(fp.size), "roller_lines": int(m.sum()),
                      "wheel_lines": int(mw.sum()),
                      "explained_fraction": float((m | mw).sum() / fp.size),
                      "subharmonic_gain": float(gain),
                      "precision_kmh": float(prec), "wheel_radius_ratio": float(1.0 / rho)}


# a speed from the orders is used only if its two combs explain at least MIN_EXPLAINED of the
# spectral peaks, with at least MIN_ROLLER_LINES and MIN_WHEEL_LINES lines on each, and the combs
# at a half or a third of it do not explain MAX_SUBHARMONIC_GAIN more of the peaks (then the pick
# is a multiple of the true speed, or ambiguous). Chosen on the 480 runs of the full library with
# the doubled healthy fleet (scenarios/designs/library_fleet32.toml: 40 and 80 km/h, 10 t,
# roller-bearing law, the record after its first 0.2 s, every fault of the library); the blind
# test's 192 recordings of six other units were held out (scenarios/IDENTIFY.md, "The speed from
# the orders"). With the peaks up to 2 kHz the spalls' impact comb at the box resonances took the
# score at wrong speeds, hence PEAK_FMAX_HZ.
MIN_EXPLAINED = 0.4
MIN_ROLLER_LINES = 5
MIN_WHEEL_LINES = 15
MAX_SUBHARMONIC_GAIN = 0.15
SUBHARMONIC_SPAN = 0.002   # relative search about V / k for its comb's best fit


def estimate_speed(recording, r_wheel, r_roller):
    """The operating point's speed from a `model.monitoring.recordings.Recording`: from its tach if it
    has one, else from the wheel and roller orders. Returns a dict (speed_kmh, method
    "tach" | "orders", and the estimate's details); ValueError saying why if neither gives a
    trustworthy speed (then the speed must be given)."""
    if recording.tach is not None:
        t = speed_from_tach(recording.tach, recording.tach_rate_hz, r_wheel)
        if t is None:
            raise ValueError("the tach channel has fewer than 3 pulses")
        return {"speed_kmh": float(t[0]), "method": "tach",
                "detail": f"{t[2]} tach pulses, wheel rate {t[1]:.4g} Hz, r_wheel "
                          f"{r_wheel:g} m"}
    o = speed_from_orders(recording.signals, recording.rate_hz, r_wheel, r_roller)
    if o is None:
        raise ValueError("the spectrum has no order lines to estimate the speed from")
    v, info = o
    if (info["roller_lines"] < MIN_ROLLER_LINES or info["wheel_lines"] < MIN_WHEEL_LINES
            or info["explained_fraction"] < MIN_EXPLAINED):
        raise ValueError(f"the orders do not fix the speed: the best combs, at {v:.1f} km/h, "
                         f"hold {info['roller_lines']} roller and {info['wheel_lines']} wheel "
                         f"lines and explain {info['explained_fraction']:.0%} of the "
                         f"{info['peaks']} spectral peaks (needed: {MIN_ROLLER_LINES}, "
                         f"{MIN_WHEEL_LINES} and {MIN_EXPLAINED:.0%})")
    if info["subharmonic_gain"] >= MAX_SUBHARMONIC_GAIN:
        raise ValueError(f"the orders do not fix the speed: the combs at a half or a third of "
                         f"the best, {v:.1f} km/h, explain {info['subharmonic_gain']:.0%} more of "
                         f"the {info['peaks']} spectral peaks (a multiple of the true speed, or "
                         f"ambiguous; allowed below {MAX_SUBHARMONIC_GAIN:.0%})")
    return {"speed_kmh": float(v), "method": "orders",
            "detail": f"{info['roller_lines']} roller and {info['wheel_lines']} wheel order "
                      f"lines (r_roller {r_roller:g} m, r_wheel {r_wheel:g} m), precision "
                      f"{info['precision_kmh']:.2g} km/h, wheel rolling radius "
                      f"{info['wheel_radius_ratio']:.4f} x nominal", **info}
