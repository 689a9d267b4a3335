"""Post-processing: axle-box accelerations, RMS, Welch PSD and its peaks, the paper's figures 10-15."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from scenarios.common import safe_write
from model.bogie import STATE_NAMES

BOX_KEYS = {"ab1L": "z1L", "ab1R": "z1R", "ab2L": "z2L", "ab2R": "z2R"}


def transient_end(duration):
    """Start of the RMS/PSD window: 1 s, or 20 % of shorter runs (the initial transient is excluded)."""
    return min(1.0, 0.2 * duration)


def box_accelerations(result):
    """Vertical accelerations of the four axle boxes (m/s^2), dict key -> array."""
    return {k: result["qtt"][:, STATE_NAMES.index(v)] for k, v in BOX_KEYS.items()}


# The three spectral estimates below are scipy.signal's welch, periodogram and find_peaks (without
# conditions) written out in numpy: importing scipy.signal imports scipy.stats (its peak finding
# needs it), about 0.5 s of CPU at every start of a command that only needs these three.
# tests/test_spectra.py holds them against scipy.signal.

def _one_sided_density(X, fs, scale, n):
    """|X|^2 / (fs scale) of rfft bins X (last axis) of an n-point transform, one-sided: every bin
    but 0 and (n even) n / 2 doubled."""
    P = (X.real ** 2 + X.imag ** 2) / (fs * scale)
    P[..., 1:(n + 1) // 2] *= 2.0
    return P


def welch(x, fs, nperseg):
    """Welch PSD of x (scipy.signal.welch with nperseg, its defaults otherwise): periodic Hann
    window, 50 % overlap (nperseg // 2 samples), each segment's mean removed, density scaling,
    one-sided, the mean over the segments. Returns (frequencies Hz, PSD)."""
    x = np.asarray(x, dtype=float)
    step = nperseg - nperseg // 2
    starts = step * np.arange((len(x) - nperseg) // step + 1)
    seg = x[starts[:, None] + np.arange(nperseg)]
    seg = seg - seg.mean(axis=1, keepdims=True)
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    P = _one_sided_density(np.fft.rfft(seg * w, axis=1), fs, np.sum(w * w), nperseg)
    return np.fft.rfftfreq(nperseg, 1.0 / fs), P.mean(axis=0)


def periodogram(x, fs, nfft):
    """Periodogram of x with a rectangular window, its mean removed, zero-padded to nfft points
    (scipy.signal.periodogram with window="boxcar", detrend="constant"), density scaling,
    one-sided. Returns (frequencies Hz, PSD)."""
    x = np.asarray(x, dtype=float)
    P = _one_sided_density(np.fft.rfft(x - x.mean(), n=nfft), fs, len(x), nfft)
    return np.fft.rfftfreq(nfft, 1.0 / fs), P


def local_maxima(x):
    """Indices of the local maxima of x (scipy.signal.find_peaks(x)[0]): samples higher than both
    neighbours; a flat top higher than both sides counts once, at its middle sample (the left of
    the two middle ones). The first and last samples are never maxima."""
    x = np.asarray(x)
    out = []
    i, last = 1, len(x) - 1
    while i < last:
        if x[i - 1] < x[i]:
            j = i + 1
            while j < last and x[j] == x[i]:
                j += 1
            if x[j] < x[i]:
                out.append((i + j - 1) // 2)
                i = j
        i += 1
    return np.array(out, dtype=np.intp)


def psd(signal, fs, nperseg=None):
    """Welch PSD ((m/s^2)^2/Hz), Hann window, 50 % overlap, segments of about 1.6 s (<= signal)."""
    n = len(signal)
    nperseg = nperseg or int(min(n, 2 ** int(np.floor(np.log2(max(8, fs * 1.64))))))
    return welch(signal, fs=fs, nperseg=min(nperseg, n))


def psd_peaks(f, p, count=4, fmax=1000.0):
    """Frequencies of the `count` largest local maxima of the PSD below fmax (descending power)."""
    sel = (f > 0) & (f <= fmax)
    idx = local_maxima(p[sel])
    if len(idx) == 0:
        return []
    order = idx[np.argsort(p[sel][idx])[::-1]][:count]
    return [float(v) for v in f[sel][order]]


def summarize_boxes(result, f_out):
    t = result["t"]
    t0 = transient_end(t[-1])
    w = t >= t0
    acc = box_accelerations(result)
    rms, peaks, spectra = {}, {}, {}
    for k, a in acc.items():
        x = a[w]
        rms[k] = float(np.sqrt(np.mean((x - x.mean()) ** 2)))
        f, p = psd(x, f_out)
        spectra[k] = (f, p)
        peaks[k] = psd_peaks(f, p)
    return rms, peaks, spectra, t0


# ---------------------------------------------------------------------------------------------
# What carries information in a run that starts from a perturbed equilibrium
BOX_WORDS = {"ab1L": "front left", "ab1R": "front right", "ab2L": "rear left", "ab2R": "rear right"}
RING_DROP = 1e-3        # the ringing window ends where |a| stays below this fraction of its peak
FLOOR_RATIO = 1e-12     # PSD more than 120 dB below the transient's peak PSD: numerical floor
PAPER_WINDOW_S = (0.30, 0.50)   # the paper's Fig. 14 zoom


def box_label(key):
    """'axle box 1L (front left)': the one name for an axle box in every figure."""
    return f"axle box {key[2:]} ({BOX_WORDS[key]})"


def ringing_window(t, acc, drop=RING_DROP, min_s=0.02):
    """End time of the window in which the perturbed modes ring, or None for a sustained response.

    The window runs from the start to the time after which max |a| over the four boxes stays
    below `drop` times its peak (at least `min_s`). A response that has not decayed so by half of
    the run is sustained (a limit cycle, a defect's excitation): None.
    """
    t = np.asarray(t, dtype=float)
    a = np.max(np.abs(np.vstack([np.asarray(v, dtype=float) for v in acc.values()])), axis=0)
    env = np.maximum.accumulate(a[::-1])[::-1]          # max |a| from t on
    peak = env[0]
    if not np.isfinite(peak) or peak <= 0:
        return None
    below = np.nonzero(env < drop * peak)[0]
    if len(below) == 0 or t[below[0]] > 0.5 * t[-1]:
        return None
    return float(max(t[below[0]], min(min_s, t[-1])))


def transient_psd(x, fs, nfft_factor=4):
    """Periodogram of a decaying transient (rectangular window: the signal itself decays to ~0)."""
    return periodogram(x, fs=fs, nfft=nfft_factor * len(x))


def floor_level(peak_psd):
    """PSD level of the numerical floor of a run whose transient peaks at peak_psd ((m/s^2)^2/Hz)."""
    return FLOOR_RATIO * peak_psd


def at_floor(p, level, f=None, fmin=20.0):
    """True if the PSD (above fmin Hz) lies below the floor level everywhere: no information."""
    p = np.asarray(p, dtype=float)
    if f is not None:
        p = p[np.asarray(f) >= fmin]
    return bool(len(p) and np.max(p) < level)


def information(result, spectra, fmin=20.0):
    """Where a run's axle-box signals carry information (shared by Figs. 14/15 and summary.json).

    Returns dict: ringing_window_s (end of the window where the perturbed modes ring, None if the
    response is sustained), ring_spectra {box: (f, PSD)} of that window, floor_psd (the numerical
    floor level: FLOOR_RATIO times the transient's peak PSD) and at_floor {box: bool}: True if the
    post-transient PSD (spectra, above fmin Hz) lies below the floor everywhere.
    """
    t = result["t"]
    fs = 1.0 / (t[1] - t[0]) if len(t) > 1 else 1.0
    acc = box_accelerations(result)
    t_ring = ringing_window(t, acc)
    ring = {}
    if t_ring is not None:
        rw = t <= t_ring
        ring = {k: transient_psd(acc[k][rw], fs) for k in acc}
        peak = max(float(np.max(p)) for _, p in ring.values())
    else:
        peak = max(float(np.max(p)) for _, p in spectra.values())
    level = floor_level(peak)
    floor = {k: at_floor(p, level, f, fmin) if t_ring is not None else False
             for k, (f, p) in spectra.items()}
    return {"ringing_window_s": t_ring, "ring_spectra": ring, "floor_psd": level, "at_floor": floor}


def spread_levels(xs, min_gap):
    """Stagger levels (0, 1, 2, ...) for labels at positions xs so that labels on one level are at
    least min_gap apart: a greedy first-fit in the order of xs. Returns the level of each x."""
    order = np.argsort(xs)
    last = []                # last x placed on each level
    levels = np.zeros(len(xs), dtype=int)
    for i in order:
        for k, lx in enumerate(last):
            if xs[i] - lx >= min_gap:
                last[k] = xs[i]
                levels[i] = k
                break
        else:
            last.append(xs[i])
            levels[i] = len(last) - 1
    return levels


def oscillatory_modes(modes, fmax):
    """Damped natural frequencies (Hz) of the underdamped modes below fmax, duplicates merged."""
    fd = sorted(f * np.sqrt(1.0 - z * z) for f, z, *_ in (modes or []) if 0 <= z < 1)
    out = []
    for f in fd:
        if 0 < f <= fmax and (not out or f - out[-1] > 0.5):
            out.append(f)
    return out


# ---------------------------------------------------------------------------------------------
def _fig(plt, rows=1, cols=1, h=3.2):
    return plt.subplots(rows, cols, figsize=(10, h * rows), squeeze=False)


def _layout(fig, title_lines=2):
    """Fixed margins in inches (room for the suptitle's lines, tick labels, axis labels and axes
    titles): the same result as tight_layout for these figures without its extra text-measuring
    draw, which took a quarter of the figures' time."""
    w, h = fig.get_size_inches()
    rows, cols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    titled = any(a.get_title() for a in fig.axes if a.get_subplotspec().is_first_row())
    top, bottom, left, right = 0.3 + 0.22 * title_lines + 0.3 * titled, 0.5, 0.85, 0.3
    gap_v, gap_h = 0.8, 0.95          # between rows: x label and the next axes' title; columns: y label
    axes_h = (h - top - bottom - gap_v * (rows - 1)) / rows
    axes_w = (w - left - right - gap_h * (cols - 1)) / cols
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        hspace=gap_v / axes_h, wspace=gap_h / axes_w)


def _envelope(x, y, n_max=4000):
    """(x, y) decimated for drawing: the min and the max of y in each of n_max / 2 equal bins, in
    time order, so that a line plot looks the same at screen resolution (a 10 s run has 50 001
    samples per curve; the figures are 1100 pixels wide)."""
    n = len(x)
    if n <= n_max:
        return x, y
    m = n_max // 2
    k = n // m
    base = np.arange(m) * k
    blocks = y[:m * k].reshape(m, k)
    lo, hi = base + np.argmin(blocks, axis=1), base + np.argmax(blocks, axis=1)
    idx = np.concatenate((np.sort(np.stack((lo, hi), axis=1), axis=1).ravel(), np.arange(m * k, n)))
    return x[idx], y[idx]


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def _power_of_ten(value, _pos=None):
    """Tick label 10^k in plain text with Unicode superscripts (10\u207b\u2075): drawn without
    mathtext, which took a fifth of the figures' time."""
    if not value > 0:
        return ""
    k = math.log10(value)
    return "10" + str(int(round(k))).translate(_SUPERSCRIPT) if abs(k - round(k)) < 1e-6 else ""


def _log_y(ax):
    """Logarithmic y axis labelled at the decades (plain-text labels, no minor labels)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(_power_of_ten))
    ax.yaxis.set_minor_formatter(NullFormatter())


TITLES = {
    "fig10_wheelset1_roll_yaw": "Fig. 10: roll and yaw angle of the front wheelset (wheelset 1)",
    "fig11_lateral_displacements": "Fig. 11: lateral displacements of the two wheelsets and the frame",
    "fig12_frame_angles": "Fig. 12: roll, pitch and yaw angle of the bogie frame",
    "fig13_axlebox_lateral": "Fig. 13: lateral displacements of the four axle boxes",
    "fig14_axlebox_acceleration": "Fig. 14: vertical acceleration of the four axle boxes",
    "fig15_axlebox_psd": "Fig. 15: power spectral density of the axle-box vertical accelerations",
}


def _mark_modes(ax, freqs, fmax):
    """Dashed lines at the linearised model's frequencies, labelled in Hz on staggered rows."""
    import matplotlib.transforms as mtransforms
    tr = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    lv = spread_levels(np.asarray(freqs), 0.045 * fmax)
    for f, k in zip(freqs, lv):
        ax.axvline(f, color="0.55", lw=0.6, ls="--", zorder=0)
        ax.text(f, 0.03 + 0.075 * k, f"{f:.0f}", transform=tr, fontsize=6.5, color="0.3",
                ha="center", va="bottom", bbox=dict(fc="white", ec="none", pad=0.3, alpha=0.8))


def _label_peaks(ax, f, p, count, fmax):
    """The `count` strongest peaks of p labelled with their frequency, labels staggered."""
    pk = psd_peaks(f, p, count, fmax)
    if not pk:
        return pk
    lv = spread_levels(np.asarray(pk), 0.09 * fmax)
    for fp, k in zip(pk, lv):
        i = int(np.argmin(abs(f - fp)))
        ax.annotate(f"{fp:.1f} Hz", (fp, p[i]), xytext=(4, 3 + 9 * k), textcoords="offset points",
                    fontsize=7, arrowprops=dict(arrowstyle="-", lw=0.5, color="0.3"))
    return pk


def distinct_curves(curves, rel=1e-3, log=False):
    """[(label, y)] with curves that coincide on the figure (max difference below rel of the
    first one's range: less than a line width) merged into one entry labelled 'A = B': a curve
    drawn over its twin hides it, and its legend entry points at nothing visible (the lateral
    motions of boxes 1L and 1R differ by 1e-4 of their range in the nominal case). log: compare
    on a logarithmic axis (log10 of the values)."""
    groups = []
    view = (lambda v: np.log10(np.abs(v) + 1e-300)) if log else (lambda v: v)  # noqa: E731
    for label, y in curves:
        y = np.asarray(y)
        for labels, y0 in groups:
            a, b = view(y0), view(y)
            scale = max(float(np.ptp(a)), 1e-300)
            if a.shape == b.shape and float(np.max(np.abs(b - a))) <= rel * scale:
                labels.append(label)
                break
        else:
            groups.append(([label], y))
    note = f" (within {rel:.1%} of the {'logarithmic range' if log else 'range'})"
    return [(" = ".join(labels) + (note if len(labels) > 1 else ""), y) for labels, y in groups]


FIGURES = tuple(TITLES)   # the figures' names (file name without .png), in drawing order


def save_figures(result, spectra, outdir, title="", modes=None, perturbation=None, info=None,
                 names=None):
    """Figures like the paper's 10-15 as PNG files in outdir; returns the file names.

    modes: the linearised model's modes (model.linearize.modes) to mark in Fig. 15;
    perturbation: {coordinate: value} of the initial perturbation, for the figure notes;
    names: the figures to draw (default: all of FIGURES). Each file is written (through
    scenarios.common.safe_write) as soon as it is drawn; `figure_pngs` draws them without
    writing.
    """
    files = []
    for name, png in figure_pngs(result, spectra, title, modes, perturbation, info, names):
        safe_write.write_output(Path(outdir) / (name + ".png"), png)
        files.append(name + ".png")
    return files


def figure_pngs(result, spectra, title="", modes=None, perturbation=None, info=None, names=None):
    """The figures `names` (default: all of FIGURES, in that order) drawn as PNG files in memory:
    yields (name, PNG bytes), one figure at a time; arguments as `save_figures`. result needs
    "t", "q" and "qtt".

    Figs. 14 and 15 show where the information is: in a run that decays, the window in which the
    perturbed modes ring (and, below, the decay and the post-transient spectrum at the numerical
    floor, said so on the figure); in a sustained response, the paper's 0.30-0.50 s window and
    the spectrum after the transient.
    """
    names = FIGURES if names is None else tuple(names)
    unknown = [n for n in names if n not in _DRAW]
    if unknown:
        raise ValueError(f"unknown figure {', '.join(unknown)}; the figures are {', '.join(FIGURES)}")
    import io
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, q = result["t"], result["q"]
    fs = 1.0 / (t[1] - t[0]) if len(t) > 1 else 1.0
    pert = ", ".join(f"{k} = {v * 1e3:g} {'mrad' if k.startswith(('phi', 'psi', 'theta')) else 'mm'}"
                     for k, v in (perturbation or {}).items())
    info = info or information(result, spectra)
    d = _FigureData(t=t, col=lambda n: q[:, STATE_NAMES.index(n)], fmax=min(1000.0, 0.5 * fs),
                    start=(f"response to the initial perturbation {pert} of the static equilibrium"
                           if pert else "response from the initial state"),
                    acc=box_accelerations(result), info=info, t_ring=info["ringing_window_s"],
                    spectra=spectra, modes=modes, pairs=(("ab1L", "ab1R"), ("ab2L", "ab2R")))
    for name in names:
        fig, sub = _DRAW[name](plt, d)
        fig.suptitle(f"{TITLES[name]} {title}" + (f"\n{sub}" if sub else ""), fontsize=11)
        _layout(fig, 2 if sub else 1)
        buf = io.BytesIO()
        # fast zlib level: the default level 6 took a quarter of the figures' time
        fig.savefig(buf, format="png", dpi=110, pil_kwargs={"compress_level": 1})
        plt.close(fig)
        yield name, buf.getvalue()


class _FigureData:
    """What the figures are drawn from (see figure_pngs)."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def _fig10(plt, d):
    """Wheelset 1 roll and yaw, full run and zoom (the ringing window, or 50 ms of a sustained run)."""
    t, col, t_ring = d.t, d.col, d.t_ring
    fig, ax = _fig(plt, 2, 2)
    if t_ring is not None:
        z0, z1, ztext = t[0], t_ring, f"zoom 0-{t_ring:.3f} s: the perturbed modes ring (as Fig. 14)"
    else:
        z0, z1 = (0.30, 0.35) if t[-1] >= 0.35 else (0.6 * t[-1], 0.7 * t[-1])
        ztext = f"zoom {z0:.2f}-{z1:.2f} s of the sustained response"
    zoom = (t >= z0) & (t <= z1)
    for r, (n, lab) in enumerate((("phi1", "roll"), ("psi1", "yaw"))):
        ax[r, 0].plot(*_envelope(t, 1e3 * col(n)), lw=0.6)
        if zoom.any():
            ax[r, 1].plot(t[zoom], 1e3 * col(n)[zoom], lw=0.8)
        for c in (0, 1):
            ax[r, c].set_xlabel("time (s)")
            ax[r, c].set_ylabel(f"{lab} angle (mrad)")
            ax[r, c].grid(alpha=0.3)
    ax[0, 0].set_title("whole run", fontsize=10)
    ax[0, 1].set_title(ztext, fontsize=10)
    return fig, d.start


def _fig11(plt, d):
    """Lateral (axial) displacements of the wheelsets and the frame."""
    fig, ax = _fig(plt, 1, 1, 4)
    for n, lab in (("y1", "front wheelset (1)"), ("y2", "rear wheelset (2)"), ("yF", "frame")):
        ax[0, 0].plot(*_envelope(d.t, 1e6 * d.col(n)), lw=0.7, label=lab)
    ax[0, 0].set_xlabel("time (s)")
    ax[0, 0].set_ylabel("lateral displacement (µm)")
    ax[0, 0].legend()
    ax[0, 0].grid(alpha=0.3)
    return fig, d.start


def _fig12(plt, d):
    """Frame angles."""
    fig, ax = _fig(plt, 3, 1, 2.4)
    for r, (n, lab) in enumerate((("phiF", "roll"), ("thetaF", "pitch"), ("psiF", "yaw"))):
        ax[r, 0].plot(*_envelope(d.t, 1e3 * d.col(n)), lw=0.7)
        ax[r, 0].set_ylabel(f"frame {lab} (mrad)")
        ax[r, 0].set_xlabel("time (s)")
        ax[r, 0].grid(alpha=0.3)
    return fig, d.start


def _fig13(plt, d):
    """Axle-box lateral displacements."""
    fig, ax = _fig(plt, 1, 1, 4)
    for lab, y in distinct_curves([(box_label("ab" + b), 1e6 * d.col("y" + b))
                                   for b in ("1L", "1R", "2L", "2R")]):
        ax[0, 0].plot(*_envelope(d.t, y), lw=0.7, label=lab)
    ax[0, 0].set_xlabel("time (s)")
    ax[0, 0].set_ylabel("lateral displacement (µm)")
    ax[0, 0].legend()
    ax[0, 0].grid(alpha=0.3)
    return fig, d.start


def _fig14(plt, d):
    """Axle-box vertical acceleration where it carries information."""
    t, acc, t_ring = d.t, d.acc, d.t_ring
    if t_ring is not None:
        w0, w1 = t[0], t_ring
        why = (f"0-{t_ring:.3f} s: the perturbed modes ring until |a| stays below "
               f"{RING_DROP:g} of its peak; bottom: the decay over the whole run")
    else:
        w0, w1 = PAPER_WINDOW_S if t[-1] >= PAPER_WINDOW_S[1] else (0.6 * t[-1], t[-1])
        why = f"sustained response: {w0:.2f}-{w1:.2f} s (the paper's window); bottom: the whole run"
    fig, ax = _fig(plt, 3, 1, 2.7)
    win = (t >= w0) & (t <= w1)
    for r, keys in enumerate(d.pairs):
        for lab, y in distinct_curves([(box_label(k), acc[k][win]) for k in keys]):
            ax[r, 0].plot(t[win], y, lw=0.7, label=lab)
        ax[r, 0].set_xlabel("time (s)")
        ax[r, 0].set_ylabel("vertical acceleration (m/s²)", fontsize=8)
        ax[r, 0].legend(fontsize=8, loc="upper right")
        ax[r, 0].grid(alpha=0.3)
    a_all = ax[2, 0]
    for lab, y in distinct_curves([(box_label(k), np.abs(acc[k])) for k in acc], log=True):
        a_all.semilogy(*_envelope(t, y + 1e-300), lw=0.4, label=lab)
    _log_y(a_all)
    a_all.axvspan(w0, w1, color="tab:green", alpha=0.12, label="window shown above")
    if t_ring is not None and t[-1] >= PAPER_WINDOW_S[1]:
        pw = (t >= PAPER_WINDOW_S[0]) & (t <= PAPER_WINDOW_S[1])
        amax = max(float(np.max(np.abs(acc[k][pw]))) for k in acc)
        a_all.axvspan(*PAPER_WINDOW_S, color="tab:grey", alpha=0.2,
                      label=f"the paper's window 0.30-0.50 s: here max |a| = {amax:.1e} m/s²")
    top = max(float(np.max(np.abs(acc[k]))) for k in acc)
    low = min(float(np.min(np.abs(acc[k][t > 0.01 * t[-1]]) + 1e-300)) for k in acc)
    a_all.set_ylim(max(low, 1e-14 * top, 1e-300), 30 * top)
    a_all.set_xlabel("time (s)")
    a_all.set_ylabel("|vertical acceleration| (m/s²)", fontsize=8)
    a_all.legend(fontsize=7, loc="upper right", ncol=2)
    a_all.grid(alpha=0.3)
    return fig, why


def _fig15(plt, d):
    """PSD where it carries information, the linearised model's frequencies marked."""
    t, acc, info, spectra, fmax = d.t, d.acc, d.info, d.spectra, d.fmax
    freqs = oscillatory_modes(d.modes, fmax)
    ring, level = info["ring_spectra"], info["floor_psd"]
    rows = 3 if ring else 2
    fig, ax = _fig(plt, rows, 1, 3.0)
    src = ring if ring else spectra
    for r, keys in enumerate(d.pairs):
        a = ax[r, 0]
        f = src[keys[0]][0]
        sel = (f > 0) & (f <= fmax)
        for lab, p in distinct_curves([(box_label(k), src[k][1][sel]) for k in keys], log=True):
            a.semilogy(f[sel], p + 1e-300, lw=0.8, label=lab)
        _log_y(a)
        f, p = src[keys[0]]
        pm = 0.5 * (src[keys[0]][1] + src[keys[1]][1])
        _label_peaks(a, f, pm, 3, fmax)
        sel = (f > 0) & (f <= fmax)
        lo, hi = float(np.min(pm[sel]) + 1e-300), float(np.max(pm[sel]) + 1e-300)
        a.set_ylim(lo / 30 ** 2, hi * 30)      # room for the labels below and above the curves
        if freqs:
            _mark_modes(a, freqs, fmax)
        a.set_xlim(0, fmax)
        a.set_xlabel("frequency (Hz)")
        a.set_ylabel("PSD ((m/s²)²/Hz)", fontsize=8)
        a.legend(fontsize=8, loc="upper right")
        a.grid(alpha=0.3)
    if ring:
        t_ring = d.t_ring
        a = ax[2, 0]
        floor_all = all(info["at_floor"].values())
        f = spectra[next(iter(acc))][0]
        sel = (f > 0) & (f <= fmax)
        for lab, p in distinct_curves([(box_label(k), spectra[k][1][sel]) for k in acc], log=True):
            a.semilogy(f[sel], p + 1e-300, lw=0.6, label=lab)
        _log_y(a)
        a.axhline(level, color="k", lw=0.8, ls=":")
        t0 = transient_end(t[-1])
        a.set_title(f"after the transient ({t0:.3g}-{t[-1]:.3g} s, the window of summary.json's RMS and "
                    f"PSD peaks)", fontsize=9)
        note = (f"dotted: {10 * np.log10(1 / FLOOR_RATIO):.0f} dB below the transient's peak PSD "
                f"({level:.0e} (m/s²)²/Hz); below it: numerical floor (round-off, integration error)")
        if floor_all:
            note = "At the numerical floor above 20 Hz: no information left in this window.\n" + note
        a.text(0.99, 0.95, note, transform=a.transAxes, ha="right", va="top", fontsize=7.5,
               bbox=dict(fc="lightyellow", ec="0.6", pad=2))
        a.set_xlim(0, fmax)
        a.set_xlabel("frequency (Hz)")
        a.set_ylabel("PSD ((m/s²)²/Hz)", fontsize=8)
        a.legend(fontsize=7, loc="lower left", ncol=2)
        a.grid(alpha=0.3)
        sub = (f"top: the ringing window 0-{t_ring:.3f} s (periodogram); dashed: damped natural "
               f"frequencies of the linearised model (Hz)")
    else:
        sub = (f"after the transient ({transient_end(t[-1]):.3g}-{t[-1]:.3g} s, Welch); dashed: damped "
               f"natural frequencies of the linearised model (Hz)")
    return fig, sub


_DRAW = dict(zip(FIGURES, (_fig10, _fig11, _fig12, _fig13, _fig14, _fig15)))
