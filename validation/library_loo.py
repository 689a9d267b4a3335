"""Leave one bogie unit out of a library of the twin's signatures: how the health estimate
(model/monitoring/health.py) does on units it has not seen, measured on the library alone.

    python -m validation.library_loo --library LIB [--likelihood multivariate|independent]
                                     [--out results/library_loo]

Every run of the library (scenarios.identify --build-library) is scored against the library
without its bogie unit: its fault_odds (log of the most probable fault@location's mass over
none's) and the most probable fault@location. Per operating point, the calibrated call
(health.calibrate's rule: the rank bound of the left-out healthy runs' odds at
health.FALSE_ALARM) decides none or that fault; the table gives, per fault and severity, the
share of runs called right in type and location, and the healthy runs called none. This is the
library's own cross-validation (the way the likelihood and the false-alarm rule were chosen);
the blind test (`scenarios.identify --score`) scores units of another dataset. Leaving a unit
out of a fault@location that the library holds on two units leaves its means from one: the
rates here are lower bounds of what the whole library does. Writes OUT/library_loo.csv (one row
per run) and OUT/library_loo.md.
"""
from __future__ import annotations

import sys
from pathlib import Path


def leave_one_unit_out(lib, severity_limits=None):
    """Rows (fault, location, severity, speed_kmh, load_t, unit, truth, best, odds) of every
    library run scored against the library without its unit."""
    from model.monitoring import health
    L = lib.labels
    units = L["unit"].astype(str)
    rows = []
    for i in range(lib.X.shape[0]):
        post = health.posterior_left_out(lib, i, "unit", severity_limits)
        pr = dict(post["probabilities"])
        pr.pop(health.HEALTHY)
        best = max(pr, key=pr.get)
        f = str(L["fault"][i])
        rows.append({"fault": f, "location": str(L["location"][i]),
                     "severity": float(L["severity"][i]), "speed_kmh": float(L["speed_kmh"][i]),
                     "load_t": float(L["load_t"][i]), "unit": units[i],
                     "truth": "none" if f == health.HEALTHY else f"{f}@{L['location'][i]}",
                     "best": best, "odds": health.fault_odds(post)})
    return rows


def table(rows, false_alarm):
    """Markdown lines: per operating point the calibrated threshold and the share right."""
    import pandas as pd
    from model.monitoring.health import rank_bound
    R = pd.DataFrame(rows)
    lines = []
    for (v, m), P in R.groupby(["speed_kmh", "load_t"]):
        h = P[P.fault == "none"].odds.to_numpy()
        thr, _ = rank_bound(h, false_alarm)
        F = P[P.fault != "none"]
        right = (F.odds > thr) & (F.best == F.truth)
        lines += [f"## {v:g} km/h, {m:g} t", "",
                  f"Healthy runs called none: {int((h <= thr).sum())}/{h.size} (the threshold is "
                  f"their own rank bound, log odds {thr:.2f}).", "",
                  "| fault | severity | right in type and location | runs |", "|---|---|---|---|"]
        for (f, s), G in F.assign(right=right).groupby(["fault", "severity"]):
            lines.append(f"| {f} | {s:g} | {G.right.mean():.2f} | {len(G)} |")
        lines.append("")
    return lines


def add_library_option(ap):
    """The --library option of the leave-one-unit-out commands."""
    ap.add_argument("--library", required=True, metavar="DIR",
                    help="a library folder of scenarios.identify --build-library")


def read_library(ap, folder):
    """The Library in folder (scenarios.identify.load_library); a bad folder ends the command
    through ap.error."""
    from scenarios.common import cli
    from scenarios.identify import load_library
    try:
        return load_library(folder)[0]
    except cli.UsageError as err:
        ap.error(str(err))


def build_parser():
    from scenarios.common import cli
    ap = cli.Parser("validation.library_loo", __doc__)
    add_library_option(ap)
    ap.add_argument("--likelihood", choices=("multivariate", "independent"),
                    default="multivariate", help="the health estimate's likelihood")
    ap.add_out(default="results/library_loo", help="output folder (library_loo.csv, .md)")
    return ap


def main(argv=None):
    ap = build_parser()
    a = ap.parse_args(argv)
    from model.monitoring import health
    lib = read_library(ap, a.library)
    if "unit" not in lib.labels or len(set(lib.labels["unit"].astype(str))) < 3:
        ap.error(f"--library {a.library}: needs bogie units (at least 3) to leave one out")
    health.LIKELIHOOD = a.likelihood
    rows = leave_one_unit_out(lib, health.severity_limits())
    import pandas as pd
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(out / "library_loo.csv", index=False)
    text = "\n".join([f"# Leave one unit out: {a.library}, likelihood {a.likelihood}", ""]
                     + table(rows, health.FALSE_ALARM)) + "\n"
    (out / "library_loo.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
