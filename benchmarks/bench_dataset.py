"""Benchmark of scenarios.dataset: wall and CPU time of a whole design on --workers processes,
per-case wall times by speed, and the comparison with the target (200 cases x 2 s on 2 workers
in at most 5 minutes on an idle machine).

    python -m benchmarks.bench_dataset [--design scenarios/designs/dataset_benchmark.toml]
                                       [--workers 2] [--out DIR]

Runs the design into a fresh temporary store (or --out, which must not hold finished cases of
the design if the timing is to mean anything), so every case is computed; CPU time is user +
sys of this process and its children (the worker processes). The machine's load average before
and after is printed: on a shared machine the wall time can be several times the idle one.
"""
from __future__ import annotations

import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from scenarios.common import cli  # noqa: E402

TARGET_S = 5 * 60
DEFAULT_DESIGN = Path(__file__).resolve().parents[1] / "scenarios" / "designs" / "dataset_benchmark.toml"


def build_parser():
    ap = cli.Parser("benchmarks.bench_dataset", __doc__)
    ap.add_argument("--design", type=cli.InputFile("design file"), default=str(DEFAULT_DESIGN),
                    help="design of experiments (TOML)")
    ap.add_argument("--workers", type=cli.WORKERS, default=2, help="parallel local processes")
    ap.add_argument("--out", type=cli.OutputDir(), default=None, metavar="DIR",
                    help="dataset folder (default: a temporary folder, removed afterwards)")
    return ap


def main(argv=None):
    ap = build_parser()
    return ap.exit_code(argv, _run)


def _run(a):
    """The benchmark for the parsed options `a`; returns the exit code."""
    from scenarios.dataset import run_dataset
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(a.out) if a.out else Path(tmp) / "dataset"
        load0 = os.getloadavg()
        w0, c0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF)
        rows = run_dataset(a.design, out, workers=a.workers, progress=True)
        wall = time.perf_counter() - w0
        c1 = resource.getrusage(resource.RUSAGE_SELF)
        ch = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (c1.ru_utime - c0.ru_utime + c1.ru_stime - c0.ru_stime + ch.ru_utime + ch.ru_stime)
        per = {}
        for line in (out / "runs.log").read_text().splitlines():
            r = json.loads(line)
            per.setdefault(r["speed_kmh"], []).append(r["wall_time_s"])
        print(f"bench_dataset: {len(rows)} cases on {a.workers} workers: wall {wall:.0f} s, CPU "
              f"{cpu:.0f} s (cores busy {cpu / wall / a.workers:.0%}); target {TARGET_S} s: "
              f"{'met' if wall <= TARGET_S else 'NOT met'}; load average before "
              f"{load0[0]:.1f}, after {os.getloadavg()[0]:.1f}")
        for v in sorted(per):
            t = sorted(per[v])
            print(f"  {v:g} km/h: {len(t)} cases, case wall time median {t[len(t) // 2]:.1f} s "
                  f"(range {t[0]:.1f}-{t[-1]:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
