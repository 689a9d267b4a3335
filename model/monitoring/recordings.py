"""Axle-box recordings in: one reader per file format, the channel map, and the checks.

A recording is the four axle-box accelerometer channels of the rig (ab1L, ab1R, ab2L, ab2R:
box 1 = front wheelset, on the rollers; L = +y side; vertical, positive up, m/s^2, the
twin's channels of model/monitoring/bench.py) and, if the file has one, the tach (a once-per-revolution
pulse of the front wheelset). `read_recording(path, case=None, channel_map=None, rate_hz=None)`
returns a `Recording` with the four channels in m/s^2 at rate_hz.

Formats (chosen by the file's ending), each read through the format's maintained library:

* ``.nc``   the project's dataset file (scenarios.dataset; xarray, engine h5netcdf): one case
  (``case``) of ``acceleration(case, channel, time)``, and ``tach(case, time)`` if present.
  Only the signals are read: no label of the case (fault, severity, speed, seed, unit).
* ``.csv``  a first column ``time_s`` (s, uniform) and one column per channel (pandas).
* ``.wav``  PCM 16/24/32 bit or float (scipy.io.wavfile); the channels by index ("0", "1", ...),
  their scale from the map file (``full_scale``: the value, in the channel's unit, of digital
  full scale; float files: of 1.0).
* ``.uff`` / ``.unv``  universal file format, dataset 58 (pyuff), one record per channel, named
  by its ID line 1; abscissa increment = sampling interval (ASCII 58 keeps it to 6 digits: a
  rate within 1e-5 of a whole number of Hz is taken as that number).
* ``.tdms`` National Instruments TDMS (npTDMS), channels named ``channel`` or ``group/channel``,
  sampling interval from the ``wf_increment`` property.

The map file (TOML, ``--channels``) says which recorded channel is which box and how to scale it:

    [channels.ab1L]
    name = "AI0"                  # the channel in the file (CSV column, WAV index, UFF ID 1,
                                  # TDMS channel); default: the box's own name
    unit = "mV"                   # m/s^2, g, mV or V
    sensitivity = 10.2            # for mV and V: the sensor's sensitivity ...
    sensitivity_unit = "mV/g"     # ... in mV/g or mV/(m/s^2)
    direction = "+z"              # +z (up, the twin's) or -z (mounted upside down: sign flipped)
    full_scale = 5000.0           # WAV only: the value in `unit` of digital full scale
    [tach]
    name = "tach"                 # optional: the once-per-revolution pulse of the front wheelset

Without a map file the channels are looked up by their names ab1L .. ab2R in m/s^2 (a WAV file
needs a map file: it has neither names nor a scale), and a channel named ``tach`` is the tach.

Checks, each a `RecordingError` whose one-line message names the file and what is wrong: the
four channels are present; the time column is uniform (CSV: spacing within 0.1 % of its
median); no NaN or infinite sample; no clipping (a run of >= CLIP_RUN equal samples at a
channel's extreme value: a saturated amplifier or ADC; a continuous signal never repeats its
extreme; PCM WAV, whose quantised samples may repeat: consecutive samples at digital full
scale); at least MIN_SAMPLES samples and MIN_DURATION_S s. A recording at another sample
rate is resampled to rate_hz with ``scipy.signal.resample_poly`` (polyphase, Kaiser-windowed
anti-alias filter); the rate ratio must be a fraction with numerator and denominator <= 1000.
The tach keeps its own rate (a pulse train is not resampled; only its edge times are used).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from model import toml_input

CHANNELS = ("ab1L", "ab1R", "ab2L", "ab2R")     # = model.monitoring.bench.CHANNELS
G = 9.80665                                     # m/s^2 per g (standard gravity, CGPM 1901)
UNITS = ("m/s^2", "g", "mV", "V")
SENSITIVITY_UNITS = {"mV/(m/s^2)": 1.0, "mV/g": 1.0 / G}   # factor to mV/(m/s^2)
DIRECTIONS = {"+z": 1.0, "z": 1.0, "-z": -1.0}
CHANNEL_KEYS = ("name", "unit", "sensitivity", "sensitivity_unit", "direction", "full_scale")
CLIP_RUN = 3            # equal samples in a row at a channel's extreme value: clipped
MIN_SAMPLES = 256
MIN_DURATION_S = 0.25
TIME_TOLERANCE = 1e-3   # relative spread of the CSV time steps allowed
MAX_RATIO_TERMS = 1000  # resample_poly up / down at most


class RecordingError(ValueError):
    """A recording or map file that cannot be used; the message names the file."""


@dataclass
class Recording:
    """Four axle-box channels (CHANNELS order, m/s^2, float64 array 4 x n) at rate_hz; the tach
    pulse (or None) at tach_rate_hz; source: the file (and case); notes: what was done to it
    (unit conversion, resampling); quantisation_step: per channel, the step (m/s^2) of integer
    (PCM) samples, None for samples stored as floating point."""
    signals: np.ndarray
    rate_hz: float
    source: str
    tach: np.ndarray | None = None
    tach_rate_hz: float | None = None
    original_rate_hz: float | None = None
    notes: list = field(default_factory=list)
    quantisation_step: np.ndarray | None = None

    @property
    def duration_s(self):
        return self.signals.shape[1] / self.rate_hz


@dataclass
class _Raw:
    """What a reader found: named channels (1-D arrays) at one rate, units the file gives."""
    columns: dict
    rate_hz: float
    units: dict = field(default_factory=dict)
    pcm: bool = False          # integer samples normalised to full scale (WAV PCM)


# --------------------------------------------------------------------------------------------
# the map file
def load_map(path):
    """Read and check a channel map file; returns {"channels": {box: {...}}, "tach": name|None}.
    RecordingError naming the file and the key for anything wrong."""
    where = f"--channels {path}"
    try:
        d = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise RecordingError(f"{where}: cannot read ({getattr(err, 'strerror', None) or err})") \
            from None
    except tomllib.TOMLDecodeError as err:
        raise RecordingError(f"{where}: not valid TOML ({err})") from None
    toml_input.check_table(d, ("channels", "tach"), where, RecordingError, "unknown table(s) {}")
    chans = d.get("channels", {})
    if not isinstance(chans, dict) or sorted(chans) != sorted(CHANNELS):
        raise RecordingError(f"{where}: [channels] must have exactly the tables "
                             f"{', '.join(CHANNELS)}; got {', '.join(sorted(chans)) or 'none'}")
    out = {}
    for box in CHANNELS:
        c = chans[box]
        w = f"{where}: channels.{box}"
        toml_input.check_table(c, CHANNEL_KEYS, w, RecordingError)
        unit = c.get("unit", "m/s^2")
        if unit not in UNITS:
            raise RecordingError(f"{w}: unit = {unit!r}; allowed: {', '.join(UNITS)}")
        m = {"name": str(c.get("name", box)), "unit": unit, "sign": None, "scale": None,
             "full_scale": None}
        direction = c.get("direction", "+z")
        if direction not in DIRECTIONS:
            raise RecordingError(f"{w}: direction = {direction!r}; allowed: +z (up), -z (down)")
        m["sign"] = DIRECTIONS[direction]
        if unit in ("mV", "V"):
            s, su = c.get("sensitivity"), c.get("sensitivity_unit")
            if not _positive(s):
                raise RecordingError(f"{w}: unit {unit} needs sensitivity, a number > 0 "
                                     f"(mV/g or mV/(m/s^2)); got {s!r}")
            if su not in SENSITIVITY_UNITS:
                raise RecordingError(f"{w}: sensitivity_unit = {su!r}; allowed: "
                                     f"{', '.join(SENSITIVITY_UNITS)}")
            mv = 1000.0 if unit == "V" else 1.0
            m["scale"] = mv / (float(s) * SENSITIVITY_UNITS[su])     # m/s^2 per unit
        else:
            if "sensitivity" in c:
                raise RecordingError(f"{w}: sensitivity applies to unit mV or V only")
            m["scale"] = G if unit == "g" else 1.0
        if "full_scale" in c:
            if not _positive(c["full_scale"]):
                raise RecordingError(f"{w}: full_scale must be a number > 0 ({unit}); got "
                                     f"{c['full_scale']!r}")
            m["full_scale"] = float(c["full_scale"])
        out[box] = m
    tach = d.get("tach")
    if tach is not None and (not isinstance(tach, dict) or not isinstance(tach.get("name"), str)):
        raise RecordingError(f"{where}: [tach] needs name = \"<channel in the file>\"")
    return {"channels": out, "tach": tach["name"] if tach else None, "file": str(path)}


def _positive(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def default_map():
    """The map used without a map file: channels by their own names, m/s^2, +z."""
    return {"channels": {b: {"name": b, "unit": "m/s^2", "sign": 1.0, "scale": 1.0,
                             "full_scale": None} for b in CHANNELS},
            "tach": None, "file": None}


# --------------------------------------------------------------------------------------------
# the readers: one per format, each returns a _Raw
def read_netcdf(path, case=None):
    """One case of a scenarios.dataset file: acceleration (and tach) only, no labels."""
    try:
        import xarray as xr
    except ImportError:
        raise RecordingError(f"{path}: reading dataset.nc needs xarray and h5netcdf "
                             "(pip install -e \".[dataset]\")") from None
    try:
        ds = xr.open_dataset(path, engine="h5netcdf")
    except Exception as err:  # noqa: BLE001 - any reader failure is a bad file
        raise RecordingError(f"{path}: not a readable netCDF4/HDF5 file ({err})") from None
    with ds:
        if "acceleration" not in ds:
            raise RecordingError(f"{path}: no variable 'acceleration' (not a scenarios.dataset "
                                 "file)")
        acc = ds["acceleration"]
        n_cases = acc.sizes.get("case", 0)
        if case is None:
            if n_cases != 1:
                raise RecordingError(f"{path}: holds {n_cases} cases; choose one with --case "
                                     f"(0 .. {n_cases - 1})")
            case = 0
        if not (isinstance(case, int) and 0 <= case < n_cases):
            raise RecordingError(f"{path}: --case {case}: allowed 0 .. {n_cases - 1}")
        a = acc.isel(case=case)
        names = [str(c) for c in a["channel"].values]
        data = np.asarray(a.transpose("channel", "time").values, dtype=float)
        t = np.asarray(ds["time"].values, dtype=float)
        rate = float(ds.attrs.get("sample_rate_hz", 0) or 0) or _rate_from_time(t, path)
        cols = dict(zip(names, data))
        if "tach" in ds:
            cols["tach"] = np.asarray(ds["tach"].isel(case=case).values, dtype=float)
        units = {n: str(acc.attrs.get("units", "m/s^2")) for n in names}
    return _Raw(cols, rate, units)


def read_csv(path, case=None):
    """CSV: a first column time_s (s), one column per channel (pandas)."""
    import pandas as pd
    try:
        df = pd.read_csv(path)
    except Exception as err:  # noqa: BLE001
        raise RecordingError(f"{path}: not a readable CSV file ({' '.join(str(err).split())})") \
            from None
    if df.shape[1] < 2 or str(df.columns[0]).strip() != "time_s":
        raise RecordingError(f"{path}: the first column must be time_s (s); got "
                             f"{str(df.columns[0])!r}")
    cols = {}
    for c in df.columns:
        v = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
        cols[str(c).strip()] = v
    t = cols.pop("time_s")
    if not np.all(np.isfinite(t)):
        raise RecordingError(f"{path}: time_s has empty or non-numeric entries (row "
                             f"{int(np.flatnonzero(~np.isfinite(t))[0]) + 2})")
    return _Raw(cols, _rate_from_time(t, path))


def _rate_from_time(t, path):
    if t.size < 2:
        raise RecordingError(f"{path}: fewer than 2 time samples")
    dt = np.diff(t)
    med = float(np.median(dt))
    if not med > 0:
        raise RecordingError(f"{path}: time_s does not increase")
    bad = np.flatnonzero(np.abs(dt - med) > TIME_TOLERANCE * med)
    if bad.size:
        i = int(bad[0])
        raise RecordingError(f"{path}: time_s is not uniform: step {dt[i]:.6g} s at t = "
                             f"{t[i]:.6g} s against the median {med:.6g} s (allowed spread "
                             f"{TIME_TOLERANCE:.1%}); a gap or a jitter in the record")
    return (t.size - 1) / (t[-1] - t[0])


def read_wav(path, case=None):
    """WAV (scipy.io.wavfile): channels named "0", "1", ... as samples normalised to digital
    full scale (PCM: / 2^(bits-1); float: as stored); the map file's full_scale scales them."""
    from scipy.io import wavfile
    try:
        rate, data = wavfile.read(path)
    except Exception as err:  # noqa: BLE001
        raise RecordingError(f"{path}: not a readable WAV file ({err})") from None
    data = np.atleast_2d(data.T) if data.ndim > 1 else data[None, :]
    if np.issubdtype(data.dtype, np.integer):
        if data.dtype == np.uint8:
            x = (data.astype(float) - 128.0) / 128.0
        else:
            x = data.astype(float) / float(2 ** (8 * data.dtype.itemsize - 1))
    else:
        x = data.astype(float)
    return _Raw({str(i): x[i] for i in range(x.shape[0])}, float(rate),
                {"__wav__": str(data.dtype)}, pcm=bool(np.issubdtype(data.dtype, np.integer)))


def read_uff(path, case=None):
    """UFF dataset 58 (pyuff): one record per channel, named by its ID line 1 (id1)."""
    import pyuff
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as err:  # noqa: BLE001
        raise RecordingError(f"{path}: not a readable universal file ({err})") from None
    sets = [sets] if isinstance(sets, dict) else list(sets)
    cols, units, rates = {}, {}, set()
    for s in sets:
        if s.get("type") != 58:
            continue
        name = str(s.get("id1", "")).strip()
        x = np.asarray(s["data"])
        if np.iscomplexobj(x):
            raise RecordingError(f"{path}: record {name!r} holds complex data, not a time "
                                 "signal")
        cols[name] = x.astype(float)
        units[name] = str(s.get("ordinate_axis_units_lab", "")).strip()
        dx = float(s.get("abscissa_inc", 0) or 0)
        if not dx > 0:
            raise RecordingError(f"{path}: record {name!r} has no sampling interval "
                                 "(abscissa_inc)")
        rate = 1.0 / dx
        # ASCII 58 stores the increment to 6 digits (1.95312e-04 for 5120 Hz): a rate within
        # that precision of a whole number of Hz is that number
        rates.add(float(round(rate)) if abs(rate - round(rate)) <= 1e-5 * rate
                  else round(rate, 6))
    if not cols:
        raise RecordingError(f"{path}: no dataset 58 (time function) records")
    if len(rates) > 1:
        raise RecordingError(f"{path}: records at different sample rates {sorted(rates)} Hz")
    return _Raw(cols, rates.pop(), units)


def read_tdms(path, case=None):
    """TDMS (npTDMS): every channel as "channel" and "group/channel"; sample interval from
    wf_increment."""
    from nptdms import TdmsFile
    try:
        f = TdmsFile.read(str(path))
    except Exception as err:  # noqa: BLE001
        raise RecordingError(f"{path}: not a readable TDMS file ({err})") from None
    cols, units, rates = {}, {}, set()
    for g in f.groups():
        for c in g.channels():
            x = np.asarray(c[:], dtype=float)
            for name in (c.name, f"{g.name}/{c.name}"):
                cols[name] = x
                units[name] = str(c.properties.get("unit_string", "")).strip()
            inc = c.properties.get("wf_increment")
            if inc is None or not float(inc) > 0:
                raise RecordingError(f"{path}: channel {g.name}/{c.name} has no sampling "
                                     "interval (property wf_increment)")
            rates.add(round(1.0 / float(inc), 6))
    if not cols:
        raise RecordingError(f"{path}: no channels")
    if len(rates) > 1:
        raise RecordingError(f"{path}: channels at different sample rates {sorted(rates)} Hz")
    return _Raw(cols, rates.pop(), units)


READERS = {".nc": read_netcdf, ".csv": read_csv, ".wav": read_wav, ".uff": read_uff,
           ".unv": read_uff, ".tdms": read_tdms}
UNIT_ALIASES = {"m/s^2": "m/s^2", "m/s2": "m/s^2", "m/s**2": "m/s^2", "m s-2": "m/s^2",
                "g": "g", "mv": "mV", "v": "V"}


# --------------------------------------------------------------------------------------------
def read_recording(path, case=None, channel_map=None, rate_hz=None):
    """The Recording in file `path` (format by its ending, see READERS), mapped by channel_map
    (a path or a `load_map` dict; None: `default_map`), checked, and resampled to rate_hz (None:
    kept). RecordingError naming the file for anything wrong."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise RecordingError(f"{path}: unknown recording format {path.suffix!r}; allowed: "
                             f"{', '.join(sorted(READERS))}")
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    if case is not None and reader is not read_netcdf:
        raise RecordingError(f"{path}: --case applies to a dataset.nc file only")
    m = default_map() if channel_map is None else (
        channel_map if isinstance(channel_map, dict) else load_map(channel_map))
    raw = reader(path, case)
    src = f"{path}" + (f" case {case}" if case is not None else "")
    if raw.units.get("__wav__") and m["file"] is None:
        raise RecordingError(f"{path}: a WAV file has neither channel names nor a scale; give "
                             "a map file (--channels) with each box's name (channel index), "
                             "unit and full_scale")
    notes = []
    sig = []
    for box in CHANNELS:
        c = m["channels"][box]
        x = raw.columns.get(c["name"])
        if x is None:
            raise RecordingError(f"{src}: no channel {c['name']!r} for box {box}; the file has "
                                 f"{', '.join(sorted(k for k in raw.columns if k != 'tach'))}")
        file_unit = UNIT_ALIASES.get(raw.units.get(c["name"], "").lower())
        if m["file"] is None and file_unit not in (None, "m/s^2"):
            raise RecordingError(f"{src}: channel {c['name']} is in {raw.units[c['name']]!r}; "
                                 "give a map file (--channels) with its unit and sensitivity")
        if m["file"] is not None and file_unit not in (None, c["unit"]):
            raise RecordingError(f"{src}: channel {c['name']} is in {raw.units[c['name']]!r} "
                                 f"by the file, {c['unit']!r} by the map file {m['file']}")
        _check_samples(x, src, c["name"], raw.rate_hz, raw.pcm)
        scale = c["scale"] * c["sign"]
        if raw.units.get("__wav__"):
            if c["full_scale"] is None:
                raise RecordingError(f"{m['file']}: channels.{box}: a WAV channel needs "
                                     f"full_scale (the value in {c['unit']} of digital full "
                                     "scale)")
            scale *= c["full_scale"]
        if scale != 1.0:
            notes.append(f"{box} <- {c['name']} x {scale:.6g} ({c['unit']} to m/s^2"
                         f"{', sign flipped' if c['sign'] < 0 else ''})")
        sig.append(x * scale)
    n = min(x.size for x in sig)
    if any(x.size != n for x in sig):
        raise RecordingError(f"{src}: the channels have different lengths "
                             f"{[x.size for x in sig]}")
    sig = np.vstack(sig)
    if n < MIN_SAMPLES or n / raw.rate_hz < MIN_DURATION_S:
        raise RecordingError(f"{src}: {n} samples ({n / raw.rate_hz:.3g} s at "
                             f"{raw.rate_hz:g} Hz); need at least {MIN_SAMPLES} samples and "
                             f"{MIN_DURATION_S:g} s")
    tach_name = m["tach"] or ("tach" if "tach" in raw.columns else None)
    tach = None
    if tach_name is not None:
        tach = raw.columns.get(tach_name)
        if tach is None:
            raise RecordingError(f"{src}: no tach channel {tach_name!r} (map file "
                                 f"{m['file']})")
        if not np.all(np.isfinite(tach)):
            raise RecordingError(f"{src}: the tach channel {tach_name!r} has NaN samples")
    step = None
    if raw.pcm:   # the digital step, in m/s^2: full scale / 2^(bits - 1) times each channel's scale
        bits = 8 * np.dtype(raw.units["__wav__"]).itemsize
        step = np.array([abs(m["channels"][b]["scale"] * (m["channels"][b]["full_scale"] or 1.0))
                         for b in CHANNELS]) / 2.0 ** (bits - 1)
    rec = Recording(sig, float(raw.rate_hz), src, tach, float(raw.rate_hz) if tach is not None
                    else None, float(raw.rate_hz), notes, step)
    if rate_hz is not None and abs(rate_hz - raw.rate_hz) > 1e-9 * rate_hz:
        rec = resample(rec, rate_hz)
    return rec


def _check_samples(x, src, name, rate, pcm=False):
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise RecordingError(f"{src}: channel {name} has {bad.size} NaN or infinite sample(s), "
                             f"the first at t = {bad[0] / rate:.6g} s")
    if pcm:     # quantised samples repeat legitimately; clipped = at digital full scale
        at = np.flatnonzero(np.abs(x) >= 1.0 - 2.0 ** -15)
        if at.size >= 2 and np.any(np.diff(at) == 1):
            i = int(at[np.flatnonzero(np.diff(at) == 1)[0]])
            raise RecordingError(f"{src}: channel {name} is clipped: consecutive samples at "
                                 f"digital full scale from t = {i / rate:.6g} s (saturated "
                                 "ADC or amplifier)")
        return
    run = clipped_run(x)
    if run is not None:
        raise RecordingError(f"{src}: channel {name} is clipped: {run[1]} equal samples at its "
                             f"extreme value {run[2]:.6g} from t = {run[0] / rate:.6g} s "
                             "(saturated sensor or amplifier)")


def clipped_run(x, run=CLIP_RUN):
    """(start index, length, value) of the first run of >= run equal samples at the signal's
    maximum or minimum, or None."""
    x = np.asarray(x)
    if x.size < run:
        return None
    for v in (x.max(), x.min()):
        at = np.r_[False, x == v, False].astype(np.int8)
        d = np.diff(at)
        starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
        long = np.flatnonzero(ends - starts >= run)
        if long.size and x.max() != x.min():
            i = long[0]
            return int(starts[i]), int(ends[i] - starts[i]), float(v)
    if x.max() == x.min():
        return 0, int(x.size), float(x[0])
    return None


def resample(rec: Recording, rate_hz):
    """rec resampled to rate_hz (scipy.signal.resample_poly); RecordingError if the ratio is not
    a fraction of terms <= MAX_RATIO_TERMS."""
    from scipy.signal import resample_poly
    fr = Fraction(rate_hz / rec.rate_hz).limit_denominator(MAX_RATIO_TERMS)
    if fr.numerator > MAX_RATIO_TERMS or abs(fr.numerator / fr.denominator * rec.rate_hz
                                             - rate_hz) > 1e-6 * rate_hz:
        raise RecordingError(f"{rec.source}: sample rate {rec.rate_hz:g} Hz cannot be resampled "
                             f"to {rate_hz:g} Hz by a ratio of integers <= {MAX_RATIO_TERMS}")
    y = resample_poly(rec.signals, fr.numerator, fr.denominator, axis=1)
    notes = rec.notes + [f"resampled {rec.rate_hz:g} -> {rate_hz:g} Hz (resample_poly "
                         f"{fr.numerator}/{fr.denominator})"]
    return Recording(y, float(rate_hz), rec.source, rec.tach, rec.tach_rate_hz,
                     rec.original_rate_hz, notes, rec.quantisation_step)


def quantisation_ratio(rec: Recording, bands):
    """Per channel (CHANNELS order), the largest ratio, in dB, of the quantisation noise's
    power to the recording's power over the bands [(lo, hi) Hz, ...], and that band; None for
    floating-point samples. The noise of a step q is white, q^2 / 12 in all over 0 ... f_s / 2
    (the rate the samples were stored at); the recording's band power from its Welch spectrum."""
    if rec.quantisation_step is None:
        return None
    from scipy.signal import welch
    fs0 = rec.original_rate_hz or rec.rate_hz
    f, P = welch(rec.signals, fs=rec.rate_hz, nperseg=min(rec.signals.shape[1], 4096), axis=1)
    df = f[1] - f[0]
    out = []
    for q, p in zip(rec.quantisation_step, P):
        worst = (-math.inf, None)
        for lo, hi in bands:
            sel = (f >= lo) & (f < hi)
            if not sel.any() or hi > fs0 / 2:
                continue
            noise = q * q / 12.0 * (hi - lo) / (fs0 / 2.0)
            r = 10.0 * math.log10(noise / max(float(p[sel].sum() * df), 1e-300))
            if r > worst[0]:
                worst = (r, (lo, hi))
        out.append(worst)
    return out
