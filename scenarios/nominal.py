"""The paper's nominal case: 50 km/h, 10 t, 10 s on the two-roller rig (Figures 10-15).

    python -m scenarios.nominal [--speed 50] [--load 10] [--duration 10] [--params FILE]
        [--rig two-roller] [--out results/nominal] [--solver converged|paper] [--rtol R]
        [--atol A] [--start equilibrium|reference] [--parallel-figures auto|on|off]

--solver converged (default): Exudyn's DOPRI5 with the step held inside the stability region;
--solver paper: MATLAB ode45's algorithm, as the paper integrated its model (validation/paper/paper_solver.py;
not a converged solution). Tolerances: paper rtol 1e-3 / atol 1e-6 by default, converged atol 1e-8
(no rtol). --start reference: from the unloaded reference configuration (q = 0) instead of the
static equilibrium plus the default perturbation.

Starts from the static equilibrium plus the default perturbation (y1 = 0.1 mm, psi1 = 0.1 mrad)
and writes into --out: summary.json, timeseries.npz, the figures fig10..fig15 (PNG), the Exudyn
solution file solution.txt and static snapshots of the model at equilibrium (summary.json and
timeseries.npz are written before the figures and pictures). A diverging run is
reported with its time and state (exit code 3) and nothing is written.

With a free core (--parallel-figures auto, the default) a second process draws the static
snapshot during the integration and four of the six figures while this one draws the other two
(the same files; this process writes them all); on a machine whose cores are busy that would
only add the second process's start-up to the work, so everything is drawn here.

summary.json: every quantity's unit is in its key's suffix or in its "units" table (see UNITS);
psd_peaks_hz lists each box's PSD peaks strongest first.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from scenarios.common import safe_write

DEFAULT_ATOL = {"converged": 1e-8, "paper": 1e-6}   # per solver, when atol is None


# units of summary.json: keys without a unit suffix, and the entries of mixed-unit dicts
UNITS = {
    "dof": "1 (number of degrees of freedom)", "steps": "1", "rejected_steps": "1", "rhs_evaluations": "1",
    "speed_kmh": "km/h", "load_t": "t (tonnes)", "duration_s": "s", "wall_time_s": "s",
    "real_time_factor": "1 (simulated time / wall time of the integration; > 1: faster than real time)",
    "us_per_rhs_evaluation": "microseconds",
    "masses_kg": "kg", "load_N": "N", "gravity_m_s2": "m/s^2", "contact_angle_deg": "degrees",
    "static_normal_forces_N": "N", "static_wheel_loads_N": "N", "front_spin_rate_rad_s": "rad/s",
    "rms_window_s": "s", "rms_acc_m_s2": "m/s^2", "psd_peaks_hz": "Hz",
    "psd_peaks": "frequency_hz: Hz, psd_m2_s4_hz: (m/s^2)^2/Hz",
    "atol": "m for displacements, rad for angles (absolute error tolerance per coordinate)",
    "output_rate_hz": "Hz",
    # "perturbation" and "static_state": per coordinate, filled in by coordinate_units()
    "ringing_window_s": "s", "numerical_floor_psd_m2_s4_hz": "(m/s^2)^2/Hz",
    "linearised_damped_frequencies_hz": "Hz",
    "rtol": "1 (relative error tolerance of the paper solver)", "median_step_s": "s",
    "solver": "name of the time integration", "start": "name of the initial state",
}


def coordinate_units(names):
    """Unit of each generalized coordinate: rad for the angles (phi, theta, psi), m otherwise."""
    return {n: ("rad" if n.startswith(("phi", "psi", "theta")) else "m") for n in names}


# the figures the picture helper process draws (parallel_figures): about 60 % of the figures'
# drawing time, so that it finishes with this process, which first imports Matplotlib itself
HELPER_FIGURES = ("fig10_wheelset1_roll_yaw", "fig12_frame_angles", "fig14_axlebox_acceleration",
                  "fig15_axlebox_psd")


def run(speed=50.0, load=10.0, duration=10.0, params=None, out="results/nominal", rig="two-roller",
        atol=None, f_out=5000.0, quiet=False, solver="converged", rtol=None, start="equilibrium",
        perturbation=None, force=False, parallel_figures=None):
    """Simulate one case and write its results into out; returns the summary dict.

    solver: "converged" or "paper" (rtol, atol: its tolerances, None = its defaults); start:
    "equilibrium" (static equilibrium plus `perturbation`, default DEFAULT_PERTURBATION) or
    "reference" (q = 0 plus `perturbation`, default none). parallel_figures True: a second
    process (scenarios.common.picture_helper) draws the static snapshot during the integration
    and, if it has finished that by the end of the integration, HELPER_FIGURES while this process
    draws the other figures (the same files; if the helper fails, this process draws everything,
    said once on stderr); False: everything drawn here;
    None: True if a core is free (picture_helper.core_free).
    Raises model.solver.DivergenceError
    (nothing written) when the run diverges, scenarios.common.cli.UsageError (nothing written) when the
    estimated number of steps exceeds scenarios.common.cli.MAX_STEPS and force is off."""
    from model.parameters import load_parameters

    clock = {"t": time.perf_counter()}
    timing = {}   # wall time of each phase (s), reported in summary.json

    def lap(name):
        now = time.perf_counter()
        timing[name] = now - clock["t"]
        clock["t"] = now

    if solver != "paper" and rtol is not None:
        raise ValueError("rtol (--rtol) applies to the paper solver only (--solver paper)")
    p = load_parameters(params)
    lap("read_parameters")
    helper = None
    if parallel_figures is None:
        from scenarios.common.picture_helper import core_free
        parallel_figures = core_free()
    if parallel_figures:   # the input is read: the helper starts on the other core
        from scenarios.common.picture_helper import PictureHelper
        helper = PictureHelper()
        helper.submit("warm")   # Matplotlib imported while this process builds its model
        lap("start_helper")
    try:
        return _run(p, helper, lap, timing, speed=speed, load=load, duration=duration, out=out,
                    rig=rig, atol=atol, f_out=f_out, quiet=quiet, solver=solver, rtol=rtol,
                    start=start, perturbation=perturbation, force=force)
    finally:
        if helper is not None:
            helper.close()


def _run(p, helper, lap, timing, *, speed, load, duration, out, rig, atol, f_out, quiet, solver,
         rtol, start, perturbation, force):
    """`run` on the parameters p read (helper: the picture helper or None; lap, timing: the
    phase clock and its record)."""
    from model.bogie import BogieModel, STATE_NAMES, NDOF, DEFAULT_PERTURBATION
    from model import postprocess as pp
    from model.statics import ode2_rhs
    from model.solver import max_eigenvalue
    lap("imports")

    model = BogieModel(p, speed_kmh=speed, load_t=load, rig=rig)
    lap("build_model")
    q_static = model.static_equilibrium()
    ode2_rhs(model, q_static, np.zeros_like(q_static))
    front, rear = (r.copy() for r in model.contact_loads.records)
    lap("static_equilibrium")
    # the helper builds its model only now: the contact kernels are compiled and in numba's
    # cache (with a cold cache, a helper started on its model at once compiled them too, at the
    # same time as this process: twice the compile's CPU); it loads them from the cache
    snapshot_job = helper.submit_snapshot(p, speed, load, rig) if helper is not None else None
    max_eigenvalue(model)      # linearised model for the automatic stable step (cached)
    from scenarios.common import cli
    cli.check_steps(model, duration, force, "--duration/--speed/--load/--atol/--rtol",
                    factor=cli.tolerance_factor(solver, atol, rtol))
    lap("linearisation_step_cap")

    def progress(t, d, wall):
        if not quiet:
            print(f"  t = {t:6.2f} / {d:g} s   wall {wall:6.1f} s", file=sys.stderr, flush=True)

    if solver == "paper":
        rtol = 1e-3 if rtol is None else rtol
        atol = DEFAULT_ATOL["paper"] if atol is None else atol
        kw = {"rtol": rtol}
    else:
        atol = DEFAULT_ATOL["converged"] if atol is None else atol
        kw = {}
    res = model.simulate(duration, solver=solver, atol=atol, f_out=f_out, progress=progress,
                         start=start, perturbation=perturbation, **kw)
    from model.validity import print_warnings
    if not quiet:
        print_warnings(res)
    applied = (dict(perturbation) if perturbation is not None
               else dict(DEFAULT_PERTURBATION) if start == "equilibrium" else {})
    lap("integration")
    rms, peaks, spectra, t0 = pp.summarize_boxes(res, f_out)
    from model import linearize
    modes = linearize.modes(*linearize.linearize(model, q_static))
    info = pp.information(res, spectra)
    label = (f"({speed:g} km/h, {load:g} t, paper solver ode45 rtol {rtol:g} atol {atol:g})"
             if solver == "paper" else f"({speed:g} km/h, {load:g} t)")
    fig_kw = dict(modes=modes, perturbation=applied or None, info=info)
    # figures for the helper only if it is free (its static snapshot done): behind the snapshot
    # they would wait (a short run ends before the helper has built its model)
    figures_job = (helper.submit_figures(HELPER_FIGURES, res, spectra, label, **fig_kw)
                   if helper is not None and helper.done(snapshot_job) else None)
    outdir = Path(out)
    safe_write.make_output_dir(outdir)
    acc = pp.box_accelerations(res)
    extra = {}
    if "raw" in res:   # the paper solver: its own output points and accepted steps
        extra = {**{f"raw_{k}": v for k, v in res["raw"].items()},
                 **{f"step_{k}": v for k, v in res["steps"].items()}}
    # uncompressed: zlib gains 17 % on these doubles and costs seconds
    safe_write.save_npz(outdir / "timeseries.npz", t=res["t"], q=res["q"], qt=res["qt"],
             names=np.array(STATE_NAMES), **{f"acc_{k}": v for k, v in acc.items()}, **extra)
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
        "psd_peaks_order": "strongest first (descending Welch PSD in the RMS window, below 1000 Hz)",
        "psd_peaks": {k: [{"frequency_hz": f, "psd_m2_s4_hz": float(np.interp(f, *spectra[k])),
                           "at_numerical_floor": bool(np.interp(f, *spectra[k]) < info["floor_psd"])}
                          for f in peaks[k]] for k in peaks},
        "solver": st.get("solver", "converged (Exudyn DOPRI5, step within the stability region)"),
        "rtol": rtol if solver == "paper" else None, "atol": atol, "start": start,
        "median_step_s": st.get("median_step_s"),
        "output_rate_hz": f_out,
        "perturbation": applied,
        "static_state": dict(zip(STATE_NAMES, map(float, q_static))),
        "parameters": p.source_file,
        "ringing_window_s": info["ringing_window_s"],
        "numerical_floor_psd_m2_s4_hz": info["floor_psd"],
        "psd_at_numerical_floor": info["at_floor"],
        "psd_at_numerical_floor_means": ("the box's PSD in the RMS window lies below "
                                         "numerical_floor_psd_m2_s4_hz at every frequency above 20 Hz "
                                         "(120 dB below the transient's peak PSD): no information there"),
        "linearised_damped_frequencies_hz": pp.oscillatory_modes(modes, 1000.0),
        "units": dict(UNITS, static_state=coordinate_units(STATE_NAMES),
                      perturbation=coordinate_units(applied)),
    }
    lap("postprocess_and_timeseries")
    # the results first: summary.json is complete before the pictures are drawn (written again at
    # the end with the time of every phase)
    summary["timing_s"] = timing
    safe_write.write_output(outdir / "summary.json", json.dumps(summary, indent=2))
    mine = [n for n in pp.FIGURES if figures_job is None or n not in HELPER_FIGURES]
    files = pp.save_figures(res, spectra, outdir, label, names=mine, **fig_kw)
    lap("figures")
    # Exudyn solution file (replay: python -m scenarios.view OUT) and the static snapshot
    from scenarios.common import scene
    step = max(1, int(round(f_out / 1000.0)))
    scene.write_solution_file(outdir / "solution.txt", res["t"][::step], res["q"][::step],
                               res["qt"][::step], writer="scenarios.nominal")
    lap("solution_file")
    if figures_job is not None:   # the helper's figures; the ones it could not draw drawn here
        pngs = helper.result(figures_job) or {}
        for name in HELPER_FIGURES:
            if name in pngs:
                safe_write.write_output(outdir / (name + ".png"), pngs[name])
            else:
                pp.save_figures(res, spectra, outdir, label, names=[name], **fig_kw)
        files += [n + ".png" for n in HELPER_FIGURES]
        files.sort(key=lambda n: pp.FIGURES.index(n[:-4]))
        lap("figures_from_helper")
    files.append("solution.txt")
    snap = helper.result(snapshot_job) if helper is not None else None
    if snap is not None and not np.array_equal(snap[0], q_static):
        helper.note("its static equilibrium differs from this process's")
        snap = None
    try:
        if snap is not None:
            for name, data in snap[1].items():
                safe_write.write_output(outdir / name, data)
                files.append(name)
        else:
            files += [f.name for f in scene.static_snapshot(scene.Scene(model, q_static), outdir)]
    except Exception as err:  # pictures are a convenience: never lose a finished run over them
        print(f"warning: static snapshot failed: {err}", file=sys.stderr)
    lap("static_snapshot")
    summary["timing_s"] = timing
    summary["warnings"] = res.get("warnings", [])   # validity flags (model/validity.py)
    summary.setdefault("units", {})["warnings"] = "text: one line per validity flag"
    safe_write.write_output(outdir / "summary.json", json.dumps(summary, indent=2))
    if not quiet:
        print(f"wrote {outdir}/summary.json, timeseries.npz, {', '.join(files)}", file=sys.stderr)
        print(f"{duration:g} s simulated in {st['wall_time_s']:.1f} s wall "
              f"(real-time factor {st['real_time_factor']:.2f}), {st['steps']} steps, "
              f"{st['rhs_evaluations']} rhs evaluations; solver {summary['solver']}, "
              f"atol {atol:g}" + (f", rtol {rtol:g}" if solver == "paper" else "")
              + f", start {start}", file=sys.stderr)
        print("  wall time per phase: " + ", ".join(f"{k} {v:.2f} s" for k, v in timing.items()),
              file=sys.stderr)
        for k in rms:
            print(f"  {k}: RMS {rms[k]:.4g} m/s^2, PSD peaks (strongest first) "
                  f"{', '.join(f'{f:.1f}' for f in peaks[k])} Hz"
                  + ("  [at the numerical floor]" if info["at_floor"][k] else ""), file=sys.stderr)
    return summary


def build_parser():
    from scenarios.common import cli
    ap = cli.Parser("scenarios.nominal", __doc__).add_run_options(duration=10.0, rig=True,
                                                                  solver=True)
    ap.add_argument("--parallel-figures", choices=("auto", "on", "off"), default="auto",
                    help="'on': a second process draws the static snapshot during the "
                         "integration and four of the six figures while this process draws the "
                         "others (the same files); 'off': everything drawn in this process; "
                         "'auto': 'on' when a core is free (the 1-minute load average is at "
                         "least half a core below the number of usable cores), else 'off'")
    return ap


def main(argv=None):
    ap = build_parser()
    return ap.main(argv, lambda a: run(a.speed, a.load, a.duration, a.params, a.out, a.rig,
                                       atol=a.atol, quiet=a.quiet, solver=a.solver, rtol=a.rtol,
                                       start=a.start, force=a.force,
                                       parallel_figures={"auto": None, "on": True, "off": False}[a.parallel_figures]), check=ap.check_solver)


if __name__ == "__main__":
    sys.exit(main())
