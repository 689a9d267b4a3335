"""Two runs of the same nominal case give bitwise-identical results: every array of
timeseries.npz, and summary.json apart from its timing fields. The runs are separate processes
(fresh imports, numba caches, Exudyn systems), started at the same time."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TIMING_FIELDS = {"wall_time_s", "real_time_factor", "us_per_rhs_evaluation", "timing_s"}
ARGS = ["--duration", "0.05", "--speed", "50", "--load", "10", "--quiet"]


def test_two_nominal_runs_are_bitwise_identical(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    procs = []
    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "scenarios.nominal", *ARGS, "--out", str(tmp_path / name / "run")],
            cwd=tmp_path / name, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    for p in procs:
        out, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    ra, rb = tmp_path / "a" / "run", tmp_path / "b" / "run"
    ta, tb = np.load(ra / "timeseries.npz"), np.load(rb / "timeseries.npz")
    assert sorted(ta.files) == sorted(tb.files)
    assert {"t", "q", "qt", "acc_ab1L"} <= set(ta.files)
    for k in ta.files:
        x, y = ta[k], tb[k]
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert x.tobytes() == y.tobytes(), f"{k} differs between two identical runs"
    # the comparison is not vacuous: the run moves and the accelerations are not zero
    assert len(ta["t"]) > 100 and np.ptp(ta["q"][:, 6]) > 0 and np.ptp(ta["acc_ab1L"]) > 0
    sa = json.loads((ra / "summary.json").read_text())
    sb = json.loads((rb / "summary.json").read_text())
    assert set(sa) == set(sb) and TIMING_FIELDS <= set(sa)
    differ = {k for k in sa if sa[k] != sb[k]}
    assert differ <= TIMING_FIELDS, f"summary fields differ: {sorted(differ - TIMING_FIELDS)}"
