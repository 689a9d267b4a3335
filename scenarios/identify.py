"""Which fault, where and how large, from an axle-box recording: the twin's library of signatures
and the health estimate.

    python -m scenarios.identify --build-library --design FILE --out LIB [--workers N]
                                 [--scheduler ADDRESS] [--force] [--quiet]
    python -m scenarios.identify --score DATASET --library LIB [--out DIR]
    python -m scenarios.identify --recording FILE [--case N] [--channels MAP.toml]
                                 [--speed KMH] --load T [--params FILE] [--prior FILE]
                                 --library LIB [--out DIR] [--quiet]

--build-library: the design (scenarios.dataset's design file: faults x severities x locations x
speeds x loads x seeds) is run on the dataset store (resumable: the same command continues an
interrupted build; --workers local processes or a dask cluster with --scheduler), then every
finished case's features (model/monitoring/health.py) go into LIB/features.csv, one row per case with
its labels (case, key, fault, location, severity, severity_unit, speed_kmh, load_t, seed, and
unit where the dataset has bogie units) and signal_sha256 (of its float32 samples), and
LIB/library.json (feature settings, sample rate, the parameter file's sha256); LIB/params.toml
is the parameter file the library was built with. A library is a dataset plus its feature table.

--recording: the file (model/monitoring/recordings.py: dataset.nc with --case, CSV, WAV, UFF 58,
TDMS; --channels: the map file for names, units, sensitivities), read at the library's sample
rate (resampled if needed), checked. The speed: --speed, or else from the recording's tach or its
wheel and roller orders (model/monitoring/operating_point.py); operating_point in health.json says
which. --load: the rig load (t), not in the signal. The features of the four channels (after
the library's skipped start, on windows of the library's record length) against the library at
its nearest operating point (warned 5-10 % away in speed or load, refused beyond 10 %) give the
posterior over none and every fault@location of the library, with the fault's severity
(model/monitoring/health.py).

Outputs in --out (default results/identify):
  health.json  fault (a model.monitoring.faults name or "none"), location, severity (the fault's unit),
               severity_unit, severity_interval ([lo, hi], 90 %), probabilities
               ("fault@location" -> p, with "none", summing to 1), parameters (for the
               suspension faults k_pz and c_eq at the corner by model update from the
               library's runs, model/monitoring/updating.py, with their 90 % intervals, the
               prior's and the severity map's; the fault's other corner values, and those
               of loose_box and clearance, from the severity map: the nominal set's values
               at the estimated severity), operating_point, warnings, recording, library,
               features (measured, predicted and healthy, with the fleet's scatter)
  health.md    the same for a reader
  fig_severity.png  posterior over severity of the most probable faults
  fig_features.png  measured against predicted features (dB), the healthy fleet's band
Exit code 0, 1 (library build: cases pending), 2 for bad input (one line naming the option or
file, nothing written), 130 / 143 after SIGINT / SIGTERM.

--score DATASET: the blind test. Every ok case of a scenarios.dataset folder is identified from
its signals alone (speed from the orders or tach) and scored with the folder's labels: healthy
called none, fault type and location right, the 90 % interval holding the true severity, per
fault, severity and speed with Clopper-Pearson 95 % intervals, and for the suspension faults
called right the updated k_pz and c_eq against the unit's true values (drawn from the dataset's
bench and parameter file) beside the severity map's; blind.json and blind.md. Refused
(exit 2) if any case's bogie unit (without units: its seed) is one the library was built from.

Guards: a recording whose samples are one of the library's runs (the same sha256) is refused (a
library must not contain the recordings it scores); no label of the recording's file is read.
"""
from __future__ import annotations

import hashlib
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from scenarios.common import cli
from scenarios.common import safe_write
from scenarios.common.cli import UsageError

MIN_REVOLUTIONS = 3.0      # wheel turns a recording must hold (the shaft-rate sidebands, orders)
SPEED_WARN = 0.05          # relative distance to the library's operating point that is warned
POINT_REFUSE = 0.10        # relative distance in speed or load beyond which no estimate is given
# integer samples whose quantisation noise comes within this of a channel's power in a feature
# band (dB) are warned: in 16-bit WAV files at a 5 V full scale (0.14 m/s^2 steps at 10.2 mV/g)
# of blind twin recordings it is -13 to +2 dB in the 10-20 Hz band, and turned a healthy
# recording into a weak spring (IDENTIFY.md)
QUANTISATION_WARN_DB = -15.0
CORNER_FAULTS = ("weak_spring", "lenoir_lost", "lenoir_seized", "loose_box", "clearance")


def say(msg):
    print(msg, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------------------------
# the library
def build_library(design, out, workers=None, scheduler=None, progress=True, force=False):
    """Run the design on the dataset store (scenarios.dataset.run_dataset) and write the feature
    table; returns (rows, number of feature rows) or (rows, None) while cases are pending."""
    from scenarios.dataset import load_design, run_dataset
    d = load_design(design)
    rows = run_dataset(design, out, workers, scheduler, progress=progress, force=force)
    if any(r["status"] == "pending" for r in rows):
        return rows, None
    n = write_library_table(Path(out), d["params"], progress)
    return rows, n


def write_library_table(out, params_file, progress=False):
    """OUT/features.csv, OUT/library.json and OUT/params.toml from OUT/dataset.nc and
    OUT/index.csv; returns the number of feature rows."""
    import pandas as pd
    import xarray as xr
    from model.monitoring.faults import expected_frequencies
    from model.parameters import load_parameters
    from model.monitoring import health
    from scenarios.common.store import atomic_write
    out = Path(out)
    idx = pd.read_csv(out / "index.csv")
    params = load_parameters(params_file)
    rows = []
    with xr.open_dataset(out / "dataset.nc", engine="h5netcdf") as ds:
        rate = float(ds.attrs["sample_rate_hz"])
        attrs = dict(ds.attrs)
        acc = ds["acceleration"]
        n = acc.sizes["time"]
        skip = int(round(health.SKIP_S * rate)) if n > 4 * health.SKIP_S * rate else 0
        for i, r in idx.iterrows():
            if r["status"] != "ok":
                continue
            sig = np.asarray(acc.isel(case=int(r["case"])).values, dtype=np.float32)
            fr = expected_frequencies(params, float(r["speed_kmh"]))
            x = health.features(sig[:, skip:].astype(float), rate, fr)
            lab = {c: r[c] for c in health.LABELS if c in idx.columns}
            lab["signal_sha256"] = hashlib.sha256(sig.tobytes()).hexdigest()
            rows.append({**lab, **dict(zip(health.feature_names(), x))})
            if progress and (len(rows) % 20 == 0):
                say(f"identify: features of {len(rows)} cases")
    table = pd.DataFrame(rows)
    atomic_write(out / "features.csv", table.to_csv(index=False))
    atomic_write(out / "params.toml", Path(params_file).read_bytes())
    if "bench_toml" in attrs:       # the units' [variability], for the model update
        atomic_write(out / "bench.toml", attrs["bench_toml"])
    meta = {"created_by": "python -m scenarios.identify --build-library",
            "sample_rate_hz": rate, "features": health.feature_names(),
            "skip_s": skip / rate, "record_s": (n - skip) / rate,
            "bands_hz": [list(b) for b in health.BANDS],
            "envelope_bands_hz": [list(b) for b in health.ENVELOPE_BANDS],
            "envelope_combs": {k: list(v[0]) for k, v in health.ENVELOPE_COMBS.items()},
            "kurtosis_bands_hz": [list(b) for b in health.KURTOSIS_BANDS], "line_tol": health.LINE_TOL,
            "order_count": health.ORDER_COUNT,
            "params_sha256": hashlib.sha256(Path(params_file).read_bytes()).hexdigest(),
            "cases": len(rows), "operating_points": sorted(
                {(float(r["speed_kmh"]), float(r["load_t"])) for r in rows})}
    atomic_write(out / "library.json", json.dumps(meta, indent=1))
    library_calibration(out, load_library(out)[0])
    return len(rows)


def load_library(folder):
    """(Library, meta) of a folder written by --build-library (meta: library.json plus the
    sha256 of the features.csv read, `features_sha256`); UsageError naming --library."""
    import io
    import pandas as pd
    from model.monitoring import health
    folder = Path(folder)
    try:
        meta = json.loads((folder / "library.json").read_text())
        table = (folder / "features.csv").read_bytes()
        df = pd.read_csv(io.BytesIO(table))
        meta["features_sha256"] = hashlib.sha256(table).hexdigest()
    except (OSError, ValueError) as err:
        raise UsageError(f"--library {folder}: not a library folder (library.json, features.csv "
                         f"from --build-library): {getattr(err, 'strerror', None) or err}") \
            from None
    if meta.get("features") != health.feature_names():
        raise UsageError(f"--library {folder}: built with other features than this code's; "
                         "rebuild it (--build-library, the stored cases are reused)")
    missing = [c for c in ("fault", "location", "severity", "speed_kmh", "load_t") if c not in df]
    if missing:
        raise UsageError(f"--library {folder}: features.csv lacks {', '.join(missing)}")
    return health.Library.from_table(df, meta), meta


def library_calibration(folder, lib):
    """The prior weight of "none" per operating point (health.calibrate: healthy runs of units
    left out called faulty at health.FALSE_ALARM) and, under "severity", the severity
    posterior's temperature per fault (health.calibrate_severity), cached in
    LIB/calibration.json (computed on first use when missing or made with other settings or
    features; a read-only library is calibrated in memory). lib: as `load_library` returns it."""
    from model.monitoring import health
    from scenarios.common.store import atomic_write
    path = Path(folder) / "calibration.json"
    settings = {"likelihood": health.LIKELIHOOD, "false_alarm": health.FALSE_ALARM,
                "severity_coverage": health.SEVERITY_COVERAGE,
                "features_sha256": lib.meta["features_sha256"]}
    try:
        cal = json.loads(path.read_text())
        if cal.get("settings") == settings:
            return cal["points"]
    except (OSError, ValueError):
        pass
    limits = health.severity_limits()
    points = health.calibrate(lib, health.FALSE_ALARM, limits)
    points["severity"] = health.calibrate_severity(lib, limits)
    try:
        atomic_write(path, json.dumps({"settings": settings, "points": points}, indent=1))
    except OSError:
        pass
    return points


# --------------------------------------------------------------------------------------------
# one recording
def load_prior(path):
    """{hypothesis: weight >= 0} from a TOML file of "fault@location" (or "none") = weight;
    UsageError naming --prior for a bad entry."""
    import tomllib
    try:
        d = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise UsageError(f"--prior {path}: cannot read as TOML ({err})") from None
    for k, v in d.items():
        if (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                or v < 0 or (k != "none" and "@" not in k)):
            raise UsageError(f"--prior {path}: {k} = {v!r}: expected \"none\" or "
                             "\"fault@location\" = a weight >= 0")
    if not any(v > 0 for v in d.values()) and d:
        raise UsageError(f"--prior {path}: every weight is 0")
    return {k: float(v) for k, v in d.items()}


def corner_parameters(fault, location, severity, interval, params):
    """The severity map: the corner parameters (model.monitoring.faults.expand) at the estimated
    severity and at the ends of its interval, {key: {"value", "interval_90", "unit", "nominal",
    "how"}}; {} for other faults. The nominal set's values the severities imply (the unit's own
    scatter ignored); for the suspension faults `identify` replaces k_pz and c_eq by the model
    update (`updated_parameters`) and keeps these under "from_severity"."""
    if fault not in CORNER_FAULTS:
        return {}
    from model.monitoring.faults import expand, make_fault

    def at(s):
        return expand([make_fault(fault, max(s, 1e-9), location)], params)["corner_params"]\
            .get(location, {})
    mid, lo, hi = at(severity), at(interval[0]), at(interval[1])
    out = {}
    for k, v in mid.items():
        nominal = getattr(params, k, None)
        a, b = sorted((float(lo[k]), float(hi[k])))
        unit = ("N/m" if k.startswith("k_") else "N s/m" if k.startswith("c_")
                else "m" if k == "radial_clearance" else "-")
        out[k] = {"value": float(v), "interval_90": [a, b], "unit": unit,
                  "nominal": float(nominal) if isinstance(nominal, (int, float)) else None,
                  "how": "severity map: the severity posterior through the fault's parameter "
                         "map (model.monitoring.faults), the nominal set's values"}
    return out


def severity_map(m, params):
    """{k_pz, c_eq: (value, [lo, hi])} the severity map gives at the corner: the fault's values
    (m, as `corner_parameters` returns them), the nominal set's where the fault sets none."""
    out = {}
    for k in ("k_pz", "c_eq"):
        nom = float(getattr(params, k))
        out[k] = (m[k]["value"], m[k]["interval_90"]) if k in m else (nom, [nom, nom])
    return out


_UPDATING = {}


def library_bench_text(folder):
    """The bench file the library's runs were made with (its [variability] draws the units):
    LIB/bench.toml, else the dataset.nc attribute bench_toml; None if neither is there."""
    folder = Path(folder)
    if (folder / "bench.toml").is_file():
        return (folder / "bench.toml").read_text()
    try:
        import xarray as xr
        with xr.open_dataset(folder / "dataset.nc", engine="h5netcdf") as ds:
            return ds.attrs.get("bench_toml")
    except (OSError, ValueError, ImportError):
        return None


def library_updating(folder, lib):
    """{"values": {corner: runs x 2 true (k_pz, c_eq)}, "params", "calibration"} of a library for
    the model update (model.monitoring.updating): the corner values of its runs from the unit
    draws and the faults, and the temperatures per corner and fault calibrated by leaving one
    unit out (cached in LIB/updating.json, recomputed when the features or the settings
    change; kept in memory for the process). UpdateError (a ValueError) when the library cannot
    support an update (no params.toml, no bench for a library of units, ...)."""
    from model.monitoring import updating
    from model.parameters import load_parameters
    from scenarios.common.store import atomic_write
    folder = Path(folder)
    pfile = folder / "params.toml"
    if not pfile.is_file():
        raise updating.UpdateError(f"the library {folder} has no params.toml")
    bench = library_bench_text(folder)
    if bench is None and "unit" in lib.labels:
        raise updating.UpdateError(f"the library {folder} has bogie units but neither "
                                   "bench.toml nor a dataset.nc with the bench_toml attribute: "
                                   "the units' draws cannot be reproduced")
    psha = hashlib.sha256(pfile.read_bytes()).hexdigest()
    settings = {"features_sha256": lib.meta.get("features_sha256"), "params_sha256": psha,
                "bench_sha256": hashlib.sha256((bench or "").encode()).hexdigest(),
                "order": updating.ORDER, "c_floor": updating.C_FLOOR,
                "prior_z": updating.PRIOR_Z, "prior": updating.PRIOR,
                "prior_widen": updating.PRIOR_WIDEN, "coverage": updating.COVERAGE,
                "tempers": list(updating.TEMPERS)}
    key = (str(folder.resolve()), json.dumps(settings, sort_keys=True))
    if key in _UPDATING:
        return _UPDATING[key]
    params = load_parameters(pfile)
    values = updating.run_corner_values(lib.labels, params, bench, psha)
    path = folder / "updating.json"
    cal = None
    try:
        got = json.loads(path.read_text())
        if got.get("settings") == settings:
            cal = got["calibration"]
    except (OSError, ValueError):
        pass
    if cal is None:
        cal = updating.calibrate(lib.X, lib.labels, values, params)
        try:
            atomic_write(path, json.dumps({"settings": settings, "calibration": cal}, indent=1))
        except OSError:
            pass
    _UPDATING[key] = {"values": values, "params": params, "calibration": cal}
    return _UPDATING[key]


def updated_parameters(fault, location, severity, interval, x, lib, library, point, params,
                       warnings):
    """The corner parameters of health.json: for the suspension faults (weak_spring,
    lenoir_lost, lenoir_seized) k_pz and c_eq by the model update at the called corner
    (model.monitoring.updating.estimate, with the severity map's values under
    "from_severity"), the fault's other corner values from the severity map
    (`corner_parameters`); for the other corner faults the severity map alone. A library that
    cannot support the update gives the severity map and a warning."""
    from model.monitoring import updating
    out = corner_parameters(fault, location, severity, interval, params)
    if fault not in updating.SUSPENSION:
        return out
    smap = severity_map(out, params)
    try:
        u = library_updating(library, lib)
        given = fault if updating.PRIOR == "fault" else None
        surs = u.setdefault("surrogates", {})   # one fit per corner, point and prior's fault
        if (location, point, given) not in surs:
            theta = updating.to_theta(*u["values"][location].T, u["params"])
            surs[(location, point, given)] = updating.fit_surrogate(
                lib.X, lib.labels, theta, location, point, prior_fault=given)
        sur = surs[(location, point, given)]
        T = updating.temper_for(u["calibration"], location, fault)
        est = updating.estimate(sur, x, u["params"], T)
    except (updating.UpdateError, np.linalg.LinAlgError, KeyError) as err:
        warnings.append(f"k_pz and c_eq at {location}: no model update ({err}); the values are "
                        "the severity map's (the nominal set's values at the severity)")
        return out
    for k in updating.PARAMETERS:
        v, iv = smap[k]
        out[k] = {**est[k], "from_severity": {"value": v, "interval_90": iv}}
    return out


def identify(recording, library, load_t, speed=None, case=None, channels=None, params=None,
             prior=None):
    """The health estimate (dict, the health.json content plus arrays for the figures)."""
    from model.monitoring.faults import FAULTS, expected_frequencies
    from model.parameters import load_parameters
    from model.monitoring import health
    from model.monitoring.operating_point import estimate_speed
    from model.monitoring.recordings import (CHANNELS as CHANNEL_NAMES, RecordingError,
                                             quantisation_ratio, read_recording)
    lib, meta = load_library(library)
    pfile = params or Path(library) / "params.toml"
    if not Path(pfile).is_file():
        raise UsageError(f"--params: needed (the library {library} has no params.toml)")
    p = load_parameters(pfile)
    warnings = []
    if params and meta.get("params_sha256") not in (
            None, hashlib.sha256(Path(pfile).read_bytes()).hexdigest()):
        warnings.append(f"--params {pfile} is not the parameter file the library was built "
                        "with (its params.toml): the characteristic frequencies and radii come "
                        "from it, the signatures from the library's")
    try:
        rec = read_recording(recording, case, channels, meta["sample_rate_hz"])
    except RecordingError as err:
        msg = str(err)
        raise UsageError(msg if msg.startswith("--") else f"--recording {msg}") from None
    top = max(health.BANDS[-1][1], health.ENVELOPE_BANDS[-1][1])
    if rec.original_rate_hz is not None and rec.original_rate_hz / 2 < top:
        warnings.append(f"the recording was sampled at {rec.original_rate_hz:g} Hz: its content "
                        f"ends at {rec.original_rate_hz / 2:g} Hz, below the library's feature "
                        f"bands (up to {top:g} Hz), so its band and envelope features read low")
    for box, (r, band) in zip(CHANNEL_NAMES, quantisation_ratio(rec, health.BANDS) or []):
        if r > QUANTISATION_WARN_DB:
            warnings.append(f"{box}: the integer samples' quantisation noise is {r:+.0f} dB "
                            f"against the signal in its {band[0]:g}-{band[1]:g} Hz band (the "
                            "step of the file's full scale): its band levels there read high; "
                            "record with more bits or a full scale nearer the signal")
    sig32 = np.asarray(rec.signals, dtype=np.float32)
    sha = hashlib.sha256(sig32.tobytes()).hexdigest()
    if "signal_sha256" in lib.labels and sha in set(lib.labels["signal_sha256"].astype(str)):
        raise UsageError(f"--recording {rec.source}: its samples are one of the library's own "
                         "runs; a library must not contain the recordings it scores")
    if speed is None:
        # the orders on the part of the recording the features read (after the library's
        # skipped start: a twin record's start from the smooth equilibrium is a transient
        # whose lines are no orders; the bounds of estimate_speed were chosen on that part)
        skip = int(round(float(meta.get("skip_s", 0.0)) * rec.rate_hz))
        tail = (replace(rec, signals=rec.signals[:, skip:])
                if rec.tach is None and rec.signals.shape[1] > 2 * skip else rec)
        try:
            op = estimate_speed(tail, p.r0, p.roller_radius)
        except ValueError as err:
            raise UsageError(f"--speed: not given, and {err}; give --speed") from None
    else:
        op = {"speed_kmh": float(speed), "method": "given (--speed)"}
    v = op["speed_kmh"]
    revs = rec.duration_s * v / 3.6 / (2 * math.pi * p.r0)
    if revs < MIN_REVOLUTIONS:
        raise UsageError(f"--recording {rec.source}: {rec.duration_s:.3g} s holds {revs:.2g} "
                         f"wheel revolutions at {v:.3g} km/h; at least {MIN_REVOLUTIONS:g} "
                         "are needed")
    v0, m0 = health.nearest_point(lib, v, load_t)
    if abs(v0 - v) > POINT_REFUSE * v or abs(m0 - load_t) > POINT_REFUSE * max(load_t, 1.0):
        raise UsageError(f"--library {library}: no operating point within "
                         f"{POINT_REFUSE:.0%} of {v:.1f} km/h, {load_t:g} t (nearest: {v0:g} km/h, "
                         f"{m0:g} t; the library has "
                         f"{', '.join(f'{a:g} km/h {b:g} t' for a, b in lib.operating_points())});"
                         " the features scale with speed and load: build a library there")
    x, n_win = window_features(rec, meta, expected_frequencies(p, v), warnings)
    points = library_calibration(library, lib)
    cal = points.get(f"{v0:g}@{m0:g}", {})
    prior = dict(prior or {})
    calibrated = health.HEALTHY not in prior and "none_log_weight" in cal
    if calibrated:
        prior[health.HEALTHY] = math.exp(cal["none_log_weight"])
    try:
        post = health.posterior(x, lib, v, load_t, prior, health.severity_limits(),
                                {f: c["severity_temper"] for f, c in
                                 points.get("severity", {}).items()})
    except ValueError as err:
        raise UsageError(f"--library {library}: {err}") from None
    v0, m0 = post["operating_point"]["library_speed_kmh"], post["operating_point"]["library_load_t"]
    if abs(v0 - v) > SPEED_WARN * v:
        warnings.append(f"the recording's speed {v:.1f} km/h is {abs(v0 - v) / v:.0%} from the "
                        f"library's nearest operating point {v0:g} km/h: the band levels scale "
                        "with speed, so the estimate is less reliable; build a library at this "
                        "speed")
    if abs(m0 - load_t) > SPEED_WARN * max(load_t, 1):
        rel = abs(m0 - load_t) / max(load_t, 1)
        warnings.append(f"the load {load_t:g} t is {rel:.0%} from the library's nearest "
                        f"{m0:g} t: the estimate is less reliable")
    if post["scatter_over"] == "seeds":
        warnings.append(f"the healthy scatter comes from {post['healthy_runs']} runs of one bogie "
                        "(seeds), not from a fleet of bogie units: it is narrower than a real "
                        "fleet's, and healthy recordings of other bogies may be called faulty")
    unknown = sorted(set(prior or {}) - set(post["probabilities"]))
    if unknown:
        warnings.append(f"prior weights for hypotheses the library does not hold: "
                        f"{', '.join(unknown)} (ignored)")
    fault = post["fault"]
    unit = FAULTS[fault].unit if fault in FAULTS else "-"
    res = {"fault": fault, "location": post["location"], "severity": post["severity"],
           "severity_unit": unit, "severity_interval": post["severity_interval"],
           "probabilities": dict(sorted(post["probabilities"].items(), key=lambda kv: -kv[1])),
           "parameters": updated_parameters(fault, post["location"], post["severity"],
                                            post["severity_interval"], x, lib, library,
                                            (v0, m0), p, warnings),
           "operating_point": {**op, "load_t": float(load_t), "library_speed_kmh": v0,
                               "library_load_t": m0, "wheel_revolutions": revs},
           "warnings": warnings,
           "recording": {"file": str(recording), "case": case, "rate_hz": rec.rate_hz,
                         "original_rate_hz": rec.original_rate_hz,
                         "duration_s": rec.duration_s, "notes": rec.notes,
                         "feature_windows": n_win,
                         "tach": rec.tach is not None},
           "library": {"folder": str(library), "cases": int(lib.X.shape[0]),
                       "healthy_runs": post["healthy_runs"],
                       "scatter_over": post["scatter_over"],
                       "scatter_groups": post["scatter_groups"],
                       "features_used": post["features_used"],
                       "likelihood": health.LIKELIHOOD,
                       "none_prior_weight": prior.get(health.HEALTHY, 1.0),
                       "none_prior_from": (
                           f"calibrated: healthy runs of units left out called faulty at "
                           f"{cal['false_alarm']:g} ({cal['healthy_runs']} runs, left out by "
                           f"{cal['left_out_by']})" if calibrated else
                           "--prior" if health.HEALTHY in prior else "flat"),
                       "likelihood_divided_by": post["temper"],
                       "effective_features": post["effective_features"]},
           "features": {"names": lib.names, "measured_db": _list(x),
                        "predicted_db": _list(post["predicted"]),
                        "healthy_mean_db": _list(post["healthy_mean"]),
                        "healthy_scatter_db": _list(post["scatter"])}}
    return res, post


def window_features(rec, meta, freqs, warnings):
    """The recording's features on windows as long as the library's records (the envelope and
    order levels depend on the frequency resolution, so on the record length), after the
    library's skipped start (skip_s), averaged in dB over the windows; (features, windows)."""
    from model.monitoring import health
    fs = rec.rate_hz
    skip = int(round(float(meta.get("skip_s", 0.0)) * fs))
    sig = rec.signals[:, skip:] if rec.signals.shape[1] > 2 * skip else rec.signals
    L = int(round(float(meta.get("record_s", sig.shape[1] / fs)) * fs))
    if sig.shape[1] < 0.95 * L:
        warnings.append(f"the recording ({sig.shape[1] / fs:.3g} s after the first "
                        f"{skip / fs:g} s) is shorter than the library's records "
                        f"({L / fs:.3g} s): its envelope and order levels read lower")
        return health.features(sig, fs, freqs), 1
    n = sig.shape[1] // L
    X = np.array([health.features(sig[:, i * L:(i + 1) * L], fs, freqs) for i in range(n)])
    if n == 1:
        return X[0], 1
    count = np.isfinite(X).sum(axis=0)   # a feature NaN in every window stays NaN, silently
    mean = np.where(count > 0, np.nansum(X, axis=0) / np.maximum(count, 1), np.nan)
    return mean, n


def _clean(o):
    """o with every non-finite float as None and numpy scalars as Python numbers (strict JSON)."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def _list(a):
    return [None if not math.isfinite(float(v)) else round(float(v), 4) for v in a]


# --------------------------------------------------------------------------------------------
# the blind test: a labelled dataset of recordings the library has not seen
def _ci95(k, n):
    """Clopper-Pearson 95 % interval of k successes in n (scipy.stats.binomtest)."""
    from scipy.stats import binomtest
    if n == 0:
        return [None, None]
    ci = binomtest(int(k), int(n)).proportion_ci(0.95, method="exact")
    return [float(ci.low), float(ci.high)]


def score_dataset(dataset, library, progress=True):
    """Identify every ok case of a scenarios.dataset folder (dataset.nc, index.csv) against the
    library and score the answers with the folder's labels (the labels are read here, for the
    score only; each case is identified from its signals alone, without --speed). UsageError if
    a case's bogie unit (or, without units, its seed) is one the library was built from.
    Returns {"cases": [...], "summary": {...}}."""
    import pandas as pd
    dataset = Path(dataset)
    try:
        idx = pd.read_csv(dataset / "index.csv")
    except OSError as err:
        raise UsageError(f"--score {dataset}: no index.csv ({err.strerror})") from None
    if not (dataset / "dataset.nc").is_file():
        raise UsageError(f"--score {dataset}: no dataset.nc (the dataset is not finished)")
    lib = load_library(library)
    L = lib[0].labels
    key = "unit" if "unit" in idx.columns and "unit" in L else "seed"
    if key not in idx.columns or key not in L:
        raise UsageError(f"--score {dataset}: neither the dataset nor the library has a "
                         f"{key} column to check their independence")
    shared = sorted(set(idx[key].astype(str)) & set(L[key].astype(str)))
    if shared:
        raise UsageError(f"--score {dataset}: {key}(s) {', '.join(shared[:10])} are also in the "
                         f"library {library}; a blind test needs {key}s the library was not "
                         "built from")
    rows = []
    ok = idx[idx["status"] == "ok"]
    truth_k, truth_note = _dataset_corner_values(dataset, ok)
    for n, (_, r) in enumerate(ok.iterrows()):
        try:
            res, _ = identify(dataset / "dataset.nc", library, float(r["load_t"]), None,
                              int(r["case"]))
            got = (res["fault"], res["location"], res["severity_interval"],
                   res["operating_point"]["speed_kmh"], "")
            pars = res["parameters"]
        except UsageError as err:
            got = ("refused", "-", [None, None], None, cli.one_line(err))
            pars = {}
        truth = (str(r["fault"]), str(r["location"]))
        iv = got[2]
        rows.append({"case": int(r["case"]), "fault": truth[0], "location": truth[1],
                     "severity": float(r["severity"]), "speed_kmh": float(r["speed_kmh"]),
                     "called": got[0], "called_location": got[1], "severity_interval": iv,
                     "speed_estimate_kmh": got[3], "message": got[4],
                     "right": (got[0], got[1] if got[0] != "none" else "-") ==
                              (truth[0], truth[1] if truth[0] != "none" else "-"),
                     "covered": (truth[0] != "none" and got[0] == truth[0]
                                 and iv[0] is not None and iv[0] <= float(r["severity"]) <= iv[1])})
        rows[-1]["parameters"] = _score_parameters(pars, truth_k.get(int(r["case"])))
        if progress:
            say(f"identify: scored {n + 1}/{len(ok)}: case {int(r['case'])} {truth[0]} "
                f"{truth[1]} -> {got[0]} {got[1]}")
    cells = {}
    for r in rows:
        c = cells.setdefault((r["fault"], r["severity"], r["speed_kmh"]),
                             {"fault": r["fault"], "severity": r["severity"],
                              "speed_kmh": r["speed_kmh"], "n": 0, "right": 0, "covered": 0,
                              "refused": 0})
        c["n"] += 1
        c["right"] += r["right"]
        c["covered"] += r["covered"]
        c["refused"] += r["called"] == "refused"
    for c in cells.values():
        c["right_ci95"] = _ci95(c["right"], c["n"])
    healthy = [r for r in rows if r["fault"] == "none"]
    faulty = [r for r in rows if r["fault"] != "none"]
    summary = {"independent_by": key, "cases": len(rows),
               "healthy_called_none": [sum(r["right"] for r in healthy), len(healthy)],
               "healthy_called_none_ci95": _ci95(sum(r["right"] for r in healthy), len(healthy)),
               "faulty_type_and_location_right": [sum(r["right"] for r in faulty), len(faulty)],
               "faulty_interval_covers": [sum(r["covered"] for r in faulty), len(faulty)],
               "cells": sorted(cells.values(), key=lambda c: (c["fault"], c["speed_kmh"],
                                                             c["severity"]))}
    summary["groups"] = score_groups(rows)
    summary["parameters"] = score_parameters(rows)
    if truth_note:
        summary["parameters_note"] = truth_note
    return {"cases": rows, "summary": summary}


def _dataset_corner_values(dataset, ok):
    """({case: {k_pz, c_eq: true value at the case's fault corner}} of the dataset's
    suspension-fault cases (model.monitoring.updating.run_corner_values with the dataset's own
    bench and parameter file, the dataset.nc attributes bench_toml and params_toml), a note if
    they cannot be had)."""
    from model.monitoring import updating
    sel = ok[ok["fault"].astype(str).isin(updating.SUSPENSION)]
    if sel.empty:
        return {}, ""
    try:
        import xarray as xr
        from scenarios.common.dataset_case import _from_text
        with xr.open_dataset(Path(dataset) / "dataset.nc", engine="h5netcdf") as ds:
            bench, ptext = ds.attrs.get("bench_toml"), ds.attrs["params_toml"]
        psha = hashlib.sha256(ptext.encode()).hexdigest()
        params = _from_text("params", ptext, psha)
        labels = {c: sel[c].to_numpy() for c in ("fault", "severity", "location", "unit")
                  if c in sel.columns}
        vals = updating.run_corner_values(labels, params, bench, psha)
    except (OSError, KeyError, ValueError, ImportError) as err:
        return {}, f"the true corner values could not be drawn: {err}"
    out = {}
    for j, (c, loc) in enumerate(zip(sel["case"].astype(int), sel["location"].astype(str))):
        out[int(c)] = dict(zip(updating.PARAMETERS, (float(v) for v in vals[loc][j])))
    return out, ""


def _score_parameters(pars, truth):
    """{k_pz, c_eq: {true, value, interval_90, covered, rel_error, map_value, map_interval_90,
    map_covered, map_rel_error}} of one scored recording (None without a truth or an update)."""
    from model.monitoring.updating import ERROR_FLOOR
    if not truth or not all(k in pars and "from_severity" in pars[k] for k in truth):
        return None
    out = {}
    for k, t in truth.items():
        d = pars[k]
        den = max(t, ERROR_FLOOR * d["nominal"]) if k == "c_eq" else t
        fs = d["from_severity"]
        out[k] = {"true": t, "value": d["value"], "interval_90": d["interval_90"],
                  "covered": d["interval_90"][0] <= t <= d["interval_90"][1],
                  "rel_error": abs(d["value"] - t) / den,
                  "prior_covered": d["prior_interval_90"][0] <= t <= d["prior_interval_90"][1],
                  "width_vs_prior": ((d["interval_90"][1] - d["interval_90"][0])
                                     / max(d["prior_interval_90"][1] - d["prior_interval_90"][0],
                                           1e-300)),
                  "map_value": fs["value"], "map_interval_90": fs["interval_90"],
                  "map_covered": fs["interval_90"][0] <= t <= fs["interval_90"][1],
                  "map_rel_error": abs(fs["value"] - t) / den}
    return out


def score_parameters(rows):
    """[{group, parameter, n, covered, ci95, median_rel_error, map_covered, map_median_rel_error,
    prior_covered, width_vs_prior}]: for the suspension-fault recordings called right (fault
    and location), the model update's 90 % intervals against the true k_pz and c_eq and its
    median relative error, beside the severity map's and the prior's (width_vs_prior: the
    median of the update's interval width over its prior's); per front / rear corners, per
    fault and all."""
    from model.monitoring.updating import SUSPENSION as faults
    out = []
    right = [r for r in rows if r["right"] and r.get("parameters")]
    for name, sel in ([("front corners (1L, 1R)", [r for r in right if r["location"][0] == "1"]),
                       ("rear corners (2L, 2R)", [r for r in right if r["location"][0] == "2"])]
                      + [(f, [r for r in right if r["fault"] == f]) for f in faults]
                      + [("all", right)]):
        for k in ("k_pz", "c_eq"):
            ps = [r["parameters"][k] for r in sel]
            n = len(ps)
            cov = sum(p["covered"] for p in ps)
            out.append({"group": name, "parameter": k, "n": n, "covered": cov,
                        "ci95": _ci95(cov, n),
                        "median_rel_error": float(np.median([p["rel_error"] for p in ps]))
                        if n else None,
                        "prior_covered": sum(p["prior_covered"] for p in ps),
                        "width_vs_prior": float(np.median([p["width_vs_prior"] for p in ps]))
                        if n else None,
                        "map_covered": sum(p["map_covered"] for p in ps),
                        "map_median_rel_error": float(np.median([p["map_rel_error"]
                                                                 for p in ps])) if n else None})
    return out


# The groups a blind test is judged by: the bearing spalls from 1 mm and the suspension faults
# from severity 0.5 (type and location right), the loose box from 0.7, the healthy recordings
# called none, and the 90 % interval's coverage over every faulty recording.
SPALLS = ("outer_race", "inner_race", "roller")
SUSPENSION = ("weak_spring", "lenoir_lost", "lenoir_seized")


def score_groups(rows):
    """[{group, right, n, rate, ci95}] of the scored rows (score_dataset's "cases")."""
    def group(name, sel, what="right"):
        k, n = sum(bool(r[what]) for r in sel), len(sel)
        return {"group": name, "measure": what, "right": k, "n": n,
                "rate": k / n if n else None, "ci95": _ci95(k, n)}
    faulty = [r for r in rows if r["fault"] != "none"]
    return [group("healthy called none", [r for r in rows if r["fault"] == "none"]),
            group("spalls >= 1 mm: type and location",
                  [r for r in faulty if r["fault"] in SPALLS and r["severity"] >= 1.0]),
            group("suspension faults >= 0.5: type and location",
                  [r for r in faulty if r["fault"] in SUSPENSION and r["severity"] >= 0.5]),
            group("loose box >= 0.7: type and location",
                  [r for r in faulty if r["fault"] == "loose_box" and r["severity"] >= 0.7]),
            group("all faulty: type and location", faulty),
            group("all faulty: 90 % interval holds the true severity", faulty, "covered")]


def blind_md(score, dataset, library):
    s = score["summary"]
    h, f, cv = s["healthy_called_none"], s["faulty_type_and_location_right"], \
        s["faulty_interval_covers"]
    ci = s["healthy_called_none_ci95"]
    lines = [f"# Blind test: {dataset} against the library {library}", "",
             f"{s['cases']} recordings, independent of the library by {s['independent_by']}.",
             "", f"- healthy called none: {h[0]}/{h[1]}" + (
                 f" (95 % interval {ci[0]:.3f}-{ci[1]:.3f})" if h[1] else ""),
             f"- faulty, type and location right: {f[0]}/{f[1]}",
             f"- faulty, 90 % severity interval holds the true severity: {cv[0]}/{cv[1]}", "",
             "| group | right | rate | 95 % interval |", "|---|---|---|---|"]
    for g in s.get("groups", []):
        if g["n"]:
            lines.append(f"| {g['group']} | {g['right']}/{g['n']} | {g['rate']:.3f} | "
                         f"{g['ci95'][0]:.3f}-{g['ci95'][1]:.3f} |")
    lines += ["",
             "| fault | severity | speed (km/h) | right | 95 % interval | interval covers | "
             "refused |", "|---|---|---|---|---|---|---|"]
    for c in s["cells"]:
        lo, hi = c["right_ci95"]
        lines.append(f"| {c['fault']} | {c['severity']:g} | {c['speed_kmh']:g} | "
                     f"{c['right']}/{c['n']} | {lo:.2f}-{hi:.2f} | "
                     f"{c['covered'] if c['fault'] != 'none' else '-'} | {c['refused']} |")
    wrong = {}
    for r in score["cases"]:
        if not r["right"]:
            t = "none" if r["fault"] == "none" else f"{r['fault']}@{r['location']}"
            c = r["called"] if r["called"] in ("none", "refused") else \
                f"{r['called']}@{r['called_location']}"
            wrong[(t, c)] = wrong.get((t, c), 0) + 1
    if wrong:
        lines += ["", "Wrong calls (true -> called: recordings):", "",
                  "| true | called | recordings |", "|---|---|---|"]
        lines += [f"| {t} | {c} | {n} |" for (t, c), n in
                  sorted(wrong.items(), key=lambda kv: (-kv[1], kv[0]))]
    pg = [g for g in s.get("parameters", []) if g["n"]]
    if pg:
        lines += ["", "Corner parameters of the suspension-fault recordings called right (fault "
                      "and location): the model update's 90 % interval holding the true value "
                      "(the unit's drawn value with the fault applied), its median relative "
                      "error, beside the severity map's (the nominal set's values at the "
                      "severity and its interval) and the prior's interval alone:", "",
                  "| recordings | parameter | n | update covers | 95 % interval | update median "
                  "rel. error | width / prior's | severity map covers | map median rel. error "
                  "| prior covers |", "|---|---|---|---|---|---|---|---|---|---|"]
        for g in pg:
            lines.append(f"| {g['group']} | {g['parameter']} | {g['n']} | {g['covered']}/{g['n']} "
                         f"| {g['ci95'][0]:.2f}-{g['ci95'][1]:.2f} | {g['median_rel_error']:.3f} "
                         f"| {g['width_vs_prior']:.2f} "
                         f"| {g['map_covered']}/{g['n']} | {g['map_median_rel_error']:.3f} | "
                         f"{g['prior_covered']}/{g['n']} |")
    if s.get("parameters_note"):
        lines += ["", f"Corner parameters not scored: {s['parameters_note']}"]
    lines += ["", "Refused: the recording could not be identified (message in blind.json), "
                  "counted as not right. The baseline detectors' table for the same dataset: "
                  "`python -m scenarios.diagnosis --dataset DATASET` (thresholds from its own "
                  "healthy runs)."]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# outputs
def write_outputs(res, post, out):
    from scenarios.common.store import atomic_write
    out = cli.make_output_dir(out)
    atomic_write(out / "health.json", json.dumps(_clean(res), indent=1, allow_nan=False))
    atomic_write(out / "health.md", health_md(res))
    _fig_severity(post, res, out / "fig_severity.png")
    _fig_features(res, out / "fig_features.png")
    return out


def health_md(res):
    iv = res["severity_interval"]
    op = res["operating_point"]
    lines = [f"# Health estimate: {res['recording']['file']}", "",
             (f"**{res['fault']}** at **{res['location']}**, severity {res['severity']:.3g} "
              f"{res['severity_unit']} (90 % interval {iv[0]:.3g} - {iv[1]:.3g})"
              if res["fault"] != "none" else "**none**: no fault of the library explains the "
                                               "recording better than the healthy fleet"), "",
             f"Operating point: {op['speed_kmh']:.2f} km/h ({op['method']}), {op['load_t']:g} t; "
             f"library point {op['library_speed_kmh']:g} km/h, {op['library_load_t']:g} t; "
             f"{op['wheel_revolutions']:.1f} wheel revolutions in the record.", "",
             "| hypothesis | probability |", "|---|---|"]
    lines += [f"| {k} | {v:.4f} |" for k, v in res["probabilities"].items()]
    if res["parameters"]:
        lines += ["", "| corner parameter | estimate | 90 % interval | prior's 90 % interval | "
                      "severity map (90 %) | nominal | unit |", "|---|---|---|---|---|---|---|"]
        hows = []
        for k, d in res["parameters"].items():
            nom = f"{d['nominal']:.4g}" if d["nominal"] is not None else "-"
            pr = d.get("prior_interval_90")
            fs = d.get("from_severity")
            lines.append(f"| {k} | {d['value']:.4g} | {d['interval_90'][0]:.4g} - "
                         f"{d['interval_90'][1]:.4g} | "
                         + (f"{pr[0]:.4g} - {pr[1]:.4g}" if pr else "-") + " | "
                         + (f"{fs['value']:.4g} ({fs['interval_90'][0]:.4g} - "
                            f"{fs['interval_90'][1]:.4g})" if fs else "-")
                         + f" | {nom} | {d['unit']} |")
            if d["how"] not in hows:
                hows.append(d["how"])
        lines += [""] + [f"- {h}" for h in hows]
        if any("prior_interval_90" in d for d in res["parameters"].values()):
            lines += ["", "An interval close to the prior's says the recording tells little about "
                          "that parameter (the rear corners carry a tenth of the front's load and "
                          "barely move the features)."]
    lib = res["library"]
    lines += ["", f"Library {lib['folder']}: {lib['cases']} runs, {lib['healthy_runs']} healthy "
                  f"at this point; scatter over {lib['scatter_groups']} {lib['scatter_over']}; "
                  f"{lib['features_used']} features (4 channels), log-likelihood divided by "
                  f"{lib['likelihood_divided_by']:.3g} (" + (
                      f"{lib['effective_features']:.3g} effective independent features)"
                      if lib["effective_features"] else "fixed: too few healthy runs to "
                      "estimate the effective number)")]
    if res["recording"]["notes"]:
        lines += ["", "Recording: " + "; ".join(res["recording"]["notes"])]
    lines += ["", "## Warnings", ""] + ([f"- {w}" for w in res["warnings"]] or ["- none"])
    lines += ["", "Figures: fig_severity.png (posterior over severity), fig_features.png "
                  "(measured against predicted features)."]
    return "\n".join(lines) + "\n"


def _fig_severity(post, res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from model.monitoring.faults import FAULTS
    top = [k for k in res["probabilities"] if k != "none"][:3]
    fig, ax = plt.subplots(figsize=(7, 4))
    for k in top:
        h = post["hypotheses"][k]
        g = h["grid"]
        dens = h["posterior"] / max(np.gradient(g).mean(), 1e-30)
        name = k.split("@")[0]
        ax.plot(g, dens, label=f"{k} (p = {res['probabilities'][k]:.3f}), "
                               f"{FAULTS[name].unit if name in FAULTS else ''}")
    if res["fault"] != "none":
        ax.axvspan(*res["severity_interval"], color="0.85", label="90 % interval")
    ax.set_xlabel("severity (the fault's unit, see legend)")
    ax.set_ylabel("posterior density (1 / unit)")
    ax.set_title(f"Posterior over severity, given the fault and location (P(none) = "
                 f"{res['probabilities'].get('none', 0):.3f})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    safe_write.save_figure(fig, path, dpi=110)
    plt.close(fig)


def _fig_features(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f = res["features"]
    nan = float("nan")
    m = np.array([nan if v is None else v for v in f["measured_db"]])
    p = np.array([nan if v is None else v for v in f["predicted_db"]])
    h = np.array([nan if v is None else v for v in f["healthy_mean_db"]])
    s = np.array([nan if v is None else v for v in f["healthy_scatter_db"]])
    i = np.arange(m.size)
    fig, ax = plt.subplots(figsize=(11, 4.5))
    ax.fill_between(i, h - 2 * s, h + 2 * s, color="0.85", step="mid",
                    label="healthy fleet, mean +- 2 scatter")
    ax.plot(i, p, "s", mfc="none", label=f"predicted: {res['fault']} {res['location']}")
    ax.plot(i, m, "k.", label="measured")
    ax.set_xticks(i)
    ax.set_xticklabels(f["names"], rotation=90, fontsize=6)
    ax.set_ylabel("feature level (dB)")
    ax.set_title("Recording's features against the library's prediction (4 channels)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    safe_write.save_figure(fig, path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------------------------
def build_parser():
    ap = cli.Parser("scenarios.identify", __doc__)
    ap.add_argument("--build-library", action="store_true",
                    help="build a library from --design into --out (resumable)")
    ap.add_argument("--design", type=cli.InputFile("design file"), default=None, metavar="FILE",
                    help="the library's design (scenarios.dataset design TOML); with "
                         "--build-library")
    ap.add_argument("--workers", type=cli.WORKERS, default=None,
                    help="parallel local processes for --build-library; default: all cores")
    ap.add_argument("--scheduler", type=str, default=None, metavar="ADDRESS",
                    help="run the library's cases on the dask.distributed scheduler at ADDRESS")
    ap.add_argument("--score", type=str, default=None, metavar="DATASET",
                    help="blind test: identify every case of a scenarios.dataset folder (none of "
                         "its units or seeds in the library) and score the answers with its "
                         "labels; writes blind.json and blind.md into --out")
    ap.add_argument("--recording", type=cli.InputFile("recording"), default=None, metavar="FILE",
                    help="the recording to identify (.nc with --case, .csv, .wav, .uff/.unv, "
                         ".tdms)")
    ap.add_argument("--case", type=cli.Number("-", 0, None, integer=True), default=None,
                    metavar="N",
                    help="the case of a dataset.nc recording")
    ap.add_argument("--channels", type=cli.InputFile("channel map (TOML)", (".toml",)),
                    default=None, metavar="MAP.toml",
                    help="map file: which recorded channel is which box, its "
                                       "unit, sensitivity, direction (WAV: full_scale)")
    ap.add_argument("--speed", type=cli.SPEED, default=None, metavar="KMH",
                    help="rolling speed (km/h); default: from the tach or the orders")
    ap.add_argument("--load", type=cli.LOAD, default=None, metavar="T",
                    help="rig load on the bogie (t); needed with --recording")
    ap.add_params(help="parameter file of the bogie (TOML); default: the library's")
    ap.add_argument("--prior", type=cli.InputFile("prior file (TOML)", (".toml",)), default=None,
                    metavar="FILE",
                    help="prior weights per hypothesis (TOML: \"none\" = 20, "
                         "\"weak_spring@1L\" = 1, ...; unnamed hypotheses weigh 1); default: "
                         "flat (every hypothesis, none included, weighs 1)")
    ap.add_argument("--library", type=str, default=None, metavar="DIR",
                    help="a library folder written by --build-library")
    ap.add_out(default="results/identify", help="output folder (health.json, health.md, "
               "figures; with --build-library the library folder); created after all checks")
    ap.add_force("the dataset's bounds: 5000 cases, 2e7 integration steps")
    ap.add_quiet()
    return ap


def main(argv=None):
    return build_parser().exit_code(argv, _run)


def _run(a):
    """The command's work for the parsed options `a`; returns the exit code."""
    if a.build_library:
        if a.design is None:
            raise UsageError("--build-library needs --design FILE")
        if a.recording is not None:
            raise UsageError("--recording: not with --build-library")
        rows, n = build_library(a.design, a.out, a.workers, a.scheduler,
                                progress=not a.quiet, force=a.force)
        if n is None:
            say(f"identify: cases pending in {a.out}; run the same command again")
            return 1
        if not a.quiet:
            say(f"identify: library {a.out}: {n} feature rows "
                f"({Path(a.out) / 'features.csv'})")
        return 0
    if a.score is not None:
        if a.library is None:
            raise UsageError("--score needs --library DIR")
        score = score_dataset(a.score, a.library, progress=not a.quiet)
        from scenarios.common.store import atomic_write
        out = cli.make_output_dir(a.out)
        atomic_write(out / "blind.json", json.dumps(_clean(score), indent=1, allow_nan=False))
        atomic_write(out / "blind.md", blind_md(score, a.score, a.library))
        if not a.quiet:
            sm = score["summary"]
            say(f"identify: blind test of {sm['cases']} recordings: healthy none "
                f"{sm['healthy_called_none'][0]}/{sm['healthy_called_none'][1]}, faulty right "
                f"{sm['faulty_type_and_location_right'][0]}/"
                f"{sm['faulty_type_and_location_right'][1]}; wrote {out / 'blind.md'}")
        return 0
    for opt, val in (("--recording", a.recording), ("--load", a.load),
                     ("--library", a.library)):
        if val is None:
            raise UsageError(f"{opt}: needed to identify a recording (or --build-library)")
    res, post = identify(a.recording, a.library, a.load, a.speed, a.case, a.channels,
                         a.params, load_prior(a.prior) if a.prior else None)
    out = write_outputs(res, post, a.out)
    if not a.quiet:
        iv = res["severity_interval"]
        hyp = "none" if res["fault"] == "none" else f"{res['fault']}@{res['location']}"
        say(f"identify: {res['fault']} at {res['location']}"
            + (f", severity {res['severity']:.3g} {res['severity_unit']} "
               f"[{iv[0]:.3g}, {iv[1]:.3g}]" if res["fault"] != "none" else "")
            + f" (p = {res['probabilities'][hyp]:.3f}); "
            f"speed {res['operating_point']['speed_kmh']:.2f} km/h "
            f"({res['operating_point']['method']}); wrote {out / 'health.json'}")
        for w in res["warnings"]:
            say(f"warning: {w}")
    return 0

if __name__ == "__main__":
    sys.exit(main())
