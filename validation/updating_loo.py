"""Leave one bogie unit out of a library: how the corner model update (k_pz, c_eq at the fault's
corner, model/monitoring/updating.py) does on units it has not seen, measured on the library
alone.

    python -m validation.updating_loo --library LIB [--prior fault|fleet] [--widen F]
                                      [--order linear|quadratic] [--c-floor F]
                                      [--out results/updating_loo]

Every suspension-fault run of the library (weak_spring, lenoir_lost, lenoir_seized) is updated
at its own corner against the library without its bogie unit (with its own fault's prior: the
right call), at every temperature of updating.TEMPERS up to the first whose 90 % intervals hold
the true k_pz and c_eq (the unit's draw with the fault applied) in at least 90 % of the runs; the
table gives per corner, and per corner and fault, that temperature, the coverage there and
untempered, and the median relative errors of the posterior medians (c_eq's against at least
0.1 x nominal). The options set the choices the module's defaults were made from
(scenarios/IDENTIFY.md). Nothing is written into the library; OUT/updating_loo.md.
"""
from __future__ import annotations

import sys
from pathlib import Path


def build_parser():
    from scenarios.common import cli
    from validation.library_loo import add_library_option
    ap = cli.Parser("validation.updating_loo", __doc__)
    add_library_option(ap)
    ap.add_argument("--prior", choices=("fault", "fleet"), default=None,
                    help="the prior: given the fault (its library runs and the fleet's scatter) "
                         "or the fleet and every fault's range; default: the module's")
    ap.add_argument("--widen", type=cli.Number("-", 1e-3, 1e3), default=None, metavar="F",
                    help="the fault prior's standard deviations x F; default: the module's")
    ap.add_argument("--order", choices=("linear", "quadratic"), default=None,
                    help="the surrogate's order in (ln k_pz, ln c_eq); default: the module's")
    ap.add_argument("--c-floor", type=cli.Number("-", 1e-3, 1e3), default=None, metavar="F",
                    help="the c_eq log shift, x the nominal c_eq; default: the module's")
    ap.add_out(default="results/updating_loo", help="output folder (updating_loo.md)")
    return ap


def main(argv=None):
    ap = build_parser()
    a = ap.parse_args(argv)
    from model.monitoring import updating
    from model.parameters import load_parameters
    from scenarios.identify import library_bench_text
    from validation.library_loo import read_library
    lib = read_library(ap, a.library)
    for name, val in (("PRIOR", a.prior), ("PRIOR_WIDEN", a.widen), ("ORDER", a.order),
                      ("C_FLOOR", a.c_floor)):
        if val is not None:
            setattr(updating, name, val)
    pfile = Path(a.library) / "params.toml"
    if not pfile.is_file():
        ap.error(f"--library {a.library}: no params.toml")
    params = load_parameters(pfile)
    try:
        values = updating.run_corner_values(lib.labels, params, library_bench_text(a.library))
        cal = updating.calibrate(lib.X, lib.labels, values, params, updating.ORDER)
    except updating.UpdateError as err:
        ap.error(f"--library {a.library}: {err}")
    lines = [f"# Corner model update, leave one unit out: {a.library}", "",
             f"prior {updating.PRIOR} (widen {updating.PRIOR_WIDEN:g}), surrogate "
             f"{updating.ORDER}, c_eq shift {updating.C_FLOOR:g} x nominal", "",
             "| corner (fault) | runs | T | covers k_pz / c_eq | untempered | median rel. error "
             "k_pz / c_eq |", "|---|---|---|---|---|---|"]
    for k, v in cal.items():
        u = v["coverage_untempered"]
        e = v["median_rel_error"]
        lines.append(f"| {k} | {v['runs']} | {v['temper']:g} | {v['coverage_k_pz']:.2f} / "
                     f"{v['coverage_c_eq']:.2f} | {u[0]:.2f} / {u[1]:.2f} | {e[0]:.3f} / "
                     f"{e[1]:.3f} |")
    text = "\n".join(lines) + "\n"
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "updating_loo.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
