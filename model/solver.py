"""Solver setup and the dynamic run: DOPRI5 with absolute tolerance, sensors on every coordinate,
resampling on a uniform grid, progress, divergence detection (MODEL.md section 6, engine notes).
"""
from __future__ import annotations

import gc
import math
import time

import numpy as np
import exudyn as exu
from exudyn.itemInterface import SensorBody
from scipy.interpolate import CubicSpline

from model.state import DEFAULT_PERTURBATION, NDOF, STATE_NAMES
from validation.paper.ode45 import stability_edge

LIMITS = {"translation": 0.05, "rotation": 0.05}  # |q| beyond these = diverged (m, rad)


class DivergenceError(RuntimeError):
    """The solution left the physical range or became non-finite; carries time and state."""

    def __init__(self, t, q, reason):
        self.t, self.q = t, np.array(q)
        worst = int(np.nanargmax(np.where(np.isfinite(self.q), np.abs(self.q), np.inf)))
        super().__init__(f"solution diverged at t = {t:.6g} s: {reason}; worst coordinate "
                         f"{STATE_NAMES[worst]} = {self.q[worst]:.4g}; state = "
                         + ", ".join(f"{n}={v:.3g}" for n, v in zip(STATE_NAMES, self.q)))


# name: (Exudyn solver type, error control (adaptive step), automatic step). The automatic step is
# "edge": EDGE_FRACTION of the DOPRI5 stability edge of the stiffest mode (`stable_step`), or a number
# m: m / |lambda|max. Measured against a tight reference run (README "Speed", tests/test_model.py);
# every scenario uses DOPRI5, RK44 is there for that comparison.
INTEGRATORS = {
    "DOPRI5": (exu.DynamicSolverType.DOPRI5, True, "edge"),
    # classical Runge-Kutta at a fixed step: stable to 2.83, but the axle-box modes
    # (-885 +- 3817i 1/s) are damped numerically near that edge: the axle-box RMS is 31 % low at
    # 2.2, 4 % at 1.5, 0.3 % at 1.0, where it needs more evaluations than DOPRI5
    "RK44": (exu.DynamicSolverType.RK44, False, 1.0),
}
# DOPRI5's error estimate does not see the stability edge (at the edge of the axle-box modes the
# RMS is 70 times too large with no rise in rejected steps), so the step is capped below it. 0.9 of
# the edge gives the axle-box RMS of a reference run (atol 1e-10, h <= 3e-4 s, 3 s) within 4.8e-4
# at 10 km/h 20 t and 3.2e-5 at 50 km/h 10 t and 130 km/h 4 t, with 5-12 % fewer steps than the
# earlier fixed 2.6 / |lambda|max (README "Speed").
EDGE_FRACTION = 0.9
# Absolute tolerance of the healthy-bench and dataset runs (roughness excitation; the nominal
# transient keeps simulate's default 1e-8). Chosen from the accuracy-per-band table of
# benchmarks.bench_tolerance (benchmarks/README.md; 2 s bench cases, seed 50, against atol 1e-10):
# at 5e-8 every one-third octave band up to 1.12 kHz is within 0.75 % (40 km/h, the 631 Hz band of
# the box modes) and 0.19 % (80 km/h) of the tight run, the box RMS within 0.005 %, with 1.37x
# fewer steps than at 1e-8; at 1e-7 the 631 Hz band is 1.14 % off at 40 km/h. Re-run the table
# when the bench's excitation changes.
BENCH_ATOL = 5e-8
# Safety factor of DOPRI5's step-size control (the next step is this fraction of the step the
# error estimate allows) for the healthy-bench and dataset runs; the other runs keep Exudyn's 0.9.
# On the bench's roughness the estimate jumps from step to step: at 0.9 a fifth of the steps are
# rejected (each costs its seven evaluations for nothing), at 0.8 1-7 %, with 2-8 % fewer
# evaluations in all; on the healthy bench every band up to 1.12 kHz is then nearer the tight run
# than at 0.9 (40 km/h 0.31 %, 80 km/h 0.12 %), and with the roller-bearing law too except the
# rear box's 40 Hz band at 80 km/h, 60 dB below that box's strongest (3.9 % off, 2.3 % at 0.9)
# (`benchmarks.bench_tolerance --safeties`, benchmarks/README.md).
BENCH_STEP_SAFETY = 0.8


def settings(duration, atol, max_step, end_of_step_accelerations=False, adaptive=True,
             step_safety=None):
    """Exudyn's simulation settings of a run; step_safety: the step-size control's safety factor
    (None: Exudyn's default, 0.9)."""
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    if step_safety is not None:
        ti.stepSizeSafety = float(step_safety)
    ti.endTime = float(duration)
    ti.numberOfSteps = max(1, int(math.ceil(duration / max_step)))  # h_max = duration / numberOfSteps
    ti.adaptiveStep = adaptive
    ti.absoluteTolerance = float(atol)
    ti.relativeTolerance = 0.0
    ti.verboseMode = 0
    # DOPRI5 is FSAL: its 7th stage already gives the end-of-step accelerations (checked: identical
    # stored accelerations with the flag on and off), so the extra evaluation is switched off.
    # Fixed-step RK44 needs the flag for correct stored accelerations; the next step's first stage
    # repeats that state, so the contact cache computes the contacts 4 times per step.
    ti.explicit.computeEndOfStepAccelerations = end_of_step_accelerations
    # The model has no Lie-group nodes (NodeRigidBodyRxyz and NodePoint, MODEL.md 2.1): the
    # Lie-group stage updates (on by default; Exudyn's CSolverExplicit.cpp calls them at every
    # stage) have nothing to do; off, the same arithmetic on every coordinate (bitwise the same
    # trajectory, benchmarks/README.md)
    ti.explicit.useLieGroupIntegration = False
    s.solution.file.write = False
    s.solution.sensors.writePeriod = 0.0
    s.show.statistics = False
    s.show.computationTime = False
    return s


def eigenvalues(model):
    """Eigenvalues (1/s) of the model linearised at its static equilibrium (cached per equilibrium)."""
    cached = getattr(model, "_eigenvalues", None)
    if cached is not None and cached[0] is getattr(model, "q_static", None):
        return cached[1]
    from model import linearize
    q = getattr(model, "q_static", None)
    if q is None:
        q = model.static_equilibrium()
    lam = np.asarray(linearize.eigenvalues(*linearize.linearize(model, q)))
    model._eigenvalues = (model.q_static, lam)
    return lam


def max_eigenvalue(model):
    """max |eigenvalue| (1/s) of the model linearised at its static equilibrium (cached)."""
    return float(np.max(np.abs(eigenvalues(model))))


def stable_step(model, margin="edge"):
    """Largest safe explicit step (s). margin "edge": EDGE_FRACTION of the smallest DOPRI5
    stability edge over the linearised model's eigenvalues, min over lambda of
    `stability_edge`(lambda) / |lambda| (the stiffest mode is not always the one with the largest
    |lambda|: a real creep eigenvalue has a wider edge than a damped oscillatory mode of the same
    size); a number m: m / max |lambda|."""
    lam = eigenvalues(model)
    if margin == "edge":
        return float(EDGE_FRACTION * min(stability_edge(x) / abs(x) for x in lam if x != 0))
    return float(margin / max_eigenvalue(model))


def perturb(model, q, perturbation):
    q = q.copy()
    for name, v in (perturbation or {}).items():
        if name not in STATE_NAMES:
            raise ValueError(f"perturbation names unknown coordinate {name!r}; known: {STATE_NAMES}")
        q[STATE_NAMES.index(name)] += v
    return q


STARTS = ("equilibrium", "reference")


def start_state(model, start="equilibrium", perturbation=None, initial_state=None):
    """Initial (q0, qt0): initial_state if given; start="equilibrium": the static equilibrium plus
    the perturbation (default DEFAULT_PERTURBATION); "reference": the unloaded reference
    configuration q = 0 (contacts at first touch; load and gravity act from t = 0) plus the
    perturbation only if given. Zero velocities. The static equilibrium is computed in both cases
    (it sets the free-rolling spin rate)."""
    if start not in STARTS:
        raise ValueError(f"start must be one of {', '.join(STARTS)}, got {start!r}")
    if initial_state is not None:
        return tuple(np.asarray(v, dtype=float) for v in initial_state)
    if not hasattr(model, "q_static"):
        model.static_equilibrium()
    if start == "reference":
        q0 = perturb(model, np.zeros_like(model.q_static), perturbation)
    else:
        q0 = perturb(model, model.q_static, DEFAULT_PERTURBATION if perturbation is None else perturbation)
    return q0, np.zeros_like(q0)


def simulate(model, duration=10.0, atol=1e-8, f_out=5000.0, perturbation=None, progress=None,
             initial_state=None, max_step="auto", start="equilibrium", integrator="DOPRI5",
             step_safety=None):
    """Integrate from the static equilibrium (plus perturbation) and return a result dict.

    integrator: a key of INTEGRATORS: "DOPRI5" (the default, adaptive with error control: wheel-flat
    impacts and flange contact shorten its step) or a fixed-step method for comparisons.
    max_step (s): the adaptive step limit for DOPRI5, the step for the fixed-step methods.
    "auto" = `stable_step` of the model linearised at its static equilibrium (per integrator in
    INTEGRATORS; for DOPRI5 EDGE_FRACTION of its stability edge): DOPRI5's error estimate does not
    notice the stability edge of the stiff axle-box modes (measured: at h = 8e-4 s the axle-box RMS
    is 70 times too large with no rise in rejected steps), so the step is capped inside the
    stability region.
    atol (absolute tolerance) and step_safety (the step-size control's safety factor, in
    (0, 1]; None: Exudyn's 0.9; the bench runs take BENCH_STEP_SAFETY) apply to DOPRI5 only.
    The sensors store every step and the result is resampled by cubic splines on a uniform grid at
    f_out (Hz). start: "equilibrium" or "reference" (see `start_state`).
    Result: t (uniform grid at f_out), q, qt, qtt (n x 21), stats (steps, rejected_steps,
    max_step_s, rhs_evaluations, wall_time_s, real_time_factor, us_per_rhs, integrator), q0,
    qt0. Raises DivergenceError, never returns a non-finite result.
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration must be > 0 s, got {duration!r}")
    if not atol > 0:
        raise ValueError(f"atol must be > 0, got {atol!r}")
    if not f_out >= 100:
        raise ValueError(f"f_out must be >= 100 Hz, got {f_out!r}")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    if step_safety is not None and not (isinstance(step_safety, (int, float))
                                        and 0 < step_safety <= 1):
        raise ValueError(f"step_safety must be in (0, 1], got {step_safety!r}")
    if not (max_step == "auto" or (isinstance(max_step, (int, float)) and max_step > 0)):
        raise ValueError(f"max_step must be 'auto' or > 0 s, got {max_step!r}")
    q0, qt0 = start_state(model, start, perturbation, initial_state)
    name = integrator
    mbs = model.mbs
    solver_type, adaptive, margin = INTEGRATORS[name]
    if max_step == "auto":
        max_step = stable_step(model, margin)
    model.max_step_used = float(max_step)
    sensors = getattr(model, "_state_sensors", None)
    if sensors is None:   # three sensors on the all-coordinate object, added once per model
        sensors = model._state_sensors = {
            kind: mbs.AddSensor(SensorBody(bodyNumber=model.state_object, storeInternal=True,
                                           outputVariableType=ovt, writeToFile=False))
            for kind, ovt in (("q", exu.OutputVariableType.Coordinates),
                              ("qt", exu.OutputVariableType.Coordinates_t),
                              ("qtt", exu.OutputVariableType.Coordinates_tt))}
    cl = model.contact_loads
    step_report = max(duration / 10.0, 1e-9)
    limit = LIMITS["translation"]
    state = {"bad": None}

    def report(t):
        if progress is not None:
            progress(t, duration, time.perf_counter() - wall0)
        cl.next_report += step_report

    def post_step(mbs_, t):     # the divergence watch for the "loads" interface (per step)
        q = model.state(mbs_.systemData.GetODE2Coordinates())
        qmax = np.max(np.abs(q))                      # nan if any coordinate is nan
        if not qmax <= limit:
            state["bad"] = (t, q, "non-finite coordinates" if not np.isfinite(qmax)
                            else f"a coordinate exceeds {limit} (m or rad)")
            return False
        if t >= cl.next_report:
            report(t)
        return True

    # generalized interface: the contact user function watches every evaluation (no per-step
    # Python callback); the earlier load interface needs the post-step function
    watch_in_forces = model.contact_interface == "generalized"
    mbs.SetPostStepUserFunction(0 if watch_in_forces else post_step)
    mbs.Assemble()
    model.set_state(q0, qt0)
    # Exudyn's step-size control takes the RMS of the scaled errors over all 2 n engine
    # coordinates and velocities; the held coordinates' errors are zero, so the absolute
    # tolerance is scaled by sqrt(21 / n) to give the error test of the 21 state coordinates
    # (MODEL.md section 2.1)
    s = settings(duration, atol * math.sqrt(NDOF / model.n_engine), min(max_step, duration),
                 end_of_step_accelerations=not adaptive, adaptive=adaptive,
                 step_safety=step_safety)
    cl.evaluations = 0
    cl.diverged = None
    cl.next_report, cl.report = 0.0, report
    cl.limit = limit if watch_in_forces else math.inf
    gc_was_on = gc.isenabled()
    gc.disable()          # the run allocates no cycles; the collector only costs time
    wall0, cpu0 = time.perf_counter(), time.process_time()
    try:
        exu.SolveDynamic(mbs, s, solverType=solver_type)
    except Exception as err:  # the engine reports step-size collapse etc. as an exception
        if cl.diverged is not None:
            raise DivergenceError(*cl.diverged) from None
        q = model.state(mbs.systemData.GetODE2Coordinates())
        raise DivergenceError(mbs.systemData.GetTime(), q, f"solver failed ({err})") from err
    finally:
        if gc_was_on:
            gc.enable()
        cl.limit, cl.next_report, cl.report = math.inf, math.inf, None
        mbs.SetPostStepUserFunction(0)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    if state["bad"] is not None:
        raise DivergenceError(*state["bad"])
    it = mbs.sys["dynamicSolver"].it
    steps, rejected = int(it.currentStepIndex) - 1, int(it.rejectedAutomaticStepSizeSteps)
    t_end = mbs.systemData.GetTime()
    if t_end < duration * (1 - 1e-9):
        raise DivergenceError(t_end, model.state(mbs.systemData.GetODE2Coordinates()),
                              "solver stopped early")
    tgrid = np.arange(int(round(duration * f_out)) + 1) / f_out
    out = {}
    held_max = {}
    for kind, sn in sensors.items():
        data = mbs.GetSensorStoredData(sn)
        # the held coordinates' largest excursion over the stored steps (MODEL.md section 2.1)
        held_max[kind] = float(np.max(np.abs(data[:, 1 + model.held]))) if len(model.held) else 0.0
        t, v = data[:, 0], model.state(data[:, 1:])     # the 21 state coordinates
        keep = np.concatenate(([True], np.diff(t) > 0))
        arr = CubicSpline(t[keep], v[keep], axis=0)(tgrid)
        if not np.all(np.isfinite(arr)):
            raise DivergenceError(t_end, model.state(mbs.systemData.GetODE2Coordinates()),
                                  f"non-finite {kind}")
        out[kind] = arr
    n = int(model.contact_loads.evaluations)
    t_steps = np.unique(mbs.GetSensorStoredData(sensors["q"])[:, 0])   # the sensors store every step
    stats = {"steps": steps, "rejected_steps": rejected, "max_step_s": model.max_step_used,
             "median_step_s": float(np.median(np.diff(t_steps))) if len(t_steps) > 1 else None,
             "rhs_evaluations": n, "wall_time_s": wall, "cpu_time_s": cpu,
             "real_time_factor": duration / wall,
             "us_per_rhs": 1e6 * wall / max(1, n), "integrator": name,
             "held_max_abs": held_max["q"], "held_max_abs_t": held_max["qt"]}
    return {"t": tgrid, **out, "stats": stats, "q0": q0, "qt0": qt0}
