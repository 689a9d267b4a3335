"""The solver options of the commands: scenarios.nominal and scenarios.sweep take --solver, --rtol,
--atol (and --start); bad values stop with a one-line error naming the option, exit code 2, and
nothing written; the sweep's case spec and key carry the solver settings."""
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios import sweep

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("module", ["scenarios.nominal", "scenarios.sweep"])
@pytest.mark.parametrize("args, option", [
    (["--solver", "ode45"], "--solver"), (["--solver", "paper", "--rtol", "0"], "--rtol"),
    (["--solver", "paper", "--rtol", "nan"], "--rtol"), (["--solver", "paper", "--atol", "-1e-6"], "--atol"),
    (["--solver", "paper", "--atol", "inf"], "--atol"), (["--rtol", "1e-3"], "--rtol"),
    (["--start", "rest"], "--start")])
def test_bad_solver_options_exit_2_nothing_written(tmp_path, module, args, option):
    out = tmp_path / "out"
    extra = ["--speeds", "50", "--loads", "10"] if module == "scenarios.sweep" else []
    p = subprocess.run([sys.executable, "-m", module, "--duration", "0.01", "--out", str(out),
                        *extra, *args], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    err = [ln for ln in p.stderr.splitlines() if "error" in ln]
    assert len(err) == 1 and option in err[0], p.stderr
    assert not out.exists()


def test_case_key_and_spec_carry_the_solver_settings():
    base = sweep.make_spec(50, 10, 1.0)
    assert (base["solver"], base["rtol"], base["start"]) == ("converged", None, "equilibrium")
    k = sweep.case_key(base)
    assert sweep.case_key({"speed_kmh": 50, "load_t": 10, "duration_s": 1.0}) == k
    keys = {sweep.case_key(sweep.make_spec(50, 10, 1.0, **kw)) for kw in (
        {"solver": "paper"}, {"solver": "paper", "rtol": 1e-4}, {"solver": "paper", "atol": 1e-7},
        {"start": "reference"}, {"solver": "paper", "start": "reference"})}
    assert len(keys) == 5 and k not in keys


def test_sweep_case_with_the_paper_solver():
    """One case run in-process: the paper solver's defaults are recorded with the result."""
    r = sweep.run_case(sweep.make_spec(50, 10, 0.05, solver="paper"))
    assert r["status"] == "ok", r["message"]
    assert (r["rtol_used"], r["atol_used"]) == (1e-3, 1e-6)
    assert r["spec"]["solver"] == "paper" and r["median_step_s"] > 0
    assert r["steps"] > 0 and all(v > 0 for v in r["rms"].values())
