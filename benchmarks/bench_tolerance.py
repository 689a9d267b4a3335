"""Accuracy per frequency band against the integration tolerance, on the healthy bench.

    python -m benchmarks.bench_tolerance [--cases 40/10,80/10] [--duration 2]
        [--atols 1e-8,3e-8,1e-7,3e-7,1e-6] [--safeties 0.9] [--tight 1e-10] [--seed 50]
        [--params FILE]

Each case (SPEED/LOAD, km/h and t) is the healthy bench of scenarios.dataset: the bench's
roughness (model/bench.toml, seed --seed) on the front wheels and the rollers, started from the
smooth static equilibrium (scenarios.common.dataset_case.case_model). It is integrated with Exudyn's
DOPRI5 (the step capped inside its stability region as in every run) once at the tight absolute
tolerance --tight, the reference (Exudyn's step-size safety factor 0.9), and once at each
tolerance of --atols with each safety factor of --safeties (the fraction of the error estimate's
step the step-size control takes: `model.solver.BENCH_STEP_SAFETY`). For each run the table
gives the accepted steps, the right-hand-side evaluations, the CPU time of the integration
(time.process_time, so the other processes on a shared machine count less), the speed-up against
atol 1e-8 (the model's default), and the errors against the reference run of the four axle-box
vertical accelerations after the first 0.2 s:

* per one-third octave band (centres 25 Hz ... 1000 Hz, edges x 10^(+-1/20): up to 1.12 kHz; the
  band's power from the Welch PSD integrated over the band): the largest relative error
  |P - P_ref| / P_ref over the boxes and bands, and the band where it occurs; bands more than
  60 dB below the box's strongest band (FLOOR_DB: the rear boxes above their modes, no content)
  are left out;
* the box RMS: the largest relative error over the four boxes.

A tolerance is acceptable for the bench when every band up to 1.12 kHz and the RMS are within 1 %
of the reference at every case. The relative tolerance of Exudyn's DOPRI5 is not used by the
model (0: the state's scale is known, MODEL.md section 6), so only atol is varied.

Re-run it whenever the bench's excitation changes (model/bench.toml's roughness spectrum or its
evaluation in contact/irregularities.py): the band errors depend on what the roughness puts into
each band. The figures of each run go into benchmarks/README.md.
"""
from __future__ import annotations

import sys
import time

import numpy as np

BAND_CENTRES_HZ = 1000.0 * 10.0 ** (np.arange(-16, 1) / 10.0)   # 25.1 Hz ... 1000 Hz, base-10 thirds
WINDOW_START_S = 0.2
FLOOR_DB = -60.0    # bands this far below the box's strongest band are not compared (no content)


def _band_powers(acc, fs):
    """Power ((m/s^2)^2) of each one-third octave band of BAND_CENTRES_HZ, from the Welch PSD."""
    from scipy.signal import welch
    f, p = welch(acc, fs=fs, nperseg=min(len(acc), 4096), detrend="constant")
    df = f[1] - f[0]
    out = []
    for fc in BAND_CENTRES_HZ:
        sel = (f >= fc * 10 ** -0.05) & (f < fc * 10 ** 0.05)
        out.append(float(np.sum(p[sel]) * df))
    return np.array(out)


def bench_case(speed, load, seed=50, params=None):
    """The healthy bench's model at (speed km/h, load t), seed's roughness, at its equilibrium
    (params: a parameter file, default model/y21_boglab.toml)."""
    from pathlib import Path
    from model.monitoring.bench import DEFAULT_FILE as BENCH_FILE, load_bench
    from model.parameters import DEFAULT_FILE as DEFAULT_PARAMETER_FILE, load_parameters
    from scenarios.common.dataset_case import case_model, make_spec
    pfile = Path(params or DEFAULT_PARAMETER_FILE)
    bench = load_bench()
    # the nominal unit, the roughness phases of the seed (paired: the same in every run here)
    spec = make_spec(speed, load, 0.0, seed, "none", 0.0, "", 0.0, pfile.read_text(),
                     Path(BENCH_FILE).read_text(), str(pfile), code="bench_tolerance",
                     paired=True)
    return case_model(spec, load_parameters(pfile), bench), bench


def run(speed, load, duration, atol, seed=50, params=None, safety=None):
    """One run: (stats, {box: acceleration after WINDOW_START_S}, fs); safety: the step-size
    control's safety factor (None: Exudyn's 0.9)."""
    from model import postprocess as pp
    model, bench = bench_case(speed, load, seed, params)
    res = model.simulate(duration, atol=atol, f_out=bench.model_rate_hz, step_safety=safety)
    fs = bench.model_rate_hz
    keep = res["t"] >= WINDOW_START_S
    return res["stats"], {k: v[keep] for k, v in pp.box_accelerations(res).items()}, fs


def compare(ref, other, fs):
    """(largest band error, its band centre Hz and box, largest RMS error) of other vs ref."""
    worst, where = 0.0, (None, None)
    rms = 0.0
    for box in ref:
        pr, po = _band_powers(ref[box], fs), _band_powers(other[box], fs)
        floor = pr.max() * 10 ** (FLOOR_DB / 10)
        err = np.abs(po - pr) / np.where(pr > floor, pr, np.inf)
        i = int(np.argmax(err))
        if err[i] > worst:
            worst, where = float(err[i]), (float(BAND_CENTRES_HZ[i]), box)
        r0, r1 = np.std(ref[box]), np.std(other[box])
        rms = max(rms, abs(r1 - r0) / r0)
    return worst, where, rms


def table(cases, duration, atols, tight, seed=50, params=None, out=sys.stdout, safeties=(0.9,)):
    rows = []
    for speed, load in cases:
        print(f"case {speed:g} km/h, {load:g} t, {duration:g} s: reference at atol {tight:g} ...",
              file=sys.stderr, flush=True)
        st_ref, ref, fs = run(speed, load, duration, tight, seed, params)
        base_cpu = None
        results = []
        for a in atols:
            for sf in safeties:
                t0 = time.perf_counter()
                st, acc, _ = run(speed, load, duration, a, seed, params, sf)
                band, (fc, box), rms = compare(ref, acc, fs)
                results.append((a, sf, st, band, fc, box, rms))
                if a == 1e-8 and base_cpu is None:
                    base_cpu = st["cpu_time_s"]
                print(f"  atol {a:g}, safety {sf:g}: {st['steps']} steps, "
                      f"{time.perf_counter() - t0:.1f} s wall", file=sys.stderr, flush=True)
        base_cpu = base_cpu or results[0][2]["cpu_time_s"]
        print(f"\n{speed:g} km/h, {load:g} t, {duration:g} s on the healthy bench (seed {seed}); "
              f"reference atol {tight:g}: {st_ref['steps']} steps", file=out)
        print(f"{'atol':>8} {'safety':>6} {'steps':>7} {'rejected':>8} {'evals':>8} {'CPU s':>7} "
              f"{'speed-up':>8} {'max band err %':>14} {'at band (box)':>18} "
              f"{'max RMS err %':>13}", file=out)
        for a, sf, st, band, fc, box, rms in results:
            print(f"{a:8.0e} {sf:6.2f} {st['steps']:7d} {st['rejected_steps']:8d} "
                  f"{st['rhs_evaluations']:8d} {st['cpu_time_s']:7.2f} "
                  f"{base_cpu / st['cpu_time_s']:8.2f} {100 * band:14.3f} "
                  f"{f'{fc:.0f} Hz ({box})':>18} {100 * rms:13.4f}", file=out, flush=True)
            rows.append({"speed_kmh": speed, "load_t": load, "atol": a, "safety": sf,
                         "steps": st["steps"], "evals": st["rhs_evaluations"],
                         "cpu_s": st["cpu_time_s"], "band_err": band, "band_hz": fc,
                         "rms_err": rms})
    return rows


def build_parser():
    from scenarios.common import cli
    ap = cli.Parser("benchmarks.bench_tolerance", __doc__)
    ap.add_argument("--cases", default="40/10,80/10", metavar="V/L,...",
                    help="operating points SPEED/LOAD (km/h / t), comma-separated")
    ap.add_duration(2.0)
    ap.add_argument("--atols", default="1e-8,3e-8,1e-7,3e-7,1e-6", metavar="A,...",
                    help="absolute tolerances to compare (m or rad), comma-separated")
    ap.add_argument("--safeties", default="0.9", metavar="S,...",
                    help="step-size safety factors to compare at each tolerance, in (0, 1], "
                         "comma-separated (Exudyn's default 0.9; the bench runs: "
                         "model.solver.BENCH_STEP_SAFETY)")
    ap.add_argument("--tight", type=float, default=1e-10, metavar="A",
                    help="tolerance of the reference run (m or rad)")
    ap.add_argument("--seed", type=int, default=50, help="roughness seed of the bench")
    ap.add_params()
    return ap


def main(argv=None):
    ap = build_parser()
    a = ap.parse_args(argv)
    try:
        cases = [tuple(float(x) for x in c.split("/")) for c in a.cases.split(",")]
        if any(len(c) != 2 or not (5 <= c[0] <= 200 and 0 <= c[1] <= 25) for c in cases):
            raise ValueError
    except ValueError:
        ap.error(f"--cases: expected SPEED/LOAD pairs with 5 <= SPEED <= 200 km/h and "
                 f"0 <= LOAD <= 25 t, comma-separated, got {a.cases!r}")
    try:
        atols = [float(x) for x in a.atols.split(",")]
        if not all(1e-12 <= x <= 1e-4 for x in atols):
            raise ValueError
    except ValueError:
        ap.error(f"--atols: expected tolerances in 1e-12 ... 1e-4, comma-separated, got {a.atols!r}")
    try:
        safeties = [float(x) for x in a.safeties.split(",")]
        if not all(0 < x <= 1 for x in safeties):
            raise ValueError
    except ValueError:
        ap.error(f"--safeties: expected factors in (0, 1], comma-separated, got {a.safeties!r}")
    if not 1e-13 <= a.tight < min(atols):
        ap.error(f"--tight must be in 1e-13 ... below the smallest of --atols, got {a.tight:g}")
    table(cases, a.duration, atols, a.tight, a.seed, a.params, safeties=safeties)
    return 0


if __name__ == "__main__":
    sys.exit(main())
