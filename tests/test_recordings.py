"""Recordings in (model/monitoring/recordings.py): each format written by its own library's writer reads
back to the same samples; the map file's units and sensitivities; the checks (uniform time,
NaN, clipping, length, missing channels) each give one line naming the file; resampling against
scipy's own polyphase result; the speed from the tach and from the orders
(model/monitoring/operating_point.py) on synthetic signals of known speed."""
import math

import numpy as np
import pytest

from model.monitoring.recordings import (CHANNELS, G, RecordingError, clipped_run, load_map,
                                  read_recording)

pd = pytest.importorskip("pandas")
FS = 5120.0
N = 2048


def _case(seed=0):
    """A dataset-like case: four channels of band-limited noise plus lines, float32 as the
    dataset stores them."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) / FS
    x = rng.standard_normal((4, N)) * 3.0
    x += 5.0 * np.sin(2 * np.pi * 41.7 * t)[None, :] * np.arange(1, 5)[:, None]
    return x.astype(np.float32)


def _write_map(tmp_path, body, name="map.toml"):
    p = tmp_path / name
    p.write_text(body)
    return p


def _map_all(unit="m/s^2", extra="", names=CHANNELS):
    return "".join(f'[channels.{b}]\nname = "{n}"\nunit = "{unit}"\n{extra}\n'
                   for b, n in zip(CHANNELS, names))


def test_netcdf_case_round_trip(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    sig = np.stack([_case(1), _case(2), _case(3)])
    ds = xr.Dataset({"acceleration": (("case", "channel", "time"), sig, {"units": "m/s^2"}),
                     "fault": ("case", np.array(["none", "outer_race", "none"], dtype=object))},
                    coords={"case": np.arange(3), "channel": np.array(CHANNELS, dtype=object),
                            "time": np.arange(N) / FS})
    ds.attrs["sample_rate_hz"] = FS
    f = tmp_path / "dataset.nc"
    ds.to_netcdf(f, engine="h5netcdf")
    rec = read_recording(f, case=1)
    assert rec.rate_hz == FS and rec.tach is None
    np.testing.assert_array_equal(rec.signals, sig[1].astype(float))
    with pytest.raises(RecordingError, match="choose one with --case"):
        read_recording(f)
    with pytest.raises(RecordingError, match=r"--case 3: allowed 0 \.\. 2"):
        read_recording(f, case=3)


def test_csv_round_trip_pandas_writer(tmp_path):
    sig = _case()
    df = pd.DataFrame({"time_s": np.arange(N) / FS, **dict(zip(CHANNELS, sig))})
    f = tmp_path / "rec.csv"
    df.to_csv(f, index=False)
    rec = read_recording(f)
    assert rec.rate_hz == pytest.approx(FS, rel=1e-9)
    # pandas writes the float32 samples' shortest repr: the same float32 values come back
    np.testing.assert_array_equal(rec.signals.astype(np.float32), sig)


def test_csv_with_map_units_and_sensitivity(tmp_path):
    sig = _case().astype(float)
    sens = 10.2                                  # mV/g
    cols = {"AI0": sig[0] / G, "AI1": sig[1] / G * sens, "AI2": -sig[2],
            "AI3": sig[3] / G * sens / 1000}
    pd.DataFrame({"time_s": np.arange(N) / FS, **cols}).to_csv(tmp_path / "r.csv", index=False)
    m = _write_map(tmp_path, '[channels.ab1L]\nname = "AI0"\nunit = "g"\n'
                   f'[channels.ab1R]\nname = "AI1"\nunit = "mV"\nsensitivity = {sens}\n'
                   'sensitivity_unit = "mV/g"\n'
                   '[channels.ab2L]\nname = "AI2"\ndirection = "-z"\n'
                   f'[channels.ab2R]\nname = "AI3"\nunit = "V"\nsensitivity = {sens}\n'
                   'sensitivity_unit = "mV/g"\n')
    rec = read_recording(tmp_path / "r.csv", channel_map=m)
    np.testing.assert_allclose(rec.signals, sig, rtol=1e-12, atol=1e-12)


def test_wav_round_trip_pcm_and_float(tmp_path):
    from scipy.io import wavfile
    sig = _case().astype(float)
    full = 200.0                                 # m/s^2 at digital full scale
    for dtype, bits in ((np.int16, 16), (np.int32, 32), (np.float32, None)):
        if bits:
            q = np.round(sig / full * (2 ** (bits - 1) - 1)).astype(dtype)
            expect = q.astype(float) / 2 ** (bits - 1) * full
        else:
            q = (sig / full).astype(np.float32)
            expect = q.astype(float) * full
        f = tmp_path / f"r{bits}.wav"
        wavfile.write(f, int(FS), q.T)
        m = _write_map(tmp_path, _map_all(extra=f"full_scale = {full}", names="0123"))
        rec = read_recording(f, channel_map=m)
        np.testing.assert_allclose(rec.signals, expect, rtol=0, atol=1e-12 * full)
        assert np.max(np.abs(rec.signals - sig)) <= (full / 2 ** 15 if bits == 16 else 1e-3)
    with pytest.raises(RecordingError, match="WAV file has neither channel names nor a scale"):
        read_recording(tmp_path / "r16.wav")


def test_uff58_round_trip_pyuff_writer(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    sig = _case()
    f = tmp_path / "rec.uff"
    u = pyuff.UFF(str(f))
    # ASCII 58, real double precision (ord_data_type 4, 12 digits): the float32 samples exactly
    sets = [pyuff.prepare_58(binary=0, id1=ch, func_type=1, rsp_node=i + 1, rsp_dir=3,
                             ref_node=0, ref_dir=0, abscissa_spacing=1, abscissa_min=0.0,
                             abscissa_inc=1.0 / FS, abscissa_spec_data_type=17,
                             ordinate_spec_data_type=12, orddenom_spec_data_type=0,
                             z_axis_spec_data_type=0, ordinate_axis_units_lab="m/s^2",
                             data=sig[i].astype(float), x=np.arange(N) / FS, ord_data_type=4,
                             num_pts=N)
            for i, ch in enumerate(CHANNELS)]
    u.write_sets(sets, mode="overwrite")
    rec = read_recording(f)
    assert rec.rate_hz == pytest.approx(FS, rel=1e-6)
    np.testing.assert_array_equal(rec.signals.astype(np.float32), sig)


def test_tdms_round_trip_nptdms_writer(tmp_path):
    nptdms = pytest.importorskip("nptdms")
    sig = _case()
    f = tmp_path / "rec.tdms"
    with nptdms.TdmsWriter(str(f)) as w:
        w.write_segment([nptdms.ChannelObject("boxes", ch, sig[i],
                                              properties={"wf_increment": 1.0 / FS,
                                                          "unit_string": "m/s^2"})
                         for i, ch in enumerate(CHANNELS)])
    rec = read_recording(f)
    assert rec.rate_hz == pytest.approx(FS, rel=1e-9)
    np.testing.assert_array_equal(rec.signals, sig.astype(float))
    m = _write_map(tmp_path, _map_all(names=[f"boxes/{c}" for c in CHANNELS]))
    np.testing.assert_array_equal(read_recording(f, channel_map=m).signals, sig.astype(float))


def test_resampled_to_the_library_rate(tmp_path):
    from scipy.signal import resample_poly
    sig = np.hstack([_case(1), _case(2)]).astype(float)
    fs = 12800.0                                 # 12800 -> 5120: 2/5
    pd.DataFrame({"time_s": np.arange(2 * N) / fs, **dict(zip(CHANNELS, sig))}).to_csv(
        tmp_path / "r.csv", index=False)
    rec = read_recording(tmp_path / "r.csv", rate_hz=FS)
    assert rec.rate_hz == FS and rec.original_rate_hz == pytest.approx(fs)
    np.testing.assert_allclose(rec.signals, resample_poly(sig, 2, 5, axis=1), atol=1e-9)
    # a 100 Hz sine keeps its amplitude through the anti-alias filter
    t = np.arange(12800) / fs
    s = np.sin(2 * np.pi * 100 * t)
    pd.DataFrame({"time_s": t, **{c: s for c in CHANNELS}}).to_csv(tmp_path / "s.csv",
                                                                   index=False)
    y = read_recording(tmp_path / "s.csv", rate_hz=FS).signals[0]
    assert np.std(y[500:-500]) * math.sqrt(2) == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("what, fix, message", [
    ("nan", lambda d: d.loc.__setitem__((100, "ab1R"), np.nan), r"ab1R has 1 NaN.*t = 0\.0195"),
    ("gap", lambda d: d.loc.__setitem__((slice(1000, None), "time_s"),
                                        d["time_s"][1000:] + 0.01), "time_s is not uniform"),
    ("clip", lambda d: d.loc.__setitem__((slice(300, 309), "ab2L"), 99.0), "ab2L is clipped"),
    ("short", None, "need at least 256 samples"),
    ("missing", lambda d: d.__delitem__("ab2R"), "no channel 'ab2R' for box ab2R"),
])
def test_bad_file_one_line_naming_it(tmp_path, what, fix, message):
    sig = _case().astype(float)
    df = pd.DataFrame({"time_s": np.arange(N) / FS, **dict(zip(CHANNELS, sig))})
    if what == "short":
        df = df.iloc[:200]
    else:
        fix(df)
    f = tmp_path / f"{what}.csv"
    df.to_csv(f, index=False)
    with pytest.raises(RecordingError, match=message) as e:
        read_recording(f)
    assert str(f) in str(e.value) and "\n" not in str(e.value)


def test_map_file_errors(tmp_path):
    with pytest.raises(RecordingError, match="exactly the tables ab1L, ab1R, ab2L, ab2R"):
        load_map(_write_map(tmp_path, '[channels.ab1L]\nname = "x"\n'))
    with pytest.raises(RecordingError, match=r"channels.ab1L: unit mV needs sensitivity"):
        load_map(_write_map(tmp_path, _map_all(unit="mV")))
    with pytest.raises(RecordingError, match="unit = 'mm'; allowed: m/s\\^2, g, mV, V"):
        load_map(_write_map(tmp_path, _map_all(unit="mm")))


def test_clipping_detector():
    x = np.sin(np.linspace(0, 20, 1000))
    assert clipped_run(x) is None
    assert clipped_run(np.clip(x, -0.9, 0.9))[2] == pytest.approx(0.9)


# --- the operating point ------------------------------------------------------------------
R_WHEEL, R_ROLLER = 0.46, 0.175


def _rig_signal(v_kmh, seed, duration=1.0, fs=FS, noise=0.5):
    """Lines at the wheel orders 7-59 and the roller orders 3-24 (the harmonics the bench's
    roughness realises on each body) with random amplitudes and phases, plus white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(fs * duration)) / fs
    fw, fr = (v_kmh / 3.6 / (2 * math.pi * r) for r in (R_WHEEL, R_ROLLER))
    x = noise * rng.standard_normal((4, t.size))
    for f0, ks in ((fw, range(7, 60)), (fr, range(3, 25))):
        for k in ks:
            x += (rng.uniform(0.2, 1.0, (4, 1))
                  * np.sin(2 * math.pi * k * f0 * t + rng.uniform(0, 2 * math.pi, (4, 1))))
    return x, t, fw


@pytest.mark.parametrize("v", [37.3, 50.0, 80.0, 112.0])
def test_speed_from_orders_known_speed(v):
    from model.monitoring.operating_point import speed_from_orders
    x, _, _ = _rig_signal(v, seed=int(v))
    est, info = speed_from_orders(x, FS, R_WHEEL, R_ROLLER)
    assert abs(est - v) < 0.1                    # km/h: not V/2 or 2 V, and within 0.1 km/h
    assert abs(est - v) < 5 * info["precision_kmh"]
    assert info["precision_kmh"] < 0.1


@pytest.mark.parametrize("v", [40.0, 80.0])
def test_subharmonic_gain_sees_a_comb_at_twice_the_speed(v):
    """The rig's order lines at V (wheel orders 7-59, roller orders 3-24: 75 lines, 37 of them
    odd harmonics): the combs at 2 V explain only the even ones, and those at V the rest too, so
    the gain seen from 2 V is the odd lines' share, 37/75; seen from V itself it is near 0."""
    from model.monitoring.operating_point import spectral_peaks, subharmonic_gain
    x, _, _ = _rig_signal(v, seed=11, duration=2.0, noise=0.05)
    fp, _, df = spectral_peaks(x, FS)
    assert subharmonic_gain(2 * v, fp, df, R_WHEEL, R_ROLLER) == pytest.approx(37 / 75, abs=0.08)
    assert subharmonic_gain(v, fp, df, R_WHEEL, R_ROLLER) < 0.1


@pytest.mark.parametrize("v", [40.0, 80.0])
def test_estimate_speed_with_weak_odd_orders_right_or_refused(v):
    """Order lines whose odd harmonics are 20 dB weaker than the even ones (still above the
    peak threshold): a comb at 2 V fits the strong lines; the estimate is V or a refusal, never
    2 V."""
    from model.monitoring.operating_point import estimate_speed
    from model.monitoring.recordings import Recording
    rng = np.random.default_rng(5)
    t = np.arange(int(2.0 * FS)) / FS
    x = 0.02 * rng.standard_normal((4, t.size))
    for r, ks in ((R_WHEEL, range(7, 60)), (R_ROLLER, range(3, 25))):
        f0 = v / 3.6 / (2 * math.pi * r)
        for k in ks:
            x += (1.0 if k % 2 == 0 else 0.1) * np.sin(2 * math.pi * k * f0 * t
                                                       + rng.uniform(0, 2 * math.pi, (4, 1)))
    try:
        op = estimate_speed(Recording(x, FS, "synthetic"), R_WHEEL, R_ROLLER)
    except ValueError as err:
        assert "do not fix the speed" in str(err)
    else:
        assert abs(op["speed_kmh"] - v) < 0.1


def test_speed_from_tach():
    from model.monitoring.operating_point import speed_from_tach
    for v in (40.0, 80.0):
        _, t, fw = _rig_signal(v, 0, duration=2.0, noise=0)
        pulse = ((fw * t + 0.37) % 1.0 < 0.05).astype(float) * 5.0
        est, f, n = speed_from_tach(pulse, FS, R_WHEEL)
        assert est == pytest.approx(v, rel=2e-3) and n >= 5
    assert speed_from_tach(np.zeros(100), FS, R_WHEEL) is None


def test_speed_from_the_datasets_one_sample_tach():
    """The dataset's tach (dataset.nc `tach`, int8): 1 in the one sample where the front wheel's
    angle reaches a multiple of 2 pi, 0 elsewhere (0.08 % of the samples at 40 km/h, so both
    1 % and 99 % percentiles are 0). The wheel rate from the pulses to one sample of 1.3 s."""
    from model.monitoring.operating_point import speed_from_tach
    for v in (40.0, 80.0):
        fw = v / 3.6 / (2 * math.pi * R_WHEEL)
        n = int(1.5 * FS)
        angle = 2 * math.pi * fw * np.arange(n) / FS
        pulse = np.zeros(n, dtype=np.int8)
        pulse[1:][np.floor(angle[1:] / (2 * math.pi)) > np.floor(angle[:-1] / (2 * math.pi))] = 1
        assert pulse.mean() < 0.01
        est, f, k = speed_from_tach(pulse, FS, R_WHEEL)
        assert k >= 5 and est == pytest.approx(v, rel=1.5 / (FS * 1.3))


@pytest.mark.parametrize("v", [40.0, 80.0])
def test_estimate_speed_right_or_refused_with_a_bearing_comb(v):
    """A strong outer-race comb (BPFO = 8.687 wheel orders, 40 harmonics, 10 x the roughness
    lines) beside the order lines: the estimate is the true speed, or a refusal saying why,
    never a wrong speed."""
    from model.monitoring.operating_point import estimate_speed
    from model.monitoring.recordings import Recording
    x, t, fw = _rig_signal(v, seed=3)
    x = x + sum(5.0 * np.sin(2 * math.pi * k * 8.687 * fw * t) for k in range(1, 41))
    rec = Recording(x, FS, "synthetic")
    try:
        op = estimate_speed(rec, R_WHEEL, R_ROLLER)
    except ValueError as err:
        assert "do not fix the speed" in str(err)
    else:
        assert op["method"] == "orders" and abs(op["speed_kmh"] - v) < 0.1
    x0, _, _ = _rig_signal(v, seed=4)
    op = estimate_speed(Recording(x0, FS, "synthetic"), R_WHEEL, R_ROLLER)
    assert abs(op["speed_kmh"] - v) < 0.1
    pulse = ((fw * t) % 1.0 < 0.05).astype(float)
    op = estimate_speed(Recording(x, FS, "synthetic", pulse, FS), R_WHEEL, R_ROLLER)
    assert op["method"] == "tach" and op["speed_kmh"] == pytest.approx(v, rel=2e-3)


def test_quantisation_noise_of_integer_samples(tmp_path):
    """16-bit WAV of white noise 100 steps RMS: the quantisation noise (q^2 / 12, white) is
    1 / (12 x 100^2) of the signal in every band, -50.8 dB; float samples have none."""
    from scipy.io import wavfile
    from model.monitoring.recordings import quantisation_ratio
    rng = np.random.default_rng(2)
    pcm = np.round(100.0 * rng.standard_normal((40 * N, 4))).astype(np.int16)
    wavfile.write(tmp_path / "q.wav", int(FS), pcm)
    m = _write_map(tmp_path, _map_all(extra="full_scale = 3.0", names="0123"))
    rec = read_recording(tmp_path / "q.wav", channel_map=m)
    np.testing.assert_allclose(rec.quantisation_step, 3.0 / 2 ** 15)
    bands = [(20.0, 40.0), (160.0, 320.0), (1000.0, 1400.0)]
    for r, band in quantisation_ratio(rec, bands):
        assert r == pytest.approx(10 * math.log10(1 / (12 * 100.0 ** 2)), abs=1.0)
    wavfile.write(tmp_path / "f.wav", int(FS), pcm.astype(np.float32) / 2 ** 15)
    assert quantisation_ratio(read_recording(tmp_path / "f.wav", channel_map=m), bands) is None


def test_shipped_example_map(tmp_path):
    """scenarios/channel_map_example.toml loads and scales as it says: mV at 10.2 mV/g, ab2R
    upside down, the tach from AI4."""
    from pathlib import Path
    m = load_map(Path(__file__).resolve().parents[1] / "scenarios" / "channel_map_example.toml")
    assert m["tach"] == "AI4"
    sig = _case().astype(float)
    cols = {f"AI{i}": sig[i] / G * 10.2 * (-1 if i == 3 else 1) for i in range(4)}
    t = np.arange(N) / FS
    cols["AI4"] = ((t * 5.0) % 1.0 < 0.05).astype(float)
    pd.DataFrame({"time_s": t, **cols}).to_csv(tmp_path / "daq.csv", index=False)
    rec = read_recording(tmp_path / "daq.csv", channel_map=m)
    np.testing.assert_allclose(rec.signals, sig, rtol=1e-12, atol=1e-12)
    assert rec.tach is not None and rec.tach_rate_hz == pytest.approx(FS)


def test_wav_24_bit_pcm(tmp_path):
    """24-bit PCM (written with the standard library's wave module; scipy reads it into int32,
    left-justified): the samples back as code / 2^23 x full_scale."""
    import wave
    codes = np.round(np.random.default_rng(4).uniform(-1, 1, (N, 4)) * (2 ** 23 - 1)).astype(int)
    with wave.open(str(tmp_path / "r24.wav"), "wb") as w:
        w.setnchannels(4)
        w.setsampwidth(3)
        w.setframerate(int(FS))
        w.writeframes(b"".join(int(v).to_bytes(3, "little", signed=True) for v in codes.ravel()))
    m = _write_map(tmp_path, _map_all(unit="g", extra="full_scale = 50.0", names="0123"))
    rec = read_recording(tmp_path / "r24.wav", channel_map=m)
    np.testing.assert_allclose(rec.signals, codes.T / 2 ** 23 * 50.0 * G, rtol=1e-12)


def test_wav_pcm_clipping_is_full_scale_not_repeats(tmp_path):
    """PCM: a slow quantised sine repeats its peak code (not clipped); samples held at digital
    full scale are."""
    from scipy.io import wavfile
    t = np.arange(N) / FS
    slow = np.round(200 * np.sin(2 * np.pi * 5 * t)).astype(np.int16)   # peak code repeated
    assert clipped_run(slow.astype(float)) is not None               # the float rule would say so
    m = _write_map(tmp_path, _map_all(extra="full_scale = 100.0", names="0123"))
    wavfile.write(tmp_path / "slow.wav", int(FS), np.stack([slow] * 4, axis=1))
    read_recording(tmp_path / "slow.wav", channel_map=m)
    hard = np.clip(np.round(60000 * np.sin(2 * np.pi * 5 * t)), -32768, 32767).astype(np.int16)
    wavfile.write(tmp_path / "hard.wav", int(FS), np.stack([hard] * 4, axis=1))
    with pytest.raises(RecordingError, match="clipped: consecutive samples at digital full"):
        read_recording(tmp_path / "hard.wav", channel_map=m)
