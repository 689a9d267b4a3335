"""Headless rendering, magnification, STL export, solution file and option checks."""
import json

import numpy as np
import pytest

from model.bogie import BogieModel, NDOF
from scenarios import render

SIZE = (240, 180)


@pytest.fixture(scope="module")
def scene():
    m = BogieModel()
    qs = m.static_equilibrium()
    return render.Scene(m, qs)


def test_one_frame_headless_png(scene, tmp_path):
    qs = scene.q_static
    f = tmp_path / "frame.png"
    img = scene.render(qs, np.zeros(NDOF), 0.0, "side", SIZE, 1.0, f)
    assert img.shape == (SIZE[1], SIZE[0], 3)
    assert f.is_file() and f.stat().st_size > 1000
    from PIL import Image
    back = np.asarray(Image.open(f))
    assert back.shape[:2] == (SIZE[1], SIZE[0])
    assert back.std() > 20.0                      # not blank
    # the wheel (steelblue) is visible around the front wheelset's centre in the side view
    blue = (back[..., 2].astype(int) - back[..., 0].astype(int)) > 40
    assert blue.sum() > 0.02 * blue.size


def test_magnification_changes_image(scene):
    qs = scene.q_static
    q = qs.copy()
    q[scene.model.index("z1")] += 2e-5            # 20 um
    q[scene.model.index("phiF")] += 2e-5
    a = scene.render(q, np.zeros(NDOF), 0.0, "side", SIZE, 1.0).astype(int)
    b = scene.render(q, np.zeros(NDOF), 0.0, "side", SIZE, 3000.0).astype(int)
    a[:32], b[:32] = 0, 0                         # the label differs by construction
    assert np.abs(a - b).sum(axis=2).astype(bool).mean() > 0.005


def test_cameras_differ(scene):
    qs = scene.q_static
    imgs = [scene.render(qs, np.zeros(NDOF), 0.0, c, SIZE, 1.0).astype(int)[32:] for c in ("side", "front")]
    assert np.abs(imgs[0] - imgs[1]).mean() > 5


def test_stl_export(scene, tmp_path):
    scene.set_state(scene.q_static, np.zeros(NDOF), 0.0)
    f = tmp_path / "scene.stl"
    n = render.export_stl(scene, f)
    text = f.read_text()
    assert n > 1000 and text.startswith("solid") and text.count("facet normal") == n
    assert text.count("vertex") == 3 * n


def test_solution_file_roundtrip(tmp_path):
    from exudyn.utilities import LoadSolutionFile
    t = np.linspace(0, 0.1, 11)
    q = np.random.default_rng(0).normal(size=(11, NDOF)) * 1e-4
    f = render.write_solution_file(tmp_path / "solution.txt", t, q, 0 * q)
    sol = LoadSolutionFile(str(f), verbose=False)
    assert sol["columnsExported"][0] == 21 and sol["nRows"] == 11
    assert np.allclose(sol["data"][:, 1:22], q, rtol=1e-10, atol=1e-16)


@pytest.mark.parametrize("bad, match", [
    (dict(magnification=0), "magnification"), (dict(magnification=float("nan")), "magnification"),
    (dict(cameras="side,bogus"), "unknown camera"), (dict(interval=0), "interval"),
    (dict(start=5.0, end=1.0), "time window")])
def test_bad_options(tmp_path, bad, match):
    np.savez(tmp_path / "timeseries.npz", t=np.linspace(0, 1, 11), q=np.zeros((11, NDOF)),
             qt=np.zeros((11, NDOF)))
    (tmp_path / "summary.json").write_text(json.dumps({"speed_kmh": 50, "load_t": 10}))
    kw = dict(out=tmp_path / "r", quiet=True, gif=False, static=False)
    kw.update(bad)
    with pytest.raises(ValueError, match=match):
        render.render_folder(tmp_path, **kw)


def test_bad_size_and_missing_folder(tmp_path, capsys):
    with pytest.raises(ValueError, match="WIDTHxHEIGHT"):
        render.parse_size("big")
    with pytest.raises(ValueError, match="between"):
        render.parse_size("10x100000")
    with pytest.raises(SystemExit) as e:
        render.main([str(tmp_path / "nothing"), "--quiet"])
    assert e.value.code == 2 and "timeseries.npz" in capsys.readouterr().err


def test_render_folder_frames_and_gif(tmp_path):
    """A short synthetic run folder: frames of the requested size, a GIF, the solution file."""
    qs = BogieModel().static_equilibrium()
    t = np.linspace(0, 0.1, 101)
    q = qs + 1e-5 * np.sin(2 * np.pi * 10 * t)[:, None] * np.ones(NDOF)
    np.savez(tmp_path / "timeseries.npz", t=t, q=q, qt=np.gradient(q, t, axis=0))
    (tmp_path / "summary.json").write_text(json.dumps({"speed_kmh": 50, "load_t": 10,
                                                       "rig": "two-roller"}))
    w = render.render_folder(tmp_path, magnification=500, cameras="iso", interval=0.05,
                             size=SIZE, quiet=True, static=False)
    assert len(w["frames"]) == 3 and len(w["gif"]) == 1
    from PIL import Image
    for f in w["frames"]:
        im = np.asarray(Image.open(f))
        assert im.shape[:2] == (SIZE[1], SIZE[0]) and im.std() > 20
    assert Image.open(w["gif"][0]).n_frames == 3
    from exudyn.utilities import LoadSolutionFile
    assert LoadSolutionFile(w["solution"], verbose=False)["columnsExported"][0] == 21
