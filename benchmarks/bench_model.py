"""Speed of the Exudyn model: wall time, steps, rhs evaluations, µs per evaluation split into
engine (Exudyn: trees, connectors, integrator, callbacks) and contact (all contacts of both
wheelsets, compiled), for the nominal case.

    python -m benchmarks.bench_model [--duration 10] [--speed 50] [--load 10] [--atol 1e-8]
                                     [--params FILE]
"""
from __future__ import annotations

import sys
import time


def build_parser():
    from scenarios import cli
    ap = cli.Parser("benchmarks.bench_model", __doc__)
    ap.add_duration(10.0)
    ap.add_speed(50.0)
    ap.add_load(10.0)
    ap.add_argument("--atol", type=cli.Number("m, rad, m/s, rad/s", 0, 1, lo_open=True),
                    default=1e-8, help="absolute tolerance of the time integration")
    ap.add_params()
    return ap


def main(argv=None):
    a = build_parser().parse_args(argv)
    from model.bogie import BogieModel
    from model.parameters import load_parameters
    t0 = time.perf_counter()
    m = BogieModel(load_parameters(a.params), speed_kmh=a.speed, load_t=a.load, graphics=False)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    m.static_equilibrium()
    t_static = time.perf_counter() - t0
    cl = m.contact_loads
    inner = cl.evaluate
    acc = {"t": 0.0}

    def timed(q, qt, t=0.0):
        s = time.perf_counter()
        inner(q, qt, t)
        acc["t"] += time.perf_counter() - s
    cl.evaluate = timed
    res = m.simulate(a.duration, atol=a.atol)
    st = res["stats"]
    n = max(1, st["rhs_evaluations"])
    wall = st["wall_time_s"]
    print(f"nominal case {a.speed:g} km/h, {a.load:g} t, {a.duration:g} s, atol {a.atol:g}")
    print(f"  build {t_build:.2f} s, static equilibrium {t_static:.2f} s")
    print(f"  wall time {wall:.2f} s, real-time factor (simulated/wall) {a.duration / wall:.2f}")
    print(f"  steps {st['steps']}, rejected {st['rejected_steps']}, rhs evaluations {n} "
          f"({n / max(1, st['steps'] + st['rejected_steps']):.2f} per attempted step)")
    print(f"  per rhs evaluation: total {1e6 * wall / n:.1f} µs = contact {1e6 * acc['t'] / n:.1f} µs "
          f"+ engine and callbacks {1e6 * (wall - acc['t']) / n:.1f} µs")


    return 0


if __name__ == "__main__":
    sys.exit(main())
