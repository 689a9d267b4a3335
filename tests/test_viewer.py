"""The interactive viewer (scenarios.view: Exudyn's SolutionViewer, OpenGL) under a virtual display.

Opens the viewer under `xvfb-run` (Mesa's software OpenGL), lets it play frames of a run, saves a
frame with the renderer's own image export and checks that the picture shows the bogie: not
blank, and the wheel's colour (steelblue) where the close-up camera points. The viewer must close
by itself. Needs the Debian packages xvfb and libgl1-mesa-dri (.ci/run installs them).
"""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from model.bogie import BogieModel, NDOF, STATE_NAMES

ROOT = Path(__file__).resolve().parents[1]
XVFB = shutil.which("xvfb-run")
needs_xvfb = pytest.mark.skipif(
    XVFB is None, reason="xvfb-run not found: the viewer test needs a virtual X display; install the "
                         "Debian packages xvfb and libgl1-mesa-dri (apt-get install -y xvfb libgl1-mesa-dri, "
                         "as .ci/run does)")


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A short run folder: static equilibrium plus a 10 Hz wobble of every coordinate."""
    d = tmp_path_factory.mktemp("viewrun")
    m = BogieModel()
    qs = m.static_equilibrium()
    t = np.linspace(0, 0.2, 201)
    q = qs + 1e-5 * np.sin(2 * np.pi * 10 * t)[:, None] * np.ones(NDOF)
    np.savez(d / "timeseries.npz", t=t, q=q, qt=np.gradient(q, t, axis=0))
    (d / "summary.json").write_text(json.dumps({
        "speed_kmh": 50, "load_t": 10, "rig": "two-roller",
        "static_state": dict(zip(STATE_NAMES, map(float, qs)))}))
    return d


def view(args, timeout=240, display=True):
    cmd = [sys.executable, "-m", "scenarios.view", *map(str, args)]
    if display:
        cmd = [XVFB, "-a", "-s", "-screen 0 1280x1024x24", *cmd]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@needs_xvfb
def test_viewer_draws_the_bogie_and_closes(run_folder, tmp_path):
    png = tmp_path / "frame.png"
    r = view([run_folder, "--camera", "cradle", "--size", "640x480", "--frames", "12",
              "--save-frame", png, "--close"])     # a hang fails with TimeoutExpired
    assert r.returncode == 0, r.stderr
    assert png.is_file(), r.stderr
    from PIL import Image
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    h, w = img.shape[:2]
    assert abs(w - 640) <= 4 and abs(h - 480) <= 4            # the window's picture, not a crop
    assert img.std() > 20.0                                     # not blank (the old viewer: all white)
    blue = (img[..., 2] - img[..., 0] > 40) & (img[..., 2] > 80)   # steelblue wheels, shaded
    assert blue.mean() > 0.10                                   # the close-up is mostly wheel
    c = img[h // 2 - 10:h // 2 + 10, w // 2 - 10:w // 2 + 10].reshape(-1, 3).mean(axis=0)
    assert c[2] - c[0] > 40, f"no wheel colour where the camera points: mean RGB {c}"
    assert "frame 12" in r.stderr


@pytest.mark.parametrize("args, match", [
    (["--frames", "0", "--close"], "--frames"),
    (["--close"], "--close needs --frames"),
    (["--frames", "3", "--save-frame", "x.jpg"], "--save-frame"),
    (["--magnification", "nan"], "magnification"),
    (["--camera", "nowhere"], "unknown camera"),
    (["--size", "huge"], "WIDTHxHEIGHT")])
def test_bad_options_exit_2_before_anything(run_folder, tmp_path, args, match):
    before = sorted(p.name for p in run_folder.iterdir())
    r = view([run_folder, *args], timeout=60, display=False)
    assert r.returncode == 2 and match in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()[-1]) > 10 and sorted(p.name for p in run_folder.iterdir()) == before
