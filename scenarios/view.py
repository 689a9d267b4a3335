"""Interactive replay of a run in Exudyn's SolutionViewer (needs a display with OpenGL).

    python -m scenarios.view [RUN_FOLDER] [--magnification 1000] [--rate 200]

RUN_FOLDER (default results/nominal) holds timeseries.npz and summary.json (scenarios.nominal).
The Exudyn solution file RUN_FOLDER/solution.txt is written from timeseries.npz if missing (about --rate rows per second);
it loads with exudyn.utilities.LoadSolutionFile. The deviations from the static equilibrium are
magnified by --magnification in the replay (the file itself holds the true coordinates).
Without a display use `python -m scenarios.render RUN_FOLDER` (headless raytracer).
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np


def has_display():
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or sys.platform in ("win32", "darwin")


def load_solution(folder, rate=200.0, magnification=1.0, q_static=None):
    """The run's solution dictionary (LoadSolutionFile), coordinates magnified about q_static."""
    from exudyn.utilities import LoadSolutionFile
    from scenarios import render
    folder = Path(folder)
    f = folder / render.SOLUTION_FILE
    if not f.is_file():
        render.solution_from_timeseries(folder, rate)
    sol = LoadSolutionFile(str(f), verbose=False)
    if sol["columnsExported"][0] != 21:
        raise ValueError(f"{f}: expected 21 ODE2 coordinates, found {sol['columnsExported'][0]}")
    if magnification != 1.0:
        render.check_magnification(magnification)
        q = sol["data"][:, 1:22]
        sol["data"][:, 1:22] = q_static + magnification * (q - q_static)
    return sol


def build_parser():
    from scenarios import cli
    ap = cli.Parser("scenarios.view", __doc__)
    ap.add_argument("folder", nargs="?", default="results/nominal", metavar="RUN_FOLDER",
                    help="run folder with timeseries.npz and summary.json (written by "
                         "scenarios.nominal)")
    ap.add_argument("--magnification", type=cli.Number("-", 0, 1e6, lo_open=True), default=1000.0,
                    help="factor on every coordinate's deviation from equilibrium in the replay")
    ap.add_argument("--rate", type=cli.Number("1/s", 1, 100000), default=200.0,
                    help="rows per simulated second when solution.txt is written from timeseries.npz")
    return ap


def main(argv=None):
    ap = build_parser()
    a = ap.parse_args(argv)
    from scenarios import render
    try:
        render.check_magnification(a.magnification)
        render.load_timeseries(a.folder)
        if not has_display():
            ap.exit(4, "error: no display available (DISPLAY is not set): the interactive viewer needs "
                       "an OpenGL window. Run it on a desktop, under `xvfb-run -a python -m "
                       "scenarios.view ...` for a virtual display, or render headless with "
                       f"`python -m scenarios.render {a.folder}`\n")
        model, q_static = render.model_for_folder(a.folder)
        render.Scene(model, q_static, arrows=False)
        sol = load_solution(a.folder, a.rate, a.magnification, q_static)
    except (ValueError, FileNotFoundError) as err:
        ap.exit(2, f"error: {err}\n")
    import exudyn as exu
    from exudyn.interactive import SolutionViewer
    print(f"replaying {sol['nRows']} rows, magnification x{a.magnification:g}", file=sys.stderr)
    try:
        SolutionViewer(model.mbs, sol, title=f"BOGLAB run {a.folder} (magnification x{a.magnification:g})")
    except Exception as err:  # e.g. GLFW cannot open a window
        ap.exit(4, f"error: the Exudyn viewer could not open a window ({err}); use scenarios.render\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
