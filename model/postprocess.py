"""Post-processing: axle-box accelerations, RMS, Welch PSD and its peaks, the paper's figures 10-15."""
from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks, welch

from model.bogie import STATE_NAMES

BOX_KEYS = {"ab1L": "z1L", "ab1R": "z1R", "ab2L": "z2L", "ab2R": "z2R"}


def transient_end(duration):
    """Start of the RMS/PSD window: 1 s, or 20 % of shorter runs (the initial transient is excluded)."""
    return min(1.0, 0.2 * duration)


def box_accelerations(result):
    """Vertical accelerations of the four axle boxes (m/s^2), dict key -> array."""
    return {k: result["qtt"][:, STATE_NAMES.index(v)] for k, v in BOX_KEYS.items()}


def psd(signal, fs, nperseg=None):
    """Welch PSD ((m/s^2)^2/Hz), Hann window, 50 % overlap, segments of about 1.6 s (<= signal)."""
    n = len(signal)
    nperseg = nperseg or int(min(n, 2 ** int(np.floor(np.log2(max(8, fs * 1.64))))))
    return welch(signal, fs=fs, nperseg=min(nperseg, n), detrend="constant")


def psd_peaks(f, p, count=4, fmax=1000.0):
    """Frequencies of the `count` largest local maxima of the PSD below fmax (descending power)."""
    sel = (f > 0) & (f <= fmax)
    idx, _ = find_peaks(p[sel])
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
def _fig(plt, rows=1, cols=1, h=3.2):
    return plt.subplots(rows, cols, figsize=(10, h * rows), squeeze=False)


def save_figures(result, spectra, outdir, title=""):
    """Figures like the paper's 10-15 as PNG files in outdir; returns the file names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, q = result["t"], result["q"]
    col = lambda n: q[:, STATE_NAMES.index(n)]  # noqa: E731
    files = []

    def save(fig, name):
        fig.suptitle(f"{name.split('_', 1)[1].replace('_', ' ')} {title}")
        fig.tight_layout()
        # fast zlib level: the default level 6 took a quarter of the figures' time
        fig.savefig(outdir / (name + ".png"), dpi=110, pil_kwargs={"compress_level": 1})
        plt.close(fig)
        files.append(name + ".png")

    # Fig 10: wheelset 1 roll and yaw, full run and zoom
    fig, ax = _fig(plt, 2, 2)
    zoom = (t >= 0.3) & (t <= 0.35)
    for r, (n, lab) in enumerate((("phi1", "roll"), ("psi1", "yaw"))):
        ax[r, 0].plot(t, col(n), lw=0.6)
        ax[r, 1].plot(t[zoom], col(n)[zoom], lw=0.8)
        for c in (0, 1):
            ax[r, c].set_xlabel("time (s)")
            ax[r, c].set_ylabel(f"wheelset 1 {lab} (rad)")
            ax[r, c].grid(alpha=0.3)
    ax[0, 1].set_title("zoom 0.30-0.35 s")
    save(fig, "fig10_wheelset1_roll_yaw")
    # Fig 11: lateral (axial) displacements of the wheelsets and the frame
    fig, ax = _fig(plt, 1, 1, 4)
    for n, lab in (("y1", "wheelset 1"), ("y2", "wheelset 2"), ("yF", "frame")):
        ax[0, 0].plot(t, 1e6 * col(n), lw=0.7, label=lab)
    ax[0, 0].set_xlabel("time (s)")
    ax[0, 0].set_ylabel("lateral displacement (µm)")
    ax[0, 0].legend()
    ax[0, 0].grid(alpha=0.3)
    save(fig, "fig11_lateral_displacements")
    # Fig 12: frame angles
    fig, ax = _fig(plt, 3, 1, 2.4)
    for r, (n, lab) in enumerate((("phiF", "roll"), ("thetaF", "pitch"), ("psiF", "yaw"))):
        ax[r, 0].plot(t, col(n), lw=0.7)
        ax[r, 0].set_ylabel(f"frame {lab} (rad)")
        ax[r, 0].set_xlabel("time (s)")
        ax[r, 0].grid(alpha=0.3)
    save(fig, "fig12_frame_angles")
    # Fig 13: axle-box lateral displacements
    fig, ax = _fig(plt, 1, 1, 4)
    for b in ("1L", "1R", "2L", "2R"):
        ax[0, 0].plot(t, 1e6 * col("y" + b), lw=0.7, label="ab" + b)
    ax[0, 0].set_xlabel("time (s)")
    ax[0, 0].set_ylabel("axle-box lateral displacement (µm)")
    ax[0, 0].legend()
    ax[0, 0].grid(alpha=0.3)
    save(fig, "fig13_axlebox_lateral")
    # Fig 14: axle-box vertical acceleration, 0.3-0.5 s
    acc = box_accelerations(result)
    fig, ax = _fig(plt, 2, 1, 3)
    zoom = (t >= 0.3) & (t <= 0.5)
    for r, keys in enumerate((("ab1L", "ab1R"), ("ab2L", "ab2R"))):
        for k in keys:
            ax[r, 0].plot(t[zoom], acc[k][zoom], lw=0.7, label=k)
        ax[r, 0].set_xlabel("time (s)")
        ax[r, 0].set_ylabel("vertical acceleration (m/s²)")
        ax[r, 0].legend()
        ax[r, 0].grid(alpha=0.3)
    save(fig, "fig14_axlebox_acceleration")
    # Fig 15: PSD with peaks
    fig, ax = _fig(plt, 2, 1, 3.2)
    for r, keys in enumerate((("ab1L", "ab1R"), ("ab2L", "ab2R"))):
        for k in keys:
            f, p = spectra[k]
            sel = f <= 1000
            ax[r, 0].semilogy(f[sel], p[sel] + 1e-300, lw=0.7, label=k)
            for fp in psd_peaks(f, p, 2):
                ax[r, 0].annotate(f"{fp:.1f} Hz", (fp, p[np.argmin(abs(f - fp))]), fontsize=7)
        ax[r, 0].set_xlabel("frequency (Hz)")
        ax[r, 0].set_ylabel("PSD ((m/s²)²/Hz)")
        ax[r, 0].legend()
        ax[r, 0].grid(alpha=0.3)
    save(fig, "fig15_axlebox_psd")
    return files
