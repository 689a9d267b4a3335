"""Outputs a person can read: where the axle-box signals carry information, labels that do not
collide, summary.json with units and peaks strongest first (model.postprocess, scenarios.nominal).

The window and floor logic is checked on damped sinusoids with known envelope and frequency.
"""
import json

import numpy as np
import pytest

from model import postprocess as pp
from model.bogie import STATE_NAMES

FS = 5000.0


def result_from(acc, t):
    """A result dict whose four axle-box accelerations are acc (dict box -> array)."""
    qtt = np.zeros((len(t), len(STATE_NAMES)))
    for k, v in acc.items():
        qtt[:, STATE_NAMES.index(pp.BOX_KEYS[k])] = v
    return {"t": t, "q": np.zeros_like(qtt), "qt": np.zeros_like(qtt), "qtt": qtt}


def damped(t, f, zeta, amp=30.0):
    wn = 2 * np.pi * f
    return amp * np.exp(-zeta * wn * t) * np.sin(wn * np.sqrt(1 - zeta ** 2) * t)


def test_ringing_window_of_a_damped_mode_is_its_decay_time():
    t = np.arange(0, 1.0, 1 / FS)
    f, zeta = 600.0, 0.05
    a = damped(t, f, zeta)
    end = pp.ringing_window(t, {"ab1L": a})
    tau = 1 / (zeta * 2 * np.pi * f)                 # envelope exp(-t / tau)
    assert end == pytest.approx(tau * np.log(1 / pp.RING_DROP), abs=1.5 / f)   # within a period
    # a sustained oscillation (limit cycle, defect) has no such window
    assert pp.ringing_window(t, {"ab1L": np.sin(2 * np.pi * 170 * t)}) is None


def test_transient_psd_peaks_at_the_damped_frequency():
    t = np.arange(0, 0.2, 1 / FS)
    f, zeta = 600.0, 0.2
    fr, p = pp.transient_psd(damped(t, f, zeta), FS)
    fd = pp.oscillatory_modes([(f, zeta)], 1000.0)
    assert fd == [pytest.approx(f * np.sqrt(1 - zeta ** 2))]
    # the periodogram of a damped sinusoid peaks near fd (shifted below it by at most the damping)
    assert abs(fr[np.argmax(p)] - fd[0]) < 0.05 * f
    # overdamped (real) modes carry no frequency to mark
    assert pp.oscillatory_modes([(70.0, 1.0), (5.0, 0.18)], 1000.0) == [pytest.approx(5 * np.sqrt(1 - 0.18 ** 2))]


def test_floor_detected_after_the_decay_not_in_a_sustained_response():
    t = np.arange(0, 1.0, 1 / FS)
    rng = np.random.default_rng(1)
    noise = 1e-9 * rng.standard_normal(len(t))       # round-off-like floor, 1e10 below the transient
    acc = {k: damped(t, 600.0, 0.2) + noise for k in pp.BOX_KEYS}
    res = result_from(acc, t)
    _, _, spectra, _ = pp.summarize_boxes(res, FS)
    info = pp.information(res, spectra)
    assert info["ringing_window_s"] is not None and all(info["at_floor"].values())
    acc = {k: np.sin(2 * np.pi * 170 * t) * 5.0 + noise for k in pp.BOX_KEYS}
    res = result_from(acc, t)
    _, _, spectra, _ = pp.summarize_boxes(res, FS)
    info = pp.information(res, spectra)
    assert info["ringing_window_s"] is None and not any(info["at_floor"].values())


def _overlaps(texts, renderer):
    boxes = [tx.get_window_extent(renderer) for tx in texts if tx.get_text()]
    bad = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            if boxes[i].overlaps(boxes[j]):
                bad.append((texts[i].get_text(), texts[j].get_text()))
    return bad


def test_mode_and_peak_labels_do_not_collide():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    # the linearised model's clusters (Hz): 205/213, 252/261/266, 552/555, 590/608
    freqs = [5.3, 17.1, 94.6, 130.4, 148.5, 205.2, 212.6, 251.8, 261.0, 266.1, 551.8, 555.4, 589.6, 607.6]
    f = np.linspace(0, 1000, 4001)
    p = sum(np.exp(-0.5 * ((f - fc) / 3.0) ** 2) for fc in (142.0, 147.0, 263.0, 266.6)) + 1e-6
    fig, ax = plt.subplots(figsize=(10, 3.0))
    ax.semilogy(f, p)
    pp._mark_modes(ax, freqs, 1000.0)
    pp._label_peaks(ax, f, p, 4, 1000.0)
    ax.set_xlim(0, 1000)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    assert _overlaps(ax.texts, r) == []
    plt.close(fig)


def test_spread_levels_keeps_labels_apart():
    xs = np.array([551.8, 555.4, 589.6, 607.6, 251.8, 261.0, 266.1, 5.3])
    lv = pp.spread_levels(xs, 45.0)
    for k in set(lv):
        on = np.sort(xs[lv == k])
        assert np.all(np.diff(on) >= 45.0)


@pytest.fixture(scope="module")
def nominal_run(tmp_path_factory):
    from scenarios import nominal
    d = tmp_path_factory.mktemp("nominal")
    nominal.run(duration=0.3, out=str(d), quiet=True)
    return d


def test_summary_units_and_peak_order(nominal_run):
    s = json.loads((nominal_run / "summary.json").read_text())
    suffixes = ("_s", "_hz", "_kg", "_N", "_m_s2", "_deg", "_rad_s", "_kmh", "_t", "_m2_s4_hz")
    for k in s:
        if k in ("units", "rig", "parameters", "psd_peaks_order", "psd_at_numerical_floor",
                 "psd_at_numerical_floor_means"):
            continue
        assert k.endswith(suffixes) or k in s["units"], f"summary.json key {k!r} has no unit"
    assert set(s["units"]["static_state"]) == set(s["static_state"])
    assert set(s["units"]["perturbation"]) == set(s["perturbation"])
    assert s["units"]["static_state"]["psi1"] == "rad" and s["units"]["static_state"]["z1L"] == "m"
    assert "strongest first" in s["psd_peaks_order"]
    # independent: Welch PSD of the stored accelerations over the RMS window, peaks by power
    from scipy.signal import welch
    ts = np.load(nominal_run / "timeseries.npz")
    t = ts["t"]
    w = t >= s["rms_window_s"][0]
    for k, peaks in s["psd_peaks_hz"].items():
        x = ts[f"acc_{k}"][w]
        f, p = welch(x, fs=s["output_rate_hz"], nperseg=pp.psd(x, s["output_rate_hz"])[0].size * 2 - 2,
                     detrend="constant")
        power = [p[np.argmin(abs(f - fp))] for fp in peaks]
        assert power == sorted(power, reverse=True)
        assert [e["frequency_hz"] for e in s["psd_peaks"][k]] == peaks


def test_nominal_writes_its_files_named_by_it(nominal_run):
    head = (nominal_run / "solution.txt").read_text().splitlines()[1]
    assert "written by scenarios.nominal" in head
    for n in ("fig10_wheelset1_roll_yaw", "fig14_axlebox_acceleration", "fig15_axlebox_psd"):
        assert (nominal_run / f"{n}.png").stat().st_size > 20000
