"""One case of the labelled fault dataset: its spec, its key, the fault adapter, and its run.

A spec is a plain, picklable dict (`make_spec`): operating point (speed, load), duration, seed
(roughness phases and sensor noise), fault (name, severity, location), sensor noise density,
the parameter file's and the bench file's *content* (workers on other machines need neither
file) and the code version. `case_key` hashes `determinants(spec)`.

`run_dataset_case(spec)` builds ``BogieModel(params, speed, load, "two-roller",
corner_params=..., bearing_defects=...)``, finds its static equilibrium on the smooth running
surfaces, sets the bench roughness (+ the fault's surface excitation) as the excitation
(`case_model`), simulates, and turns the four axle-box accelerations into the
accelerometer channels of the bench (model/monitoring/bench.py). It never raises: a case ends ``ok`` (with
``signals``, a float32 array 4 x n), ``diverged`` (with the time) or ``error`` (with the message).

The fault library model.monitoring.faults (its registry FAULTS, ``make_fault``, ``expand``) is reached
through `fault_kwargs`, `fault_lines` and `expected_frequencies`; ``none`` is the healthy case.
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import socket
import tempfile
import threading
import time
import tomllib
from pathlib import Path

import numpy as np

from model.monitoring.variability import NOMINAL
from scenarios.common.sweep_case import (_log_run, code_version, default_params_file,
                                  record_failure)

DATASET_SCHEMA = 1
ROOT = Path(__file__).resolve().parents[2]
HEALTHY = "none"
BEARING_FAULTS = ("outer_race", "inner_race", "roller", "clearance")


def fault_names():
    """Fault names of a data set: 'none' (healthy) plus the registry model.monitoring.faults.FAULTS."""
    from model.monitoring.faults import FAULTS
    return (HEALTHY, *FAULTS)


def fault_info(name):
    """(severity unit, (lo, hi, lo_open), locations, needs_rollers) of a fault name; ValueError
    for an unknown one."""
    from model.monitoring.faults import FAULTS
    if name == HEALTHY:
        return "-", (0.0, 0.0, False), ("-",), False
    if name not in FAULTS:
        raise ValueError(f"unknown fault {name!r}; known: {', '.join(fault_names())}")
    ft = FAULTS[name]
    return ft.unit, (ft.lo, ft.hi, ft.lo_open), tuple(ft.locations), ft.needs_rollers


def check_fault(name, severity, location=None):
    """(severity, location) checked for fault `name` (location None = its first allowed one);
    ValueError naming the fault and the allowed range (model.monitoring.faults.make_fault)."""
    from model.monitoring.faults import make_fault
    if name == HEALTHY:
        return 0.0, "-"
    fault_info(name)
    f = make_fault(name, severity, location)
    return f.severity, f.location


def fault_kwargs(name, severity, location, params):
    """The BogieModel keyword arguments dict(corner_params=..., bearing_defects=...,
    excitation=...) of one fault (`name` 'none' = healthy: all empty) at parameter set params
    (model.monitoring.faults.expand)."""
    from model.monitoring.faults import expand, make_fault
    if name == HEALTHY:
        return {"corner_params": {}, "bearing_defects": {}, "excitation": {}}
    severity, location = check_fault(name, severity, location)
    return expand([make_fault(name, severity, location)], params)


def fault_lines(name):
    """Names of the characteristic lines (keys of `expected_frequencies`) of a fault; () for
    'none' and for the faults without a line of their own."""
    from model.monitoring.faults import FAULTS
    return () if name == HEALTHY else tuple(FAULTS[name].lines)


def expected_frequencies(params, speed_kmh):
    """Characteristic frequencies (Hz) at speed_kmh (model.monitoring.faults.expected_frequencies)."""
    from model.monitoring.faults import expected_frequencies as lines_hz
    return lines_hz(params, speed_kmh)


# ---------------------------------------------------------------------------------------------
def dataset_code_version():
    """The sweep's code version (model/, contact/, numeric stack) plus this file and model/monitoring/bench.py."""
    h = hashlib.sha256(code_version().encode())
    for f in (Path(__file__), ROOT / "model" / "monitoring" / "faults.py",
              ROOT / "model" / "monitoring" / "variability.py",
              ROOT / "model" / "validity.py"):
        h.update(f.read_bytes())
    return f"{DATASET_SCHEMA}-{h.hexdigest()[:16]}-model.monitoring.faults"


def make_spec(speed, load, duration, seed, fault, severity, location, noise_density,
              params_text, bench_text, params_path="", code=None, unit=NOMINAL, paired=False):
    """A case description (plain dict, picklable). unit: the bogie unit's id (NOMINAL: the
    parameter set and bench as they are, nothing drawn); paired: the roughness and noise streams
    from the seed alone (the same in every fault class) instead of the case's own key."""
    return {"speed_kmh": float(speed), "load_t": float(load), "duration_s": float(duration),
            "seed": int(seed), "fault": str(fault), "severity": float(severity),
            "location": str(location), "noise_density": float(noise_density),
            "unit": str(unit), "paired": bool(paired),
            "rig": "two-roller", "params_path": str(params_path), "params_text": params_text,
            "params_sha256": hashlib.sha256(params_text.encode()).hexdigest(),
            "bench_text": bench_text,
            "bench_sha256": hashlib.sha256(bench_text.encode()).hexdigest(),
            "code_version": code or dataset_code_version()}


DETERMINANT_KEYS = ("speed_kmh", "load_t", "duration_s", "seed", "fault", "severity", "location",
                    "noise_density", "unit", "paired", "rig", "params_sha256", "bench_sha256",
                    "code_version")


def determinants(spec):
    """The fields that determine a case's result (file contents by hash, not by path)."""
    return {"schema": DATASET_SCHEMA, **{k: spec[k] for k in DETERMINANT_KEYS}}


def case_key(spec):
    """sha256 (32 hex digits) of `determinants(spec)`."""
    return hashlib.sha256(json.dumps(determinants(spec), sort_keys=True).encode()).hexdigest()[:32]


# ---------------------------------------------------------------------------------------------
_CASE_LOCK = threading.Lock()
_CACHE = {}


def _from_text(kind, text, sha):
    if (kind, sha) not in _CACHE:
        with tempfile.TemporaryDirectory() as d:
            f = Path(d) / f"{kind}.toml"
            f.write_text(text)
            if kind == "params":
                from model.parameters import load_parameters
                _CACHE[(kind, sha)] = load_parameters(f)
            else:
                from model.monitoring.bench import load_bench
                b = load_bench(f)
                _CACHE[(kind, sha)] = b
    return _CACHE[(kind, sha)]


def case_model(spec, params, bench):
    """The case's BogieModel at its static equilibrium, ready to simulate.

    The statics is solved on the smooth running surfaces: the structure's faults (corner
    parameters, bearing spalls) take part, the surface irregularities (the bench's roughness and
    a fault's wheel or roller defect) do not; they are set afterwards (`BogieModel.set_excitation`)
    and enter the run as the excitation from that equilibrium. Why: an irregularity passes its
    contact within one turn of its body (a wheel in 0.13-0.26 s, a roller in 0.05-0.10 s at 80-40
    km/h; the roughness content lies at 28-440 Hz) and averages out, while the bogie's lateral
    equilibrium on the rig is nearly neutral (the standing rear wheelset's friction gives no
    force at rest). Frozen at its t = 0 angles as a static load, the roughness moved the healthy
    bench's "equilibrium" by -5.4 to +5.4 mm laterally (40 km/h, seeds 45-55; smooth: 0), up to
    the flange clearance (5.5 mm), and for 4 of 200 seeds onto the kink of the piecewise-linear
    flange force, where Newton's method stalled (residual 105-167 N on the rear wheelset). The
    running bogie does not hold such an offset: from the smooth equilibrium a roughness run
    stays within 0.09 mm of the centre (seed 50, 40 km/h, 2 s).

    The bogie unit (spec["unit"], `unit_draw`): its parameter set, corner parameters, roughness
    levels per body; the fault's corner values replace the unit's at the fault's corner (the
    fault is stated against the nominal set). The run's speed and load: the design's with the
    per-run [variability] draws (`run_point`). The roughness phases from `case_streams`; the
    roughness's contact filter uses this case's Hertz patch at its equilibrium.
    model.case_draw: the UnitDraw; model.run_point: (speed_kmh, load_t, drawn values)."""
    from model.monitoring.bench import excite
    from model.bogie import BogieModel
    draw = unit_draw(spec, params)
    speed, load, run_values = run_point(spec)
    kw = fault_kwargs(spec["fault"], spec["severity"], spec["location"], draw.params)
    corner = {c: dict(v) for c, v in draw.corner.items()}
    for c, v in (kw["corner_params"] or {}).items():
        corner[c] = {**corner.get(c, {}), **v}
    rough_key, _ = case_streams(spec)
    model = BogieModel(draw.params, speed, load, spec["rig"], graphics=False,
                       corner_params=corner or None,
                       bearing_defects=kw["bearing_defects"] or None,
                       bearing_seed=rough_key % 2 ** 31)
    model.static_equilibrium()
    # the static spring and contact forces on the smooth surfaces, for the dataset file
    from scenarios.faults import static_state
    model.static_forces = static_state(model)
    excite(model, bench, rough_key, kw["excitation"], draw.roughness_db)
    model.case_draw, model.run_point = draw, (speed, load, run_values)
    return model


def variability_entries(spec, params):
    """The checked [variability] entries of the case's bench text ({} if it has none)."""
    from model.monitoring.variability import parse_entries
    key = ("variability", spec["bench_sha256"], spec["params_sha256"])
    if key not in _CACHE:
        table = tomllib.loads(spec["bench_text"]).get("variability", {})
        _CACHE[key] = parse_entries(table, params, "bench [variability]")
    return _CACHE[key]


def unit_draw(spec, params):
    """The UnitDraw (model/monitoring/variability.py) of the case's bogie unit: the same for every case of
    that unit (its own random stream, keyed by the unit id)."""
    from model.monitoring.variability import draw_unit
    key = ("unit", spec["bench_sha256"], spec["params_sha256"], spec["unit"])
    if key not in _CACHE:
        entries = {} if spec["unit"] == NOMINAL else variability_entries(spec, params)
        _CACHE[key] = draw_unit(entries, params, spec["unit"])
    return _CACHE[key]


def case_streams(spec):
    """(roughness key, noise key): the integers whose numpy SeedSequences drive the case's
    roughness phases ([key, 0], model/monitoring/bench.py bench_excitation) and sensor noise ([key, 1 + channel],
    sensor_channels). Unpaired (default): one key from the case's own determinants (seed, unit,
    fault, severity, location, speed, load: `model.monitoring.variability.case_entropy`), so no two cases
    share roughness or noise. Paired: the seed itself for both, the same in every fault class and
    unit (the earlier behaviour, for paired studies)."""
    from model.monitoring.variability import case_entropy
    if spec.get("paired"):
        return spec["seed"], spec["seed"]
    k = case_entropy(spec["seed"], spec["unit"], spec["fault"], spec["severity"],
                     spec["location"], spec["speed_kmh"], spec["load_t"])
    return k, k


def run_point(spec):
    """(speed_kmh, load_t, drawn values) the case runs at: the design's operating point with the
    per-run [variability] draws (rig load and speed control) of a stream of the case's own
    (paired: of its seed and unit only); the nominal unit draws nothing."""
    from model.monitoring.variability import RUN_TAG, case_entropy, draw_run
    if spec["unit"] == NOMINAL:
        return spec["speed_kmh"], spec["load_t"], {}
    params = _from_text("params", spec["params_text"], spec["params_sha256"])
    entries = variability_entries(spec, params)
    k = (case_entropy(spec["seed"], spec["unit"], "paired", 0.0, "-", spec["speed_kmh"],
                      spec["load_t"]) if spec.get("paired") else case_streams(spec)[0])
    return draw_run(entries, np.random.default_rng([k, RUN_TAG]), spec["speed_kmh"],
                    spec["load_t"])


TRANSIENT_S = 0.2     # the start's ring-down, not analysed (dataset.nc transient_note)
MIN_TURNS = 2.0       # periods of the slowest characteristic line an analysed record must hold


def short_record(spec, params):
    """None, or the message of the record_short flag: the analysed record (duration less the
    TRANSIENT_S start) holds fewer than MIN_TURNS periods of the slowest line of the case's
    fault (`fault_lines`; healthy and line-less faults: the front wheel's turn, the period of its
    roughness)."""
    f = expected_frequencies(params, spec["speed_kmh"])
    lines = [n for n in fault_lines(spec["fault"]) if f.get(n, 0) > 0] or ["wheel"]
    slow = min(lines, key=lambda n: f[n])
    need = TRANSIENT_S + MIN_TURNS / f[slow]
    if spec["duration_s"] < need:
        return (f"record {spec['duration_s']:g} s holds {(spec['duration_s'] - TRANSIENT_S) * f[slow]:.2f} "
                f"periods of its slowest line {slow} ({f[slow]:.2f} Hz) after the {TRANSIENT_S:g} s "
                f"start, fewer than {MIN_TURNS:g}: needs >= {need:.2f} s")
    return None




def run_dataset_case(spec):
    """Run one case; never raises. Returns a dict: key, determinants, spec (without the file
    texts), status, message, signals (float32 4 x n at the bench's sample rate, or None),
    sample_rate_hz, steps, wall_time_s, worker_code_version, rms {channel: m/s^2}, statics
    (scenarios.faults.static_state at the smooth-surface equilibrium), front_spin_rate_rad_s
    (the tach's rate), warnings (one line per validity flag, model/validity.py, and
    record_short), flags (their names), run_point (the speed and load the case ran at),
    unit_draw (the unit's drawn values)."""
    key = case_key(spec)
    public = {k: v for k, v in spec.items() if k not in ("params_text", "bench_text")}
    res = {"key": key, "determinants": determinants(spec), "spec": public, "status": "error",
           "message": "", "signals": None, "sample_rate_hz": None, "diverged_at_s": None,
           "steps": None, "sim_wall_time_s": None, "worker_code_version": None,
           "warnings": [], "flags": [],
           "pid": os.getpid(), "host": socket.gethostname(), "started_unix": time.time()}
    w0 = time.perf_counter()
    with _CASE_LOCK, contextlib.redirect_stdout(io.StringIO()):
        _log_run(key)
        solver = None
        try:
            from model import solver
            from model.monitoring.bench import CHANNELS, sensor_channels
            res["worker_code_version"] = dataset_code_version()
            params = _from_text("params", spec["params_text"], spec["params_sha256"])
            bench = _from_text("bench", spec["bench_text"], spec["bench_sha256"])
            model = case_model(spec, params, bench)
            result = model.simulate(spec["duration_s"], atol=solver.BENCH_ATOL,
                                    step_safety=solver.BENCH_STEP_SAFETY,
                                    f_out=bench.model_rate_hz)
            warnings = list(result["warnings"])
            short = short_record(spec, params)
            if short:
                warnings.append(f"record_short: {short}")
            ch = sensor_channels(result, bench, case_streams(spec)[1], spec["noise_density"],
                                 unit=model.case_draw)
            n = int(round(spec["duration_s"] * bench.sample_rate_hz))
            sig = np.ascontiguousarray(ch[:, :n], dtype=np.float32)
            if sig.shape[1] != n or not np.all(np.isfinite(sig)):
                raise RuntimeError(f"sensor channels have shape {sig.shape} (expected 4 x {n}) "
                                   "or non-finite values")
            st = result["stats"]
            from model.validity import FLAGS
            res.update(statics=getattr(model, "static_forces", None),
                       front_spin_rate_rad_s=float(model.spin_rate[0]))
            res.update(status="ok", signals=sig, sample_rate_hz=bench.sample_rate_hz,
                       warnings=warnings,
                       flags=[n for n in FLAGS if any(w.startswith(n + ":") for w in warnings)],
                       run_point={"speed_kmh": model.run_point[0], "load_t": model.run_point[1]},
                       unit_draw=model.case_draw.values,
                       steps=st["steps"], sim_wall_time_s=st["wall_time_s"],
                       rms={c: float(np.std(s.astype(float))) for c, s in zip(CHANNELS, sig)})
        except Exception as err:  # noqa: BLE001 - a failing case is a result, not a crash
            record_failure(res, err, solver)
    res["wall_time_s"] = time.perf_counter() - w0
    return res


def default_params():
    return default_params_file()
