"""The health estimate (model/monitoring/health.py, scenarios/identify.py) on synthetic data with known
answers, without running the model:

* the posterior against an independent computation with scipy.stats.t;
* a library of synthetic feature populations (healthy units with a known scatter, two faults
  whose mean moves linearly with severity), scored on units drawn independently of it: healthy
  called "none", the faults' type and location, the 90 % severity interval's coverage;
* the command end to end: a library from synthetic axle-box signals (order lines of wheel and
  rollers in noise; an outer-race spall as impacts at BPFO with 1 % slip ringing a 1.5 kHz box
  resonance), a recording of a seed not in the library written as CSV and TDMS, health.json's
  keys and answer; the refusals (a library run as the recording, no speed, bad options)."""
import json
import math
import shutil

import numpy as np
import pytest

from model.monitoring import health

pd = pytest.importorskip("pandas")
ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
PARAMS = ROOT / "scenarios" / "designs" / "y21_boglab_rollers.toml"


def _table(rng, n_units=20, sevs=(0.5, 1.0), runs=5, d=8, sd=1.0):
    """Synthetic library: healthy units N(0, sd^2) per feature; fault A@1L shifts features 0, 1
    by 6 s dB, fault B@2R features 4, 5 by -5 s dB (s the severity)."""
    rows = []
    shift = {("A", "1L"): np.r_[6, 6, 0, 0, 0, 0, 0, 0][:d],
             ("B", "2R"): np.r_[0, 0, 0, 0, -5, -5, 0, 0][:d]}
    for u in range(n_units):
        rows.append({"fault": "none", "location": "-", "severity": 0.0, "unit": f"u{u}",
                     **{f"f{j}": v for j, v in enumerate(rng.normal(0, sd, d))}})
    for (name, loc), dv in shift.items():
        for s in sevs:
            for r in range(runs):
                x = rng.normal(0, sd, d) + dv * s
                rows.append({"fault": name, "location": loc, "severity": s,
                             "unit": f"f{r}", **{f"f{j}": v for j, v in enumerate(x)}})
    df = pd.DataFrame(rows)
    df["speed_kmh"], df["load_t"] = 50.0, 10.0
    return health.Library.from_table(df), shift


def test_posterior_against_scipy_t(monkeypatch):
    """Two features, "none" and one fault at library severity 1 (grid 0.75 .. 1.5): the
    probabilities are the flat-prior mixture of Student-t likelihoods computed with
    scipy.stats.t."""
    from scipy import stats
    monkeypatch.setattr(health, "TEMPER", 1.0)
    monkeypatch.setattr(health, "LIKELIHOOD", "independent")
    rng = np.random.default_rng(5)
    lib, _ = _table(rng, n_units=6, sevs=(1.0,), runs=4, d=2)
    keep = np.isin(lib.labels["fault"].astype(str), ["none", "A"])
    lib = health.Library(lib.X[keep], lib.names, {k: v[keep] for k, v in lib.labels.items()}, {})
    x = np.array([3.0, 2.5])
    r = health.posterior(x, lib, 50.0, 10.0)
    H = lib.X[lib.labels["fault"] == "none"]
    F = lib.X[lib.labels["fault"] == "A"]
    sd = np.maximum(H.std(axis=0, ddof=1), health.SIGMA_FLOOR_DB)
    nu = max(H.shape[0] - 1, 3)

    def lik(mu, n):
        scale = sd * math.sqrt(1 + 1 / n)
        return np.exp(stats.t.logpdf((x - mu) / scale, nu).sum() - np.log(scale).sum())
    p_none = lik(H.mean(axis=0), H.shape[0])
    grid = np.linspace(health.GRID_START, 1.0 + health.EXTRAPOLATE, health.SEVERITY_GRID)
    mus = [H.mean(axis=0) + g * (F.mean(axis=0) - H.mean(axis=0)) for g in grid]
    p_a = np.mean([lik(m, 4) for m in mus])
    assert r["probabilities"]["none"] == pytest.approx(p_none / (p_none + p_a), rel=1e-9)
    assert sum(r["probabilities"].values()) == pytest.approx(1.0, abs=1e-12)


def test_blind_synthetic_populations():
    """Units drawn apart from the library, "none" weighted by the calibration (healthy units left
    out one at a time, health.FALSE_ALARM = 5 %, the rank bound: the largest of 20, expected
    20/21 = 95.2 % called none): >= 90 % of 400 healthy draws called none (the bound from 20 units
    is itself uncertain by a few per cent) and not fewer than with the flat prior; >= 90 % of
    faults at severity 0.75 (between
    the library's 0.5 and 1) right in type and location, and the 90 % interval holding the true
    severity in >= 80 % of them; the flat prior calls more healthy draws faulty."""
    lib, shift = _table(np.random.default_rng(1))
    cal = health.calibrate(lib)["50@10"]
    assert cal["left_out_by"] == "unit" and cal["healthy_runs"] == 20
    prior = {"none": math.exp(cal["none_log_weight"])}
    rng = np.random.default_rng(2)                  # other units than the library's
    draws = [rng.normal(0, 1, 8) for _ in range(400)]
    ok_h = sum(health.posterior(x, lib, 50, 10, prior)["fault"] == "none" for x in draws)
    ok_flat = sum(health.posterior(x, lib, 50, 10)["fault"] == "none" for x in draws)
    assert cal["expected_false_alarm"] == pytest.approx(1 / 21)
    assert ok_h >= 0.9 * 400 and ok_h >= ok_flat
    right = cover = n = 0
    for (name, loc), dv in shift.items():
        for _ in range(50):
            s = 0.75
            r = health.posterior(rng.normal(0, 1, 8) + dv * s, lib, 50, 10, prior)
            n += 1
            right += (r["fault"], r["location"]) == (name, loc)
            cover += r["severity_interval"][0] <= s <= r["severity_interval"][1]
            assert sum(r["probabilities"].values()) == pytest.approx(1.0)
    assert right >= 0.9 * n
    assert 0.8 * n <= cover


# --- the command, on synthetic signals --------------------------------------------------------
FS = 5120.0
V = 50.0


def _signals(seed, fault=None, severity=0.0, duration=1.0):
    from model.monitoring.faults import expected_frequencies
    from model.parameters import load_parameters
    p = load_parameters(PARAMS)
    fr = expected_frequencies(p, V)
    rng = np.random.default_rng(seed)
    t = np.arange(int(FS * duration)) / FS
    x = 0.3 * rng.standard_normal((4, t.size))
    for f0, ks in ((fr["wheel"], range(7, 60)), (fr["roller"], range(3, 25))):
        for k in ks:
            x += (rng.uniform(0.2, 1.0, (4, 1))
                  * np.sin(2 * math.pi * k * f0 * t + rng.uniform(0, 2 * math.pi, (4, 1))))
    if fault == "outer_race":
        w = 2 * math.pi * 1500.0
        h = np.exp(-0.05 * w * t[:400]) * np.sin(w * t[:400])
        imp = np.zeros(t.size)
        tk = np.cumsum(rng.normal(1, 0.01, 200) / fr["BPFO"])
        tk = tk[tk < duration]
        imp[(tk * FS).astype(int)] = 1.0
        ring = np.convolve(imp, h)[:t.size]
        x += np.array([4.0, 1.0, 0.5, 0.3])[:, None] * severity * ring
    return x


@pytest.fixture(scope="module")
def synthetic_library(tmp_path_factory):
    """LIB/features.csv, library.json, params.toml of synthetic runs at 50 km/h, 10 t: 8 healthy
    seeds, outer_race@1L at 1 and 2 mm with 3 seeds each (seeds 100-..., none reused below)."""
    import hashlib
    from model.monitoring.faults import expected_frequencies
    from model.parameters import load_parameters
    from scenarios.common.store import atomic_write
    lib = tmp_path_factory.mktemp("lib")
    fr = expected_frequencies(load_parameters(PARAMS), V)
    rows, runs = [], []
    cases = [("none", "-", 0.0, 100 + i) for i in range(8)] + \
            [("outer_race", "1L", s, 200 + 10 * i + int(s)) for s in (1.0, 2.0) for i in range(3)]
    for i, (f, loc, s, seed) in enumerate(cases):
        sig = _signals(seed, f, s).astype(np.float32)
        runs.append(sig)
        x = health.features(sig.astype(float), FS, fr)
        rows.append({"case": i, "fault": f, "location": loc, "severity": s,
                     "severity_unit": "mm" if s else "-", "speed_kmh": V, "load_t": 10.0,
                     "seed": seed, "signal_sha256": hashlib.sha256(sig.tobytes()).hexdigest(),
                     **dict(zip(health.feature_names(), x))})
    atomic_write(lib / "features.csv", pd.DataFrame(rows).to_csv(index=False))
    atomic_write(lib / "library.json", json.dumps({"sample_rate_hz": FS,
                                                   "features": health.feature_names()}))
    shutil.copyfile(PARAMS, lib / "params.toml")
    return lib, runs


def _csv(path, sig):
    cols = dict(zip(("ab1L", "ab1R", "ab2L", "ab2R"), sig))
    pd.DataFrame({"time_s": np.arange(sig.shape[1]) / FS, **cols}).to_csv(path, index=False)


def test_identify_command_end_to_end(synthetic_library, tmp_path, capsys):
    from scenarios.identify import main
    lib, _ = synthetic_library
    rec = tmp_path / "spall.csv"
    _csv(rec, _signals(7, "outer_race", 1.5))
    out = tmp_path / "out"
    assert main(["--recording", str(rec), "--load", "10", "--library", str(lib),
                 "--out", str(out), "--quiet"]) == 0
    h = json.loads((out / "health.json").read_text())
    for k in ("fault", "location", "severity", "severity_interval", "probabilities",
              "parameters", "operating_point", "warnings"):
        assert k in h
    assert (h["fault"], h["location"]) == ("outer_race", "1L")
    assert h["severity_interval"][0] <= 1.5 <= h["severity_interval"][1]
    assert sum(h["probabilities"].values()) == pytest.approx(1.0)
    assert h["operating_point"]["method"] == "orders"
    assert h["operating_point"]["speed_kmh"] == pytest.approx(V, abs=0.1)
    assert (out / "fig_severity.png").stat().st_size > 0 and (out / "health.md").exists()


def test_identify_healthy_tdms_with_given_speed(synthetic_library, tmp_path):
    nptdms = pytest.importorskip("nptdms")
    from scenarios.identify import main
    lib, _ = synthetic_library
    sig = _signals(8)
    f = tmp_path / "healthy.tdms"
    with nptdms.TdmsWriter(str(f)) as w:
        w.write_segment([nptdms.ChannelObject("g", c, sig[i], properties={"wf_increment": 1 / FS})
                         for i, c in enumerate(("ab1L", "ab1R", "ab2L", "ab2R"))])
    out = tmp_path / "out"
    assert main(["--recording", str(f), "--load", "10", "--speed", "50", "--library", str(lib),
                 "--out", str(out), "--quiet"]) == 0
    h = json.loads((out / "health.json").read_text())
    assert h["fault"] == "none" and h["probabilities"]["none"] > 0.5
    assert h["operating_point"]["method"] == "given (--speed)"
    assert any("seeds" in w for w in h["warnings"])     # no unit column: said so


def test_identify_refusals(synthetic_library, tmp_path, capsys):
    from scenarios.identify import main
    lib, runs = synthetic_library
    own = tmp_path / "own.csv"
    _csv(own, runs[0].astype(float))
    out = tmp_path / "o"
    assert main(["--recording", str(own), "--load", "10", "--library", str(lib),
                 "--out", str(out), "--quiet"]) == 2
    assert "one of the library's own runs" in capsys.readouterr().err
    noise = tmp_path / "noise.csv"
    _csv(noise, np.random.default_rng(3).standard_normal((4, 5120)))
    assert main(["--recording", str(noise), "--load", "10", "--library", str(lib),
                 "--out", str(out), "--quiet"]) == 2
    assert "--speed: not given" in capsys.readouterr().err
    assert main(["--recording", str(noise), "--library", str(lib), "--out", str(out)]) == 2
    assert "--load: needed" in capsys.readouterr().err
    assert main(["--recording", str(noise), "--load", "10", "--speed", "50",
                 "--library", str(tmp_path), "--out", str(out)]) == 2
    assert "not a library folder" in capsys.readouterr().err
    assert main(["--recording", str(noise), "--load", "10", "--speed", "60",
                 "--library", str(lib), "--out", str(out)]) == 2
    assert "no operating point within 10% of 60.0 km/h" in capsys.readouterr().err
    bad_map = tmp_path / "map.toml"
    bad_map.write_text('[channels.ab1L]\nunit = "mV"\n')
    assert main(["--recording", str(noise), "--load", "10", "--speed", "50", "--channels",
                 str(bad_map), "--library", str(lib), "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith(f"error: --channels {bad_map}: [channels] must")
    assert not out.exists()


def test_library_table_from_a_dataset_folder(tmp_path):
    """write_library_table on a folder in scenarios.dataset's layout (dataset.nc, index.csv):
    one feature row per ok case with its labels and the sha256 of its float32 samples, which
    the recording guard then recognises; a pending / failed case gets no row."""
    import hashlib
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    from scenarios.identify import load_library, write_library_table
    sig = np.stack([_signals(s, f, sv) for s, f, sv in
                    ((1, None, 0), (2, None, 0), (3, "outer_race", 2.0), (4, None, 0))]
                   ).astype(np.float32)
    sig[3] = np.nan                                             # a case that did not finish
    ds = xr.Dataset({"acceleration": (("case", "channel", "time"), sig, {"units": "m/s^2"})},
                    coords={"case": np.arange(4),
                            "channel": np.array(["ab1L", "ab1R", "ab2L", "ab2R"], dtype=object),
                            "time": np.arange(sig.shape[2]) / FS})
    ds.attrs["sample_rate_hz"] = FS
    ds.to_netcdf(tmp_path / "dataset.nc", engine="h5netcdf")
    pd.DataFrame({"case": range(4), "key": list("abcd"),
                  "fault": ["none", "none", "outer_race", "none"],
                  "location": ["-", "-", "1L", "-"], "severity": [0, 0, 2.0, 0],
                  "severity_unit": ["-", "-", "mm", "-"], "speed_kmh": V, "load_t": 10.0,
                  "seed": [1, 2, 3, 4], "status": ["ok", "ok", "ok", "error"]}
                 ).to_csv(tmp_path / "index.csv", index=False)
    assert write_library_table(tmp_path, PARAMS) == 3
    lib, meta = load_library(tmp_path)
    assert lib.X.shape == (3, len(health.feature_names())) and meta["cases"] == 3
    assert list(lib.labels["fault"]) == ["none", "none", "outer_race"]
    assert lib.labels["signal_sha256"][2] == hashlib.sha256(sig[2].tobytes()).hexdigest()
    from model.monitoring.faults import expected_frequencies
    from model.parameters import load_parameters
    skip = int(round(health.SKIP_S * FS))                     # the twin's start transient
    assert meta["skip_s"] == pytest.approx(health.SKIP_S) and meta["record_s"] == \
        pytest.approx(sig.shape[2] / FS - health.SKIP_S)
    x = health.features(sig[2][:, skip:].astype(float), FS,
                        expected_frequencies(load_parameters(PARAMS), V))
    np.testing.assert_allclose(lib.X[2], x, rtol=1e-9)


def _dataset_folder(path, cases):
    """A folder in scenarios.dataset's layout from synthetic cases [(seed, fault, severity)]."""
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    path.mkdir(parents=True, exist_ok=True)
    sig = np.stack([_signals(s, f, sv) for s, f, sv in cases]).astype(np.float32)
    ds = xr.Dataset({"acceleration": (("case", "channel", "time"), sig, {"units": "m/s^2"})},
                    coords={"case": np.arange(len(cases)),
                            "channel": np.array(["ab1L", "ab1R", "ab2L", "ab2R"], dtype=object),
                            "time": np.arange(sig.shape[2]) / FS})
    ds.attrs["sample_rate_hz"] = FS
    ds.to_netcdf(path / "dataset.nc", engine="h5netcdf")
    pd.DataFrame({"case": range(len(cases)), "key": [f"k{i}" for i in range(len(cases))],
                  "fault": [f or "none" for _, f, _ in cases],
                  "location": ["1L" if f else "-" for _, f, _ in cases],
                  "severity": [sv for _, _, sv in cases], "speed_kmh": V, "load_t": 10.0,
                  "seed": [s for s, _, _ in cases], "status": "ok"}
                 ).to_csv(path / "index.csv", index=False)
    return path


def test_blind_score_command(synthetic_library, tmp_path, capsys):
    """--score: each case identified from its signals, scored with the labels; a dataset sharing
    a seed with the library is refused."""
    from scenarios.identify import main
    lib, _ = synthetic_library
    d = _dataset_folder(tmp_path / "blind", [(11, None, 0.0), (12, None, 0.0),
                                             (13, "outer_race", 1.5), (14, "outer_race", 1.5)])
    out = tmp_path / "score"
    assert main(["--score", str(d), "--library", str(lib), "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "blind.json").read_text())["summary"]
    assert s["independent_by"] == "seed" and s["cases"] == 4
    assert s["healthy_called_none"] == [2, 2]
    assert s["faulty_type_and_location_right"] == [2, 2]
    lo, hi = s["healthy_called_none_ci95"]
    assert lo == pytest.approx(0.158114, abs=1e-5) and hi == 1.0   # exact (0.025)^(1/2)
    assert "| outer_race | 1.5 | 50 | 2/2 |" in (out / "blind.md").read_text()
    groups = {g["group"]: g for g in s["groups"]}
    assert (groups["healthy called none"]["right"], groups["healthy called none"]["n"]) == (2, 2)
    g = groups["spalls >= 1 mm: type and location"]
    assert (g["right"], g["n"], g["rate"]) == (2, 2, 1.0)
    assert groups["loose box >= 0.7: type and location"]["n"] == 0
    leak = _dataset_folder(tmp_path / "leak", [(100, None, 0.0)])
    assert main(["--score", str(leak), "--library", str(lib), "--out", str(tmp_path / "x"),
                 "--quiet"]) == 2
    assert "seed(s) 100 are also in the library" in capsys.readouterr().err


def test_features_against_analytic_levels():
    """Band power of a sine A sin(2 pi f t) in its band: A^2 / 2 (10 log10, dB); white noise of
    variance s^2 at rate fs: s^2 (hi - lo) / (fs / 2) in a band, and its band-passed kurtosis 3
    (Gaussian: 4.77 dB); the outer race's envelope lines (BPFO and harmonics) of an impulse train
    at BPFO ringing a 1.5 kHz resonance stand far above those of noise and above the other
    faults' line sets, in both envelope bands, and its kurtosis far above 3; the wheel order
    level of a comb at the wheel orders far above that of noise."""
    fr = {"wheel": 4.8, "roller": 12.6, "shaft": 4.8, "FTF": 2.09, "BPFO": 41.7,
          "2xBPFO": 83.4, "3xBPFO": 125.1, "BPFI": 54.4, "BPFI-shaft": 49.6, "BPFI+shaft": 59.2,
          "2xBSF": 35.4, "2xBSF-FTF": 33.3, "2xBSF+FTF": 37.5}
    t = np.arange(4 * 5120) / FS
    A = 2.0
    f = health.channel_features(A * np.sin(2 * np.pi * 150.0 * t), FS, fr)
    names = [n.split(":", 1)[1] for n in health.feature_names()[:len(f)]]
    assert f[names.index("band:80-160")] == pytest.approx(10 * math.log10(A * A / 2), abs=0.05)
    rng = np.random.default_rng(0)
    noise = rng.standard_normal(t.size)
    fn = health.channel_features(noise, FS, fr)
    expect = 10 * math.log10((640 - 320) / (FS / 2))
    assert fn[names.index("band:320-640")] == pytest.approx(expect, abs=0.3)
    assert fn[names.index("kurt:1000-2000")] == pytest.approx(10 * math.log10(3.0), abs=0.3)
    w = 2 * math.pi * 1500.0
    h = np.exp(-0.05 * w * t[:400]) * np.sin(w * t[:400])
    imp = np.zeros(t.size)
    imp[(np.arange(0, 4, 1 / fr["BPFO"]) * FS).astype(int)] = 1.0
    fi = health.channel_features(np.convolve(imp, h)[:t.size] * 5 + noise, FS, fr)
    for band in ("500-2000", "1500-2040"):
        outer = names.index(f"env{band}:outer")
        assert fi[outer] > fn[outer] + 10
        assert fi[outer] > fi[names.index(f"env{band}:inner")] + 5
        assert fi[outer] > fi[names.index(f"env{band}:roller")] + 5
    assert fi[names.index("kurt:1000-2000")] > 10 * math.log10(3.0) + 3
    comb = sum(np.sin(2 * np.pi * k * fr["wheel"] * t) for k in range(1, 11))
    fc = health.channel_features(comb + 0.1 * noise, FS, fr)
    assert fc[names.index("order:wheel")] > fn[names.index("order:wheel")] + 20


def test_recording_windows_match_the_library_records():
    """A recording longer than the library's records: its features are the mean (dB) over
    windows of the library's record length after the library's skipped start."""
    from scenarios.identify import window_features
    from model.monitoring.recordings import Recording
    fr = {"wheel": 4.8, "roller": 12.6, "shaft": 4.8, "BPFO": 41.7, "BPFI": 54.4, "2xBSF": 35.4}
    x = np.random.default_rng(9).standard_normal((4, int(1.7 * FS)))
    warn = []
    f, n = window_features(Recording(x, FS, "synthetic"), {"skip_s": 0.2, "record_s": 0.5},
                           fr, warn)
    s, L = int(0.2 * FS), int(0.5 * FS)
    ref = np.mean([health.features(x[:, s + i * L:s + (i + 1) * L], FS, fr) for i in range(3)],
                  axis=0)
    assert n == 3 and not warn
    np.testing.assert_allclose(f, ref, rtol=1e-12)
    f, n = window_features(Recording(x[:, :int(0.5 * FS)], FS, "s"),
                           {"skip_s": 0.2, "record_s": 0.5}, fr, warn)
    assert n == 1 and "shorter than the library's records" in warn[0]


def test_recording_windows_keep_an_undefined_feature_undefined(monkeypatch):
    """A feature undefined (NaN) in every window stays NaN, without a numpy warning; one
    defined in some windows is their mean."""
    import warnings
    from scenarios.identify import window_features
    from model.monitoring.recordings import Recording
    calls = iter([np.array([np.nan, 1.0, np.nan]), np.array([np.nan, 3.0, 5.0])])
    monkeypatch.setattr(health, "features", lambda *a: next(calls))
    x = np.zeros((4, 1000))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f, n = window_features(Recording(x, 1000.0, "s"), {"skip_s": 0.0, "record_s": 0.5},
                               {}, [])
    assert n == 2 and np.isnan(f[0]) and f[1] == 2.0 and f[2] == 5.0


def test_shipped_blind_test_shares_no_unit_or_seed_with_the_libraries():
    """The blind test's recordings (scenarios/designs/blind_test.toml) come from bogie units and
    seeds that no shipped library design contains; every case of the libraries and the test is a
    fleet unit (units given), so the healthy scatter is a fleet's; and --score's own guard refuses
    the pairing if they overlapped (checked here on the designs, before anything runs)."""
    from pathlib import Path
    from scenarios.dataset import expand_design, load_design
    designs = Path(__file__).resolve().parents[1] / "scenarios" / "designs"

    def units_and_seeds(name):
        specs, _ = expand_design(load_design(designs / name))
        return {str(s["unit"]) for s in specs}, {int(s["seed"]) for s in specs}

    test_units, test_seeds = units_and_seeds("blind_test.toml")
    assert len(test_units) >= 6
    for lib in ("library_50kmh.toml", "library_full.toml", "library_fleet32.toml"):
        lib_units, lib_seeds = units_and_seeds(lib)
        assert len(lib_units) >= 12, lib
        assert not lib_units & test_units, lib
        assert not lib_seeds & test_seeds, lib


def test_fleet_scatter_is_one_recording_of_an_unseen_unit():
    """Healthy runs of 400 units x 2 seeds with a unit effect N(0, 1.5^2) and a seed effect
    N(0, 1^2): the scatter a single recording of a new unit has is sqrt(1.5^2 + 1^2) = 1.80
    (not the unit means' sqrt(1.5^2 + 1/2) = 1.66); degrees of freedom from the units."""
    rng = np.random.default_rng(11)
    units = np.repeat(np.arange(400), 2)
    X = (rng.normal(0, 1.5, (400, 3))[units] + rng.normal(0, 1.0, (800, 3)))
    sd, n, kind = health._scatter(X, units.astype(str))
    assert kind == "units" and n == 400
    assert np.allclose(sd, math.hypot(1.5, 1.0), rtol=0.06)
    assert not np.allclose(sd, math.sqrt(1.5 ** 2 + 0.5), rtol=0.03)


def test_multivariate_posterior_against_scipy_multivariate_t():
    """With the joint likelihood (health.LIKELIHOOD = "multivariate", >= 10 healthy runs): the
    probabilities of "none" and one fault at library severity 1 are the flat-prior mixture of
    scipy.stats.multivariate_t densities with the fleet's scatter and the Ledoit-Wolf shrunk
    correlation (shape S (1 + 1/n) for a mean from n runs, nu = units - 1)."""
    from scipy import stats
    rng = np.random.default_rng(7)
    lib, _ = _table(rng, n_units=14, sevs=(1.0,), runs=4, d=3)
    keep = np.isin(lib.labels["fault"].astype(str), ["none", "A"])
    lib = health.Library(lib.X[keep], lib.names, {k: v[keep] for k, v in lib.labels.items()}, {})
    x = np.array([2.0, 3.0, 0.5])
    r = health.posterior(x, lib, 50.0, 10.0)
    H = lib.X[lib.labels["fault"] == "none"]
    F = lib.X[lib.labels["fault"] == "A"]
    sd = np.maximum(H.std(axis=0, ddof=1), health.SIGMA_FLOOR_DB)   # one run per unit
    Rs, a = health._shrunk_correlation(H)
    assert 0.0 <= a <= 1.0 and np.allclose(np.diag(Rs), 1.0)
    S = Rs * np.outer(sd, sd)
    nu = H.shape[0] - 1

    def lik(mu, n):
        return stats.multivariate_t(loc=mu, shape=S * (1 + 1 / n), df=nu).pdf(x)
    p_none = lik(H.mean(axis=0), H.shape[0])
    grid = np.linspace(health.GRID_START, 1.0 + health.EXTRAPOLATE, health.SEVERITY_GRID)
    p_a = np.mean([lik(H.mean(axis=0) + g * (F.mean(axis=0) - H.mean(axis=0)), 4) for g in grid])
    assert r["probabilities"]["none"] == pytest.approx(p_none / (p_none + p_a), rel=1e-9)


def test_shrinkage_vanishes_with_many_runs_and_grows_with_few():
    """Ledoit-Wolf towards the identity on standardised runs of a known correlation 0.6: with
    20,000 runs the shrunk matrix is the true one within 0.02 and the intensity near 0; with 8
    runs of 30 features the intensity is large (the sample correlation is noise)."""
    rng = np.random.default_rng(0)
    C = np.full((3, 3), 0.6) + 0.4 * np.eye(3)
    X = rng.multivariate_normal(np.zeros(3), C, 20000)
    Rs, a = health._shrunk_correlation(X)
    assert a < 0.01 and np.allclose(Rs, C, atol=0.02)
    _, a_few = health._shrunk_correlation(rng.standard_normal((8, 30)))
    assert a_few > 0.5



def _carrier_library(rng, shift, n_units=12, sd_b=2.0, sd_w=0.3):
    """Healthy units with offsets N(0, sd_b^2) and 2 runs each (N(0, sd_w^2)); fault A@1L at
    severity 1 on the units u0 and u1 (their offsets plus the shift); returns (library, offsets)."""
    rows = []
    off = {f"u{u}": rng.normal(0, sd_b, shift.size) for u in range(n_units)}
    for u, o in off.items():
        for _s in range(2):
            rows.append({"fault": "none", "location": "-", "severity": 0.0, "unit": u,
                         **{f"f{j}": v for j, v in enumerate(o + rng.normal(0, sd_w, o.size))}})
    for u in ("u0", "u1"):
        x = off[u] + shift + rng.normal(0, sd_w, shift.size)
        rows.append({"fault": "A", "location": "1L", "severity": 1.0, "unit": u,
                     **{f"f{j}": v for j, v in enumerate(x)}})
    df = pd.DataFrame(rows)
    df["speed_kmh"], df["load_t"] = 50.0, 10.0
    return health.Library.from_table(df), off


def test_fault_signature_paired_by_unit_removes_the_carrier_units_offsets(monkeypatch):
    """A fault carried by two library units with large unit offsets (between-unit sd 2 dB,
    within-unit 0.3 dB): a recording that is exactly the fault's true signature on the fleet's
    mean unit (fleet mean + shift) is read back at severity 1 with the signature predicted within
    the within-unit noise when each faulty run is taken relative to its own unit's healthy runs;
    the raw means of the faulty runs carry the two units' offsets (expected RMS error
    2 / sqrt(2) = 1.4 dB). Over 30 random libraries."""
    shift = np.r_[4.0, 4.0, 0.0]
    err = {True: [], False: []}
    for seed in range(30):
        lib, off = _carrier_library(np.random.default_rng(100 + seed), shift)
        H = lib.X[lib.labels["fault"] == "none"]
        x = H.mean(axis=0) + shift
        for flag in (True, False):
            monkeypatch.setattr(health, "PAIRED_SIGNATURES", flag)
            r = health.posterior(x, lib, 50.0, 10.0)
            assert r["paired_fault_runs"] == (2 if flag else 0)
            assert r["fault"] == "A"
            err[flag].append(float(np.sqrt(np.mean((r["predicted"] - x) ** 2))))
    assert np.mean(err[True]) < 0.3 < 0.8 < np.mean(err[False])


def test_severity_temper_widens_a_gaussian_posterior_by_its_square_root():
    """A Gaussian severity posterior N(1, 0.1^2) on a fine grid: the 90 % interval is
    1 +- 1.645 x 0.1; tempered by T it is that of N(1, T 0.1^2), 1 +- 1.645 x 0.1 sqrt(T)."""
    from scipy import stats
    grid = np.linspace(-2.0, 4.0, 60001)
    p = np.exp(-0.5 * ((grid - 1.0) / 0.1) ** 2)
    for T in (1.0, 4.0, 9.0):
        lo, med, hi = health.severity_quantiles(grid, p / p.sum(), T)
        z = stats.norm.ppf(0.95) * 0.1 * math.sqrt(T)
        assert (lo, med, hi) == pytest.approx((1 - z, 1.0, 1 + z), abs=2e-4)


def test_calibrated_severity_interval_covers_unseen_units():
    """A fault whose change differs from unit to unit (the shift per unit of severity drawn
    N(6, 2^2) dB on 30 features, 10 carrier units at severities 0.5, 1, 1.5, 2) and a seed
    scatter of 0.5 dB: untempered, the severity posterior of a unit the library has not seen is
    too narrow (its 90 % interval holds the truth in far fewer than 90 % of new units); with the
    temperature calibrated on the library alone (leave one unit out) the interval holds it in
    80-97 % of 200 new units' recordings."""
    rng = np.random.default_rng(21)
    d, sevs = 30, (0.5, 1.0, 1.5, 2.0)

    def unit_rows(u, fault):
        off = rng.normal(0, 1.0, d)
        slope = rng.normal(6.0, 2.0, d)
        rows = [{"fault": "none", "location": "-", "severity": 0.0, "unit": u,
                 **{f"f{j}": v for j, v in enumerate(off + rng.normal(0, 0.5, d))}}
                for _ in range(2)]
        if fault:
            rows += [{"fault": "A", "location": "1L", "severity": s, "unit": u,
                      **{f"f{j}": v for j, v in enumerate(off + slope * s
                                                         + rng.normal(0, 0.5, d))}}
                     for s in sevs]
        return rows
    rows = [r for u in range(10) for r in unit_rows(f"c{u}", True)]
    rows += [r for u in range(10) for r in unit_rows(f"h{u}", False)]
    df = pd.DataFrame(rows)
    df["speed_kmh"], df["load_t"] = 50.0, 10.0
    lib = health.Library.from_table(df)
    cal = health.calibrate_severity(lib)["A"]
    T = cal["severity_temper"]
    assert T > 1 and cal["coverage"] >= 0.9 > cal["coverage_untempered"]
    hit = {1.0: 0, T: 0}
    for _ in range(200):
        s = rng.uniform(0.5, 2.0)
        x = rng.normal(0, 1.0, d) + rng.normal(6.0, 2.0, d) * s + rng.normal(0, 0.5, d)
        for t in hit:
            r = health.posterior(x, lib, 50.0, 10.0, {"none": 1e-12}, None, {"A": t})
            hit[t] += r["severity_interval"][0] <= s <= r["severity_interval"][1]
    assert hit[1.0] < 0.85 * 200
    assert 0.8 * 200 <= hit[T] <= 0.97 * 200
