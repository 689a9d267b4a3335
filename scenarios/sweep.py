"""Speed x load sweep of the axle-box accelerations (the paper's Figures 16 and 17).

    python -m scenarios.sweep [--speeds 10:130:5] [--loads 0:20:2] [--duration 10]
                              [--out results/sweep] [--workers N] [--params FILE]
                              [--rig two-roller] [--scheduler ADDRESS]
                              [--solver converged|paper] [--rtol R] [--atol A]
                              [--start equilibrium|reference]

``--speeds`` (km/h) and ``--loads`` (t) take a list ``20,60`` or an inclusive range
``start:stop:step``. The default is the paper's grid: 25 speeds x 11 loads = 275 runs of 10 s.

One case = ``BogieModel(params, speed, load, rig, graphics=False)``, ``static_equilibrium()``,
``simulate(duration)`` (the solver's default atol, default perturbation; ``--solver paper``:
MATLAB ode45's algorithm at --rtol/--atol, default 1e-3/1e-6; ``--start reference``: from q = 0), then
``postprocess.summarize_boxes(result, 5000 Hz)``: RMS of the vertical acceleration of each axle
box (ab1L, ab1R, ab2L, ab2R, transient excluded) and its PSD peaks. A case ends ``ok``,
``diverged`` (with the time; the sweep goes on) or ``error`` (with the message).

Cases run in separate processes (``ProcessPoolExecutor``, spawn context, at most --workers at a
time) or, with ``--scheduler``, on a dask.distributed cluster (optional extra ``dask``; start
its workers with ``--nthreads 1``: a process runs one case at a time). Every finished case is
written at once and atomically to ``OUT/cases/<key>.json``; running the same command again
skips the finished cases, so an interrupted sweep loses only the cases that were running. The
key (`case_key`) hashes everything that determines a result: SWEEP_SCHEMA, the contents of
model/*.py and contact/*.py and the versions of exudyn/numpy/scipy/numba (`code_version`), the
parameter file's *content*, speed, load, duration, rig, solver, rtol, atol, start, output rate
and the test hook
``force_diverge``. Changing any of them reruns the case; bump SWEEP_SCHEMA when the
summarisation in this file changes.

Outputs in OUT:
  sweep.csv       one row per case of the requested grid (sorted by load, then speed),
                  rewritten atomically after every finished case; unfinished cases: "pending".
                  wall_time_s is the whole case (build, statics, run, post-processing);
                  real_time_factor = simulated time / wall time of the time integration.
  thresholds.csv  per load, the threshold speed of the front (and rear) RMS drop, rule below.
  fig16_rms_front.png, fig17_rms_rear.png, fig_rms_map.png (needs >= 2 speeds).
  runs.log        one JSON line per case run recorded by this output folder.

Threshold rule (`thresholds`): for one load, with the ok cases sorted by speed v_0 < v_1 < ...
and the front RMS r_k = (RMS ab1L + RMS ab1R) / 2, the threshold speed is the first v_k (k >= 1)
with r_k < DROP_FRACTION (0.5) * max(r_0 .. r_{k-1}), i.e. the acceleration has fallen below
half of its largest value at lower speeds; "none" if no speed satisfies it. The paper reports
50 km/h at 4 t, 80 km/h at 10 t and 120 km/h at 20 t.

Test hooks: ``force_diverge`` (spec field, run_sweep argument, hidden --force-diverge LIMIT)
sets model.solver.LIMITS to LIMIT during the case, so that the solver's own divergence check
fires; the environment variable BOGLAB_SWEEP_RUN_LOG names a file to which every case run
appends one line (its key) when it starts, in whatever process it runs.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import csv
import hashlib
import io
import json
import math
import multiprocessing as mp
import os
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

SWEEP_SCHEMA = 1
F_OUT = 5000.0
BOX_KEYS = ("ab1L", "ab1R", "ab2L", "ab2R")
N_PEAKS = 2
DROP_FRACTION = 0.5
DEFAULT_SPEEDS = "10:130:5"
DEFAULT_LOADS = "0:20:2"
RIGS = ("two-roller", "one-roller", "both-driven", "track")  # = model.bogie.RIGS (no exudyn import)
PAPER_THRESHOLDS_KMH = {4.0: 50.0, 10.0: 80.0, 20.0: 120.0}
ROOT = Path(__file__).resolve().parents[1]
RUN_LOG_ENV = "BOGLAB_SWEEP_RUN_LOG"

CSV_COLUMNS = (["speed_kmh", "load_t"] + [f"rms_{k}" for k in BOX_KEYS] + ["rms_front", "rms_rear"]
               + [f"psd_peak{i + 1}_{k}" for k in BOX_KEYS for i in range(N_PEAKS)]
               + ["status", "diverged_at_s", "wall_time_s", "steps", "real_time_factor",
                  "duration_s", "key", "message"])


class UsageError(ValueError):
    """A bad option; the message names it."""


# --------------------------------------------------------------------------------------------
# grid parsing and validation
def parse_values(text, option):
    """'20,60' -> [20.0, 60.0]; '10:130:5' -> 10, 15, ..., 130 (inclusive); sorted, unique."""
    if not isinstance(text, str):
        values = [float(v) for v in text]
    else:
        s = text.strip()
        if not s:
            raise UsageError(f"{option}: empty list")
        if ":" in s:
            parts = s.split(":")
            if len(parts) != 3:
                raise UsageError(f"{option}: bad range {text!r}, expected start:stop:step")
            try:
                a, b, h = (float(x) for x in parts)
            except ValueError:
                raise UsageError(f"{option}: bad range {text!r}, expected numbers start:stop:step") from None
            if not all(math.isfinite(x) for x in (a, b, h)) or h <= 0 or b < a:
                raise UsageError(f"{option}: bad range {text!r}, need step > 0 and stop >= start")
            n = int(math.floor((b - a) / h + 1e-9))
            if n > 100000:
                raise UsageError(f"{option}: range {text!r} has too many values")
            values = [round(a + i * h, 10) for i in range(n + 1)]
        else:
            try:
                values = [float(x) for x in s.split(",")]
            except ValueError:
                raise UsageError(f"{option}: bad list {text!r}, expected numbers like 20,60 "
                                 "or a range start:stop:step") from None
    if not values:
        raise UsageError(f"{option}: empty list")
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{option}: values must be finite, got {text!r}")
    return sorted(set(values))


def _check_grid(speeds, loads, duration, workers, rig):
    speeds = parse_values(speeds, "--speeds")
    loads = parse_values(loads, "--loads")
    bad = [v for v in speeds if not 0 < v <= 400]
    if bad:
        raise UsageError(f"--speeds: speeds must lie in (0, 400] km/h, got {bad[0]:g}")
    bad = [v for v in loads if not 0 <= v <= 40]
    if bad:
        raise UsageError(f"--loads: loads must lie in [0, 40] t, got {bad[0]:g}")
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise UsageError(f"--duration: must be > 0 s, got {duration!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UsageError(f"--workers: must be an integer >= 1, got {workers!r}")
    if rig not in RIGS:
        raise UsageError(f"--rig: must be one of {', '.join(RIGS)}, got {rig!r}")
    return speeds, loads, float(duration), workers


def _check_solver(solver, rtol, atol, start):
    if solver not in ("converged", "paper"):
        raise UsageError(f"--solver: must be converged or paper, got {solver!r}")
    for opt, v in (("--rtol", rtol), ("--atol", atol)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise UsageError(f"{opt}: must be a finite number > 0, got {v}")
    if rtol is not None and solver != "paper":
        raise UsageError("--rtol: applies to --solver paper only (the converged solver uses --atol)")
    if start not in ("equilibrium", "reference"):
        raise UsageError(f"--start: must be equilibrium or reference, got {start!r}")


# --------------------------------------------------------------------------------------------
# specs and cache keys
def code_version(root=None):
    """SWEEP_SCHEMA + sha256 of model/*.py and contact/*.py + versions of the numeric stack
    (computed afresh on every call: other people edit the model while sweeps run)."""
    root = Path(root) if root else ROOT
    from importlib import metadata
    h = hashlib.sha256(f"sweep-schema={SWEEP_SCHEMA}\n".encode())
    for pkg in ("model", "contact"):
        for f in sorted((root / pkg).glob("*.py")):
            h.update(f"{pkg}/{f.name}\n".encode())
            h.update(hashlib.sha256(f.read_bytes()).digest())
    for dist in ("exudyn", "numpy", "scipy", "numba"):
        try:
            h.update(f"{dist}={metadata.version(dist)}\n".encode())
        except metadata.PackageNotFoundError:
            h.update(f"{dist}=missing\n".encode())
    return f"{SWEEP_SCHEMA}-{h.hexdigest()[:16]}"


def _default_params_file():
    return ROOT / "model" / "y21_boglab.toml"  # = model.parameters.DEFAULT_FILE


def make_spec(speed, load, duration=10.0, rig="two-roller", params=None, atol=None,
              f_out=F_OUT, force_diverge=None, params_text=None, code=None, solver="converged",
              rtol=None, start="equilibrium"):
    """A case description (plain dict, picklable). params: file path (None = default set);
    its content travels in the spec, so workers elsewhere need no access to the file.
    solver "converged" or "paper"; rtol, atol None = that solver's default."""
    path = Path(params) if params else _default_params_file()
    if params_text is None:
        params_text = path.read_text()
    spec = {"speed_kmh": float(speed), "load_t": float(load), "duration_s": float(duration),
            "rig": rig, "atol": None if atol is None else float(atol), "f_out_hz": float(f_out),
            "solver": solver, "rtol": None if rtol is None else float(rtol), "start": start,
            "params_path": str(path), "params_text": params_text,
            "params_sha256": hashlib.sha256(params_text.encode()).hexdigest(),
            "code_version": code or code_version()}
    if force_diverge is not None:
        spec["force_diverge"] = float(force_diverge)
    return spec


def _normalize(spec):
    """Fill the defaults of a partial spec such as {"speed_kmh": 50, "load_t": 10}."""
    s = dict(spec)
    if "params_text" not in s:
        base = make_spec(s["speed_kmh"], s["load_t"], s.get("duration_s", 10.0),
                         s.get("rig", "two-roller"), s.get("params_path"), s.get("atol"),
                         s.get("f_out_hz", F_OUT), s.get("force_diverge"),
                         solver=s.get("solver", "converged"), rtol=s.get("rtol"),
                         start=s.get("start", "equilibrium"))
        base.update(s)
        s = base
    s.setdefault("params_sha256", hashlib.sha256(s["params_text"].encode()).hexdigest())
    s.setdefault("code_version", code_version())
    for k, d in (("duration_s", 10.0), ("rig", "two-roller"), ("atol", None), ("f_out_hz", F_OUT),
                 ("solver", "converged"), ("rtol", None), ("start", "equilibrium")):
        s.setdefault(k, d)
    return s


def case_key(spec):
    """sha256 (32 hex digits) of everything that determines the result of a case (not the
    parameter file's path: its content)."""
    s = _normalize(spec)
    det = {"schema": SWEEP_SCHEMA, "code": s["code_version"], "params": s["params_sha256"],
           "speed_kmh": float(s["speed_kmh"]), "load_t": float(s["load_t"]),
           "duration_s": float(s["duration_s"]), "rig": s["rig"],
           "atol": None if s["atol"] is None else float(s["atol"]),
           "solver": s["solver"], "rtol": None if s["rtol"] is None else float(s["rtol"]),
           "start": s["start"],
           "f_out_hz": float(s["f_out_hz"]), "force_diverge": s.get("force_diverge")}
    return hashlib.sha256(json.dumps(det, sort_keys=True).encode()).hexdigest()[:32]


# --------------------------------------------------------------------------------------------
# one case (runs in a worker process)
_CASE_LOCK = threading.Lock()  # one case at a time per process (LIMITS patch, stdout capture)
_PARAMS_CACHE = {}
_WORKER_CODE = {}  # code version of the model code this process has imported (hashed once)


def _load_params_text(text, sha):
    if sha not in _PARAMS_CACHE:
        from model.parameters import load_parameters
        with tempfile.TemporaryDirectory() as d:
            f = Path(d) / "params.toml"
            f.write_text(text)
            _PARAMS_CACHE[sha] = load_parameters(f)
    return _PARAMS_CACHE[sha]


def _log_run(key):
    path = os.environ.get(RUN_LOG_ENV)
    if path:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            os.write(fd, f"{key} {os.getpid()}\n".encode())
        finally:
            os.close(fd)


def run_case(spec):
    """Run one case; never raises for a failing case. Returns a JSON-able dict with status
    ok / diverged / error, rms {box: m/s^2}, psd_peaks {box: [Hz, ...]}, diverged_at_s,
    message, wall_time_s, steps, real_time_factor, ..."""
    spec = _normalize(spec)
    key = case_key(spec)
    public = {k: v for k, v in spec.items() if k != "params_text"}
    res = {"key": key, "spec": public, "status": "error", "rms": None, "psd_peaks": None,
           "diverged_at_s": None, "message": "", "steps": None, "rejected_steps": None,
           "rhs_evaluations": None, "sim_wall_time_s": None, "real_time_factor": None,
           "rms_window_s": None, "atol_used": spec["atol"], "rtol_used": spec["rtol"],
           "median_step_s": None, "worker_code_version": None,
           "pid": os.getpid(), "host": socket.gethostname(), "started_unix": time.time()}
    w0 = time.perf_counter()
    with _CASE_LOCK, contextlib.redirect_stdout(io.StringIO()):
        _log_run(key)
        solver = None
        try:
            from model import solver, postprocess
            from model.bogie import BogieModel
            if "v" not in _WORKER_CODE:
                _WORKER_CODE["v"] = code_version(Path(solver.__file__).resolve().parents[1])
            res["worker_code_version"] = _WORKER_CODE["v"]
            import inspect
            from model import paper_solver
            sim = paper_solver.simulate_paper if spec["solver"] == "paper" else solver.simulate
            defaults = inspect.signature(sim).parameters
            if res["atol_used"] is None:
                res["atol_used"] = defaults["atol"].default
            if res["rtol_used"] is None and spec["solver"] == "paper":
                res["rtol_used"] = defaults["rtol"].default
            params = _load_params_text(spec["params_text"], spec["params_sha256"])
            saved = dict(solver.LIMITS)
            if spec.get("force_diverge") is not None:
                solver.LIMITS.update(translation=spec["force_diverge"], rotation=spec["force_diverge"])
            try:
                model = BogieModel(params, spec["speed_kmh"], spec["load_t"], spec["rig"],
                                   graphics=False)
                model.static_equilibrium()
                kw = {k: spec[k] for k in ("atol", "rtol") if spec[k] is not None}
                result = model.simulate(spec["duration_s"], f_out=spec["f_out_hz"],
                                        solver=spec["solver"], start=spec["start"], **kw)
            finally:
                solver.LIMITS.clear()
                solver.LIMITS.update(saved)
            rms, peaks, _, t0 = postprocess.summarize_boxes(result, spec["f_out_hz"])
            st = result["stats"]
            res.update(status="ok", rms=rms, psd_peaks=peaks, steps=st["steps"],
                       rejected_steps=st["rejected_steps"], rhs_evaluations=st["rhs_evaluations"],
                       sim_wall_time_s=st["wall_time_s"], real_time_factor=st["real_time_factor"],
                       rms_window_s=[t0, spec["duration_s"]], median_step_s=st.get("median_step_s"))
        except Exception as err:  # noqa: BLE001 - a failing case is a result, not a crash
            if solver is not None and isinstance(err, solver.DivergenceError):
                res.update(status="diverged", diverged_at_s=float(err.t), message=str(err)[:600])
            else:
                res.update(status="error", message=f"{type(err).__name__}: {err}"[:2000])
    res["wall_time_s"] = time.perf_counter() - w0
    return res


# --------------------------------------------------------------------------------------------
# store
def _atomic_write(path, text):
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _load_case(cases_dir, key):
    f = cases_dir / f"{key}.json"
    try:
        data = json.loads(f.read_text())
    except (OSError, ValueError):
        return None
    return data if data.get("key") == key and data.get("status") in ("ok", "diverged", "error") else None


def _row(spec, r):
    row = {c: "" for c in CSV_COLUMNS}
    row.update(speed_kmh=spec["speed_kmh"], load_t=spec["load_t"], duration_s=spec["duration_s"],
               key=case_key(spec), status="pending")
    if r is None:
        return row
    row.update(status=r["status"], wall_time_s=r.get("wall_time_s", ""),
               message=(r.get("message") or "").split("; state =")[0][:300])
    if r["status"] == "ok":
        rms = r["rms"]
        for k in BOX_KEYS:
            row[f"rms_{k}"] = rms[k]
            for i in range(N_PEAKS):
                pk = r["psd_peaks"][k]
                row[f"psd_peak{i + 1}_{k}"] = pk[i] if i < len(pk) else ""
        row["rms_front"] = 0.5 * (rms["ab1L"] + rms["ab1R"])
        row["rms_rear"] = 0.5 * (rms["ab2L"] + rms["ab2R"])
        row.update(steps=r["steps"], real_time_factor=r["real_time_factor"])
    elif r["status"] == "diverged":
        row["diverged_at_s"] = r["diverged_at_s"]
    return row


def _write_csv(path, rows, columns=CSV_COLUMNS):
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    _atomic_write(path, buf.getvalue())


# --------------------------------------------------------------------------------------------
# thresholds and figures
def thresholds(rows, fraction=DROP_FRACTION):
    """Per load: first speed whose RMS is below `fraction` x the maximum RMS at lower speeds
    (front = mean of ab1L/ab1R, rear = mean of ab2L/ab2R); ok cases only; "none" if no drop."""
    out = []
    for load in sorted({float(r["load_t"]) for r in rows}):
        sel = sorted((r for r in rows if float(r["load_t"]) == load and r["status"] == "ok"),
                     key=lambda r: float(r["speed_kmh"]))
        rec = {"load_t": load}
        for side in ("front", "rear"):
            thr, peak, peak_v, at = "none", "", "", ""
            best, best_v = -math.inf, None
            for r in sel:
                v, x = float(r["speed_kmh"]), float(r[f"rms_{side}"])
                if best_v is not None and x < fraction * best:
                    thr, peak, peak_v, at = v, best, best_v, x
                    break
                if x > best:
                    best, best_v = x, v
            rec[f"threshold_{side}_kmh"] = thr
            rec[f"rms_{side}_max_below_m_s2"] = peak
            rec[f"speed_of_{side}_max_kmh"] = peak_v
            rec[f"rms_{side}_at_threshold_m_s2"] = at
        rec["n_ok_speeds"] = len(sel)
        rec["paper_threshold_kmh"] = PAPER_THRESHOLDS_KMH.get(load, "")
        rec["rule"] = f"first speed with front/rear RMS < {fraction:g} x max RMS at lower speeds"
        out.append(rec)
    return out


def save_figures(out, rows, speeds, loads):
    """fig16_rms_front.png, fig17_rms_rear.png, fig_rms_map.png; [] if fewer than 2 speeds."""
    if len(speeds) < 2:
        return []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = Path(out)
    grid = {k: np.full((len(loads), len(speeds)), np.nan)
            for k in [*BOX_KEYS, "front", "rear"]}
    si = {v: i for i, v in enumerate(speeds)}
    li = {m: i for i, m in enumerate(loads)}
    for r in rows:
        if r["status"] != "ok":
            continue
        i, j = li[float(r["load_t"])], si[float(r["speed_kmh"])]
        for k in BOX_KEYS:
            grid[k][i, j] = float(r[f"rms_{k}"])
        grid["front"][i, j] = float(r["rms_front"])
        grid["rear"][i, j] = float(r["rms_rear"])
    files = []
    cmap = plt.get_cmap("viridis")
    for name, boxes, label in (("fig16_rms_front", ("ab1L", "ab1R"), "front (on the rollers)"),
                               ("fig17_rms_rear", ("ab2L", "ab2R"), "rear (on the rail)")):
        fig, axs = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
        for ax, b in zip(axs, boxes):
            for i, m in enumerate(loads):
                ax.plot(speeds, grid[b][i], "o-", ms=3, lw=1,
                        color=cmap(i / max(1, len(loads) - 1)), label=f"{m:g} t")
            ax.set_xlabel("speed (km/h)")
            ax.set_ylabel("RMS vertical acceleration (m/s²)")
            ax.set_title(f"axle box {b}")
            ax.grid(alpha=0.3)
        axs[-1].legend(title="load", fontsize=7, ncol=2)
        fig.suptitle(f"RMS of the {label} axle-box vertical acceleration")
        fig.tight_layout()
        fig.savefig(out / f"{name}.png", dpi=110)
        plt.close(fig)
        files.append(f"{name}.png")
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, side in zip(axs, ("front", "rear")):
        pc = ax.pcolormesh(speeds, loads, np.ma.masked_invalid(grid[side]), shading="nearest",
                           cmap="viridis")
        fig.colorbar(pc, ax=ax, label="RMS vertical acceleration (m/s²)")
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel("load (t)")
        ax.set_title(f"{side} axle boxes (mean of L and R)")
    fig.tight_layout()
    fig.savefig(out / "fig_rms_map.png", dpi=110)
    plt.close(fig)
    files.append("fig_rms_map.png")
    return files


# --------------------------------------------------------------------------------------------
# the sweep
def _say(msg):
    """Print to stderr; a closed stderr (e.g. piped into head) must not stop the sweep."""
    try:
        print(msg, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _fmt_s(s):
    if s is None or not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


class _Progress:
    def __init__(self, total, done, todo, enabled):
        self.total, self.done, self.todo, self.new = total, done, todo, 0
        self.t0 = time.perf_counter()
        self.enabled = enabled
        if enabled:
            _say(f"sweep: {total} cases, {done} already finished, {todo} to run")

    def update(self, r):
        self.done += 1
        self.new += 1
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        left = el / self.new * (self.todo - self.new)
        s = r["spec"]
        what = r["status"] + (f" at {r['diverged_at_s']:.4g} s" if r["status"] == "diverged" else "")
        _say(f"[{self.done:{len(str(self.total))}d}/{self.total}] {s['speed_kmh']:g} km/h "
             f"{s['load_t']:g} t: {what} ({r.get('wall_time_s', 0):.1f} s)  elapsed "
             f"{_fmt_s(el)}, left ~{_fmt_s(left)}")


def _force_for(force_diverge, speed, load):
    if force_diverge is None:
        return None
    if isinstance(force_diverge, dict):
        return force_diverge.get((float(speed), float(load)))
    return float(force_diverge)


def _run_pool(todo, workers, record, should_stop):
    """Local processes, at most `workers` cases in flight (so a stop loses only those)."""
    queue = list(todo)
    attempts = {}
    ctx = mp.get_context("spawn")
    lost = []
    while queue and not should_stop():
        n = min(workers, len(queue))
        broken = False
        with cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx) as ex:
            inflight = {}

            def fill():
                while queue and len(inflight) < n and not should_stop() and not broken:
                    spec = queue.pop(0)
                    inflight[ex.submit(run_case, spec)] = spec

            fill()
            try:
                while inflight:
                    done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                    for f in done:
                        spec = inflight.pop(f)
                        try:
                            record(f.result())
                        except cf.process.BrokenProcessPool:
                            broken = True
                            k = case_key(spec)
                            attempts[k] = attempts.get(k, 0) + 1
                            if attempts[k] >= 2:
                                lost.append(spec)
                            else:
                                queue.insert(0, spec)
                    fill()
            except BaseException:
                ex.shutdown(wait=False, cancel_futures=True)
                raise
    return lost


def _run_dask(todo, scheduler, record, should_stop):
    try:
        from dask.distributed import Client, as_completed
    except ImportError as err:
        raise RuntimeError("--scheduler needs dask.distributed: pip install -e '.[dask]'") from err
    own = not hasattr(scheduler, "submit")
    client = Client(scheduler) if own else scheduler
    try:
        futures = [client.submit(run_case, spec, key=f"boglab-sweep-{case_key(spec)}")
                   for spec in todo]
        lost = []
        ac = as_completed(futures)
        for f in ac:
            try:
                record(f.result())
            except Exception as err:  # noqa: BLE001 - infrastructure failure: not cached
                _say(f"sweep: a dask task failed ({type(err).__name__}: {err}); not cached")
                lost.append(f)
            if should_stop():
                client.cancel([g for g in futures if not g.done()])
                break
        return lost
    finally:
        if own:
            client.close()


def run_sweep(speeds, loads, duration=10.0, out="results/sweep", workers=None, params=None,
              rig="two-roller", scheduler=None, progress=True, *, max_cases=None,
              force_diverge=None, atol=None, figures=True, solver="converged", rtol=None,
              start="equilibrium"):
    """Run the grid speeds x loads (lists or strings like '10:130:5'), skipping cached cases.
    Returns the CSV rows (dicts, sorted by load then speed). max_cases: stop after that many
    newly finished cases (cases already running are still recorded). force_diverge: LIMIT for
    all cases or {(speed, load): LIMIT} (test hook). solver "converged" (default) or "paper"
    (MATLAB ode45's algorithm), rtol (paper only) and atol (None: the solver's default), start
    "equilibrium" or "reference"; all four are part of every case's spec and key."""
    speeds, loads, duration, workers = _check_grid(speeds, loads, duration, workers, rig)
    _check_solver(solver, rtol, atol, start)
    if params is not None and not Path(params).is_file():
        raise UsageError(f"--params: parameter file not found: {params}")
    out = Path(out)
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    params_text = Path(params or _default_params_file()).read_text()
    code = code_version()
    specs = [make_spec(v, m, duration, rig, params, atol, F_OUT, _force_for(force_diverge, v, m),
                       params_text=params_text, code=code, solver=solver, rtol=rtol, start=start)
             for m in loads for v in speeds]
    keys = [case_key(s) for s in specs]
    results = {k: _load_case(cases_dir, k) for k in keys}
    todo = [s for s, k in zip(specs, keys) if results[k] is None]
    prog = _Progress(len(specs), len(specs) - len(todo), len(todo), progress)
    state = {"new": 0}
    lock = threading.Lock()

    def rows():
        return [_row(s, results[k]) for s, k in zip(specs, keys)]

    def record(r):
        with lock:
            k = r["key"]
            if r.get("worker_code_version") not in (None, r["spec"]["code_version"]):
                _say(f"sweep: case {k} ran on different model code "
                     f"({r['worker_code_version']} != {r['spec']['code_version']}); not cached")
            else:
                _atomic_write(cases_dir / f"{k}.json", json.dumps(r, indent=1))
                with open(out / "runs.log", "a") as fh:
                    fh.write(json.dumps({"key": k, "speed_kmh": r["spec"]["speed_kmh"],
                                         "load_t": r["spec"]["load_t"], "status": r["status"],
                                         "pid": r["pid"], "host": r["host"],
                                         "wall_time_s": r["wall_time_s"]}) + "\n")
            results[k] = r
            state["new"] += 1
            _write_csv(out / "sweep.csv", rows())
            prog.update(r)

    def should_stop():
        return max_cases is not None and state["new"] >= max_cases

    _write_csv(out / "sweep.csv", rows())
    lost = []
    if todo:
        try:
            if scheduler is not None:
                lost = _run_dask(todo, scheduler, record, should_stop)
            else:
                lost = _run_pool(todo, workers, record, should_stop)
        except KeyboardInterrupt:
            n = sum(r is not None for r in results.values())
            _say(f"\nsweep: interrupted, {n}/{len(specs)} cases stored in {cases_dir}; "
                 "run the same command again to continue")
            raise
    if lost:
        _say(f"sweep: {len(lost)} case(s) lost (worker process died); rerun to retry")
    table = rows()
    _write_csv(out / "sweep.csv", table)
    if all(r["status"] != "pending" for r in table):
        thr = thresholds(table)
        cols = list(thr[0]) if thr else ["load_t"]
        _write_csv(out / "thresholds.csv", thr, cols)
        if figures:
            save_figures(out, table, speeds, loads)
    return table


# --------------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2
        raise UsageError(message)


def main(argv=None):
    ap = _Parser(prog="python -m scenarios.sweep", description=__doc__.split("\n")[0])
    ap.add_argument("--speeds", default=DEFAULT_SPEEDS, help="km/h: list 20,60 or range start:stop:step")
    ap.add_argument("--loads", default=DEFAULT_LOADS, help="t: list 0,10 or range start:stop:step")
    ap.add_argument("--duration", default="10", help="simulated time per case (s), default 10")
    ap.add_argument("--out", default="results/sweep")
    ap.add_argument("--workers", default=None, help="parallel processes (default: all cores)")
    ap.add_argument("--params", default=None, help="parameter TOML (default model/y21_boglab.toml)")
    ap.add_argument("--rig", default="two-roller", choices=RIGS)
    ap.add_argument("--scheduler", default=None, help="dask.distributed scheduler address")
    ap.add_argument("--quiet", action="store_true", help="no progress display")
    ap.add_argument("--force-diverge", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--solver", default="converged",
                    help="converged (default) or paper (MATLAB ode45's algorithm)")
    ap.add_argument("--rtol", default=None, help="relative tolerance > 0, --solver paper only "
                                                 "(default 1e-3)")
    ap.add_argument("--atol", default=None,
                    help="absolute tolerance > 0 (default 1e-8 converged, 1e-6 paper)")
    ap.add_argument("--start", default="equilibrium", help="equilibrium (default) or reference")
    try:
        a = ap.parse_args(argv)
        try:
            duration = float(a.duration)
        except ValueError:
            raise UsageError(f"--duration: not a number: {a.duration!r}") from None
        workers = None
        if a.workers is not None:
            try:
                workers = int(a.workers)
            except ValueError:
                raise UsageError(f"--workers: not an integer: {a.workers!r}") from None
        _check_grid(a.speeds, a.loads, duration, workers, a.rig)
        tol = {}
        for opt in ("rtol", "atol"):
            v = getattr(a, opt)
            try:
                tol[opt] = None if v is None else float(v)
            except ValueError:
                raise UsageError(f"--{opt}: not a number: {v!r}") from None
        _check_solver(a.solver, tol["rtol"], tol["atol"], a.start)
        if a.params is not None:
            if not Path(a.params).is_file():
                raise UsageError(f"--params: parameter file not found: {a.params}")
            from model.parameters import load_parameters
            try:
                load_parameters(a.params)
            except ValueError as err:
                raise UsageError(f"--params: {err}") from None
    except UsageError as err:
        _say(f"sweep: error: {err}")
        return 2
    try:
        table = run_sweep(a.speeds, a.loads, duration, a.out, workers, a.params, a.rig,
                          a.scheduler, progress=not a.quiet, force_diverge=a.force_diverge,
                          solver=a.solver, rtol=tol["rtol"], atol=tol["atol"], start=a.start)
    except KeyboardInterrupt:
        return 130
    counts = {}
    for r in table:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    _say(f"sweep: {len(table)} cases: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
         + f"; wrote {Path(a.out) / 'sweep.csv'}")
    thr = Path(a.out) / "thresholds.csv"
    if thr.exists():
        for rec in csv.DictReader(thr.open()):
            t = rec["threshold_front_kmh"]
            _say(f"  {float(rec['load_t']):g} t: front RMS "
                 + ("shows no drop" if t == "none" else f"drops at {float(t):g} km/h")
                 + (f" (paper: {float(rec['paper_threshold_kmh']):g} km/h)"
                    if rec["paper_threshold_kmh"] else ""))
    return 0 if counts.get("pending", 0) == 0 else 1


if __name__ == "__main__":
    from scenarios import sweep as _sweep  # so that workers unpickle scenarios.sweep.run_case
    sys.exit(_sweep.main())
