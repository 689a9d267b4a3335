"""The detector registry: the features a fault is detected with, one entry each.

A detector turns one accelerometer record (one channel, after the start-up window) into one
number, its *feature*; `scenarios.diagnosis` sets a threshold on it from the healthy runs of the
same operating point and reports false-alarm and detection rates. An entry (`Detector`) says

* ``name``: the id used in diagnosis.json and model/monitoring/diagnosis.toml ([detectors]);
* ``feature(x, fs, lines, cfg) -> float``: the feature of the record x (1-D array, any unit) at
  the sample rate fs (Hz), given ``lines`` (dict line name -> Hz: the lines the detector reads at
  the case's speed, `lines_for`) and ``cfg`` (the [detector] table of model/monitoring/diagnosis.toml);
  NaN where it cannot be computed;
* ``two_sided``: the fault may move the feature either way (tested on |z|), else upwards only;
* ``faults``: the faults it is reported for: "all", "with_lines" (the faults with characteristic
  lines of their own) or a tuple of fault names;
* ``min_revolutions`` of ``rotation`` (a line name of `scenarios.common.dataset_case.expected_frequencies`,
  e.g. "wheel", "roller", "FTF" the cage, or "modulation": the slowest modulating rotation of the
  fault's own lines, `modulation_hz`, or their lowest line where they have no modulation): the
  shortest analysed record the feature is meaningful for; a shorter one is reported with a
  warning (scenarios.diagnosis `record_warnings`);
* ``per_fault``: the feature depends on the fault (its lines), so it is computed once per fault
  present and named ``<name>:<fault>`` (the envelope detector ``env:outer_race``, ...).

Adding a detector is one `register` call with its function (and a test of it: see
tests/test_detectors.py, which registers a toy detector and runs it through scenarios.diagnosis).

The features (log10 of a level, so that the healthy runs' scatter is near-Gaussian):

* ``sk``: the kurtogram's spectral kurtosis of its best band (impulsiveness);
* ``order:wheel`` / ``order:roller``: energy at the first order_count harmonics of the wheel
  (roller) rate up to order_fmax_hz over the background between them (`order_energy`);
* ``env``: mean log10 line level of the squared-envelope spectrum in the kurtogram's band at the
  fault's own lines, the background taken without the fault's sideband comb (`envelope_level`);
* ``rms``: the RMS, one-sided; ``level``: the same, two-sided (a fault that moves static load
  lowers one box's level and raises another's).
"""
from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from typing import Callable

import numpy as np

ROTATIONS = ("wheel", "shaft", "roller", "FTF", "modulation")
FAULT_SETS = ("all", "with_lines")


@dataclass(frozen=True)
class Detector:
    """One registered detector (see the module docstring)."""
    name: str
    feature: Callable
    two_sided: bool = False
    faults: object = "all"
    min_revolutions: float = 1.0
    rotation: str = "wheel"
    per_fault: bool = False
    description: str = ""

    def reported_for(self, fault, has_lines):
        """Whether this detector's rate is reported for `fault` (has_lines: the fault has
        characteristic lines of its own)."""
        if self.faults == "all":
            return True
        if self.faults == "with_lines":
            return bool(has_lines)
        return fault in self.faults

    def feature_id(self, fault=None):
        """The id of this detector's result for a fault: ``env:outer_race`` for a per-fault one."""
        return f"{self.name}:{fault}" if self.per_fault and fault is not None else self.name


DETECTORS: dict[str, Detector] = {}


def register(name, feature, *, two_sided=False, faults="all", min_revolutions=1.0,
             rotation="wheel", per_fault=False, description=""):
    """Add a detector to the registry (the same name again replaces the entry); returns it."""
    if not re.fullmatch(r"[a-z][a-z0-9_:]*", name or ""):
        raise ValueError(f"detector name {name!r}: lower-case letters, digits, '_' and ':'")
    if not callable(feature):
        raise ValueError(f"detector {name}: feature must be a function (x, fs, lines, cfg)")
    if faults not in FAULT_SETS and not (isinstance(faults, tuple) and faults):
        raise ValueError(f"detector {name}: faults must be 'all', 'with_lines' or a tuple of "
                         f"fault names, got {faults!r}")
    if rotation not in ROTATIONS:
        raise ValueError(f"detector {name}: rotation {rotation!r}: allowed {', '.join(ROTATIONS)}")
    if not (math.isfinite(min_revolutions) and min_revolutions > 0):
        raise ValueError(f"detector {name}: min_revolutions = {min_revolutions!r} must be > 0")
    d = Detector(name, feature, bool(two_sided), faults, float(min_revolutions), rotation,
                 bool(per_fault), description)
    DETECTORS[name] = d
    return d


def unregister(name):
    """Remove a detector (a test's toy detector)."""
    DETECTORS.pop(name, None)


def get(det_id):
    """The registry entry of a detector id (``env:inner_race`` -> the ``env`` entry)."""
    if det_id in DETECTORS:
        return DETECTORS[det_id]
    base = det_id.split(":", 1)[0]
    if base in DETECTORS and DETECTORS[base].per_fault:
        return DETECTORS[base]
    raise KeyError(f"unknown detector {det_id!r}; registered: {', '.join(DETECTORS)}")


# --------------------------------------------------------------------------------------------
# lines and record lengths
def modulation_hz(lines):
    """The modulating frequencies (Hz) of a set of lines {name: Hz}: the spacing B of every
    sideband pair 'A-B' / 'A+B' (lines[A] - lines['A-B']), and the rotation rates among the lines
    themselves (shaft, FTF, wheel, roller). An inner-race spall turns through the load zone once
    per shaft turn (BPFI +- shaft), a rolling-element spall with the cage (2xBSF +- FTF)."""
    out = set()
    for name, f in lines.items():
        m = re.fullmatch(r"(.+)[-+](\w+)", name)
        if m and m.group(1) in lines:
            out.add(round(abs(lines[m.group(1)] - f), 9))
        elif name in ("shaft", "FTF", "wheel", "roller"):
            out.add(round(f, 9))
    return sorted(v for v in out if v > 0)


def lines_for(det, fault, freqs, fault_lines):
    """The lines {name: Hz} detector `det` reads for `fault` at the frequencies `freqs`
    (expected_frequencies at the case's speed); fault_lines(fault) -> the fault's line names."""
    if det.per_fault:
        return {n: freqs[n] for n in fault_lines(fault) if n in freqs}
    if det.rotation in freqs:
        return {det.rotation: freqs[det.rotation]}
    return {}


def revolution_hz(det, lines, freqs):
    """Rate (Hz) of the rotation whose revolutions `det.min_revolutions` counts."""
    if det.rotation == "modulation":
        # no modulation (an outer-race spall in the fixed load zone): the lowest line itself
        m = modulation_hz(lines) or sorted(v for v in lines.values() if v > 0)
        return min(m) if m else freqs.get("shaft", freqs.get("wheel"))
    return freqs.get(det.rotation)


def min_record_s(det, lines, freqs):
    """The shortest analysed record (s) for the detector: min_revolutions / rotation rate."""
    f = revolution_hz(det, lines, freqs)
    return det.min_revolutions / f if f else 0.0


# --------------------------------------------------------------------------------------------
# the features
_KCACHE: dict = {}


def kurtogram_of(x, fs, cfg):
    """model.monitoring.signals.kurtogram of x with window lengths 2^4 .. 2^12 of at least
    cfg["min_windows"] windows each, remembered for the last few records (sk and env share it)."""
    from model.monitoring.signals import kurtogram
    key = (hashlib.blake2b(np.ascontiguousarray(x).tobytes(), digest_size=16).digest(), fs,
           int(cfg["min_windows"]))
    if key not in _KCACHE:
        if len(_KCACHE) > 16:
            _KCACHE.clear()
        wl = [2 ** j for j in range(4, 13) if 2 ** j * cfg["min_windows"] <= x.size]
        _KCACHE[key] = kurtogram(x, fs, window_lengths=wl)
    return _KCACHE[key]


def min_samples(cfg):
    """Fewest samples of an analysed record: the kurtogram's shortest window (16 samples) with
    min_windows windows."""
    return 16 * int(cfg["min_windows"])


def envelope_level(x, fs, freqs, tol, band=None, comb_hz=()):
    """Mean log10 find_line level of the squared-envelope spectrum at the frequencies freqs
    (Hz; those within the spectrum and above 3 bins); band None = the kurtogram's; comb_hz: the
    modulating frequencies whose sideband comb is kept out of each line's background."""
    from model.monitoring.signals import kurtogram, squared_envelope_spectrum
    if band is None:
        band = kurtogram(x, fs).band
    f, S = squared_envelope_spectrum(x, fs, band)
    return line_set_level(f, S, freqs, tol, comb_hz)


def line_set_level(f, S, freqs, tol, comb_hz=()):
    """Mean log10 find_line level of the spectrum (f, S) at the frequencies freqs (Hz; those
    within the spectrum and above 3 bins), each line's background without the sideband comb of
    comb_hz; NaN where no line has a finite level."""
    from model.monitoring.signals import find_line
    df = f[1] - f[0]
    lv = [find_line(f, S, f0, tol, comb_hz=comb_hz)["level"] for f0 in freqs
          if 3 * df < f0 and f0 * (1 + 0.3) < f[-1]]
    lv = [v for v in lv if math.isfinite(v) and v > 0]
    return float(np.mean(np.log10(lv))) if lv else float("nan")


def order_energy(x, fs, f0, cfg):
    """log10 (energy at the orders k f0, k = 1 .. order_count, k f0 <= order_fmax_hz) / (their
    background), from the Hann amplitude spectrum of x: each order's peak within +- order_bins,
    its background the median over the bins between the neighbouring half orders
    ((k -+ 1/2) f0) without those +- order_bins."""
    w = np.hanning(x.size)
    A2 = (np.abs(np.fft.rfft((x - x.mean()) * w)) * 2 / w.sum()) ** 2
    df = fs / x.size
    nb = int(cfg["order_bins"])
    e = b = 0.0
    for k in range(1, int(cfg["order_count"]) + 1):
        fk = k * f0
        lo, hi = int(round((fk - 0.5 * f0) / df)), int(round((fk + 0.5 * f0) / df))
        if fk > cfg["order_fmax_hz"] or hi >= A2.size:
            break
        i = int(round(fk / df))
        around = np.r_[A2[max(lo, 1):i - nb], A2[i + nb + 1:hi + 1]]
        if around.size < 2:
            continue
        e += A2[i - nb:i + nb + 1].max()
        b += np.median(around)
    return float(np.log10(e / b)) if b > 0 and e > 0 else float("nan")


def sk_feature(x, fs, lines, cfg):
    """log10 of the kurtogram's spectral kurtosis of its best band."""
    k = kurtogram_of(x, fs, cfg)
    return math.log10(k.sk_max) if k.sk_max > 0 else float("nan")


def rms_feature(x, fs, lines, cfg):
    """log10 of the RMS about the mean."""
    return math.log10(max(float(np.std(x)), 1e-30))


def _order_feature(rotation):
    def feature(x, fs, lines, cfg):
        return order_energy(x, fs, lines[rotation], cfg) if rotation in lines else float("nan")
    feature.__doc__ = f"log10 energy at the {rotation} orders over their background (order_energy)."
    return feature


def env_feature(x, fs, lines, cfg):
    """Mean log10 line level of the squared-envelope spectrum in the kurtogram's band at the
    lines given, each line's background without the sideband comb of the lines' modulating
    frequencies (`modulation_hz`)."""
    if not lines:
        return float("nan")
    k = kurtogram_of(x, fs, cfg)
    comb = modulation_hz(lines) if cfg.get("exclude_sidebands", True) else ()
    return envelope_level(x, fs, list(lines.values()), cfg["line_tol"], k.band, comb)


# The shipped detectors. min_revolutions are estimates, each from what the feature needs:
register("sk", sk_feature, rotation="wheel", min_revolutions=2.0,
         description="impacts: a wheel or roller flat strikes once per turn of its body; two "
                     "wheel turns hold at least two impacts of every such defect")
register("order:wheel", _order_feature("wheel"), rotation="wheel", min_revolutions=4.0,
         description="the order comb at the wheel rate: each order's +- order_bins peak and a "
                     "background between the half orders need f0 >= 4 bins, T >= 4 turns")
register("order:roller", _order_feature("roller"), rotation="roller", min_revolutions=4.0,
         description="the order comb at the roller rate, as order:wheel")
register("env", env_feature, faults="with_lines", per_fault=True, rotation="modulation",
         min_revolutions=5.0,
         description="envelope lines of the fault; the background between a line's sidebands "
                     "at f_mod (find_line comb_hz keeps +- 1.5 bins of each out) needs f_mod >= "
                     "5 bins of 1/T, T >= 5 turns of the modulating rotation (the cage for a "
                     "rolling-element spall, the shaft for a race spall)")
register("rms", rms_feature, rotation="wheel", min_revolutions=1.0,
         description="level, one-sided; the wheel roughness repeats once per turn")
register("level", rms_feature, two_sided=True, rotation="wheel", min_revolutions=1.0,
         description="level, two-sided (a fault that moves static load lowers one box's level "
                     "and raises another's)")
