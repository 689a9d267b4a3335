"""The paper's nominal case: 50 km/h, 10 t, 10 s on the two-roller rig (Figures 10-15).

    python -m scenarios.nominal [--speed 50] [--load 10] [--duration 10] [--params FILE] [--out DIR]

Writes timeseries.npz, summary.json and fig10..fig15 PNGs into --out (default results/nominal).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def run(speed=50.0, load=10.0, duration=10.0, params=None, out="results/nominal", rig="two-roller",
        atol=1e-8, f_out=5000.0, quiet=False):
    from model.bogie import BogieModel, STATE_NAMES, NDOF
    from model.parameters import load_parameters
    from model import postprocess as pp
    from model.statics import ode2_rhs
    from model.solver import max_eigenvalue

    clock = {"t": time.perf_counter()}
    timing = {}   # wall time of each phase (s), reported in summary.json

    def lap(name):
        now = time.perf_counter()
        timing[name] = now - clock["t"]
        clock["t"] = now

    p = load_parameters(params)
    model = BogieModel(p, speed_kmh=speed, load_t=load, rig=rig)
    lap("build_model")
    q_static = model.static_equilibrium()
    ode2_rhs(model, q_static, np.zeros_like(q_static))
    front, rear = (r.copy() for r in model.contact_loads.records)
    lap("static_equilibrium")
    max_eigenvalue(model)      # linearised model for the automatic stable step (cached)
    lap("linearisation_step_cap")

    def progress(t, d, wall):
        if not quiet:
            print(f"  t = {t:6.2f} / {d:g} s   wall {wall:6.1f} s", file=sys.stderr, flush=True)

    res = model.simulate(duration, atol=atol, f_out=f_out, progress=progress)
    lap("integration")
    rms, peaks, spectra, t0 = pp.summarize_boxes(res, f_out)
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    acc = pp.box_accelerations(res)
    # uncompressed: zlib gains 17 % on these doubles and costs seconds
    np.savez(outdir / "timeseries.npz", t=res["t"], q=res["q"], qt=res["qt"],
             names=np.array(STATE_NAMES), **{f"acc_{k}": v for k, v in acc.items()})
    static_n = {}
    for w, rec in (("w1", front), ("w2", rear)):
        names = ([f"{w}L_front", f"{w}L_rear", f"{w}R_front", f"{w}R_rear"] if rec.shape[0] == 4
                 else [f"{w}L", f"{w}R"])
        static_n.update({n: float(rec[i, 0]) for i, n in enumerate(names)})
    m = model.masses()
    st = res["stats"]
    summary = {
        "dof": NDOF, "speed_kmh": speed, "load_t": load, "duration_s": duration, "rig": rig,
        "steps": st["steps"], "rejected_steps": st["rejected_steps"],
        "rhs_evaluations": st["rhs_evaluations"], "wall_time_s": st["wall_time_s"],
        "real_time_factor": st["real_time_factor"], "us_per_rhs_evaluation": st["us_per_rhs"],
        "masses_kg": {"frame": m["frame"], "wheelset1": m["wheelset"], "wheelset2": m["wheelset"],
                      **{f"ab{b}": m["axle_box"] for b in ("1L", "1R", "2L", "2R")},
                      "total": m["total"]},
        "load_N": model.load_n, "gravity_m_s2": p.gravity,
        "contact_angle_deg": model.contact_angle_deg,
        "static_normal_forces_N": static_n,
        "static_wheel_loads_N": {"front": model.loads.wheel_front, "rear": model.loads.wheel_rear},
        "front_spin_rate_rad_s": model.spin_rate[0],
        "rms_window_s": [t0, duration],
        "rms_acc_m_s2": rms, "psd_peaks_hz": peaks,
        "atol": atol, "output_rate_hz": f_out,
        "perturbation": {"y1": 1e-4, "psi1": 1e-4},
        "static_state": dict(zip(STATE_NAMES, map(float, q_static))),
        "parameters": p.source_file,
    }
    lap("postprocess_and_timeseries")
    files = pp.save_figures(res, spectra, outdir, f"({speed:g} km/h, {load:g} t)")
    lap("figures")
    # Exudyn solution file (replay: python -m scenarios.view OUT) and the static snapshot
    from scenarios import render
    step = max(1, int(round(f_out / 1000.0)))
    render.write_solution_file(outdir / "solution.txt", res["t"][::step], res["q"][::step],
                               res["qt"][::step])
    lap("solution_file")
    try:
        files += [f.name for f in render.static_snapshot(render.Scene(model, q_static), outdir)]
    except Exception as err:  # pictures are a convenience: never lose a finished run over them
        print(f"warning: static snapshot failed: {err}", file=sys.stderr)
    lap("static_snapshot")
    summary["timing_s"] = timing
    (outdir / "summary.json").write_text(json.dumps(summary, indent=2))
    if not quiet:
        print(f"wrote {outdir}/summary.json, timeseries.npz, {', '.join(files)}", file=sys.stderr)
        print(f"{duration:g} s simulated in {st['wall_time_s']:.1f} s wall "
              f"(real-time factor {st['real_time_factor']:.2f}), {st['steps']} steps, "
              f"{st['rhs_evaluations']} rhs evaluations", file=sys.stderr)
        print("  wall time per phase: " + ", ".join(f"{k} {v:.2f} s" for k, v in timing.items()),
              file=sys.stderr)
        for k in rms:
            print(f"  {k}: RMS {rms[k]:.4g} m/s^2, PSD peaks {', '.join(f'{f:.1f}' for f in peaks[k])} Hz",
                  file=sys.stderr)
    return summary


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--speed", type=float, default=50.0, help="km/h, (0, 400]")
    ap.add_argument("--load", type=float, default=10.0, help="t, [0, 40]")
    ap.add_argument("--duration", type=float, default=10.0, help="s, > 0")
    ap.add_argument("--params", default=None, help="parameter TOML (default model/y21_boglab.toml)")
    ap.add_argument("--out", default="results/nominal")
    ap.add_argument("--rig", default="two-roller",
                    choices=["two-roller", "one-roller", "both-driven", "track"])
    ap.add_argument("--atol", type=float, default=1e-8, help="absolute tolerance, > 0")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    if not a.duration > 0:
        ap.exit(2, f"error: --duration must be > 0 s, got {a.duration}\n")
    from model.solver import DivergenceError
    try:
        run(a.speed, a.load, a.duration, a.params, a.out, a.rig, a.atol, quiet=a.quiet)
    except (ValueError, FileNotFoundError) as err:
        msg = str(err).replace("speed_kmh", "--speed (speed_kmh)").replace("load_t", "--load (load_t)")
        ap.exit(2, f"error: {msg}\n")
    except DivergenceError as err:
        ap.exit(3, f"error: {err}\nno results written\n")
    return 0


if __name__ == "__main__":
    t0 = time.perf_counter()
    sys.exit(main())
