"""scenarios.nominal's pictures drawn by a second process (scenarios.common.picture_helper,
--parallel-figures on) are the pictures drawn in the command's own process (--parallel-figures
off): the same files, the same pixels; a helper that fails or cannot start leaves the drawing to
the command (no figure lost, said once); Ctrl-C or SIGKILL of the command leaves no helper
process behind."""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from commands import ENV, run_commands
from scenarios.common import picture_helper


def _pixels(path):
    from PIL import Image
    with Image.open(path) as im:
        return np.asarray(im.convert("RGBA"))


def _same_outputs(a, b):
    names_a = sorted(p.name for p in a.iterdir())
    assert names_a == sorted(p.name for p in b.iterdir())
    pngs = [n for n in names_a if n.endswith(".png")]
    assert len(pngs) == 9, names_a                 # fig10..fig15 and three static views
    for n in pngs:
        pa, pb = _pixels(a / n), _pixels(b / n)
        assert pa.shape == pb.shape and np.array_equal(pa, pb), n
    assert (a / "scene.stl").read_bytes() == (b / "scene.stl").read_bytes()


def test_the_helper_draws_the_pictures_this_process_draws(tmp_path):
    """The command both ways; a run this short ends before the helper has its model built, so
    the helper draws the static snapshot and this process the figures."""
    res = run_commands([
        ("helper", "scenarios.nominal", ["--duration", "0.5", "--out", "par",
                                         "--parallel-figures", "on"], tmp_path),
        ("here", "scenarios.nominal", ["--duration", "0.5", "--out", "ser",
                                       "--parallel-figures", "off"], tmp_path)])
    for key, (code, _, err, _) in res.items():
        assert code == 0 and "Traceback" not in err, (key, err[-2000:])
        assert "picture helper" not in err, (key, err[-2000:])   # the helper was used
    assert "start_helper" in res["helper"][2] and "start_helper" not in res["here"][2]
    _same_outputs(tmp_path / "par", tmp_path / "ser")


def test_the_helper_draws_its_figures_as_this_process_does(tmp_path, monkeypatch, capsys):
    """The helper's share of the figures (HELPER_FIGURES), as in a long run: this process waits
    for the helper's snapshot before the figures are shared out."""
    from scenarios import nominal

    def done_after_waiting(self, ticket):
        self._read(ticket, picture_helper.WAIT_S)
        return True
    monkeypatch.setattr(picture_helper.PictureHelper, "done", done_after_waiting)
    s = nominal.run(duration=0.5, out=str(tmp_path / "par"), quiet=True, parallel_figures=True)
    assert "figures_from_helper" in s["timing_s"]
    s = nominal.run(duration=0.5, out=str(tmp_path / "ser"), quiet=True, parallel_figures=False)
    assert "figures_from_helper" not in s["timing_s"]
    assert capsys.readouterr().err == ""
    _same_outputs(tmp_path / "par", tmp_path / "ser")


def test_a_helper_that_cannot_start_leaves_the_drawing_to_the_command(tmp_path, monkeypatch,
                                                                      capsys):
    from scenarios import nominal
    monkeypatch.setattr(picture_helper, "START_METHOD", "no-such-start-method")
    nominal.run(duration=0.5, out=str(tmp_path / "fallback"), quiet=True, parallel_figures=True)
    err = capsys.readouterr().err
    assert err.count("note: the picture helper process is not used") == 1, err
    nominal.run(duration=0.5, out=str(tmp_path / "ser"), quiet=True, parallel_figures=False)
    assert capsys.readouterr().err == ""
    _same_outputs(tmp_path / "fallback", tmp_path / "ser")


def test_a_failing_or_dead_helper_answers_none_and_says_so_once(capsys):
    t = np.linspace(0.0, 0.1, 11)
    data = {"t": t, "q": np.zeros((11, 21)), "qtt": np.zeros((11, 21))}
    with picture_helper.PictureHelper() as h:
        bad = h.submit_figures(["no_such_figure"], data, {})     # raises in the helper
        assert h.result(bad) is None and h.failed is None       # the helper itself still works
        h.proc.kill()
        h.proc.join(10)
        assert h.result(h.submit_figures(["fig11_lateral_displacements"], data, {})) is None
        assert h.failed
        assert h.submit("warm") is None                          # no more jobs for it
    err = capsys.readouterr().err
    assert err.count("note: the picture helper process is not used") == 1, err


def _helper_of(proc, psutil, timeout=120):
    parent = psutil.Process(proc.pid)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        kids = [c for c in parent.children(recursive=True) if "spawn_main" in " ".join(c.cmdline())]
        if kids:
            return kids
        time.sleep(0.05)
    raise AssertionError("no helper process seen")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_no_helper_outlives_the_command(tmp_path, sig):
    """During the integration (the helper is drawing the static snapshot): Ctrl-C ends the
    command as without a helper (one line, exit 130, nothing left); SIGKILL (no handler runs)
    takes the helper with it (its parent-death signal)."""
    psutil = pytest.importorskip("psutil")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "scenarios.nominal", "--duration", "5",
                             "--out", str(out), "--parallel-figures", "on"], cwd=tmp_path, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        kids = _helper_of(proc, psutil)
        while True:                                   # the integration is under way
            line = proc.stderr.readline()
            assert line, "no progress line"
            if "t = " in line and "wall" in line:
                break
        proc.send_signal(sig)
        err = proc.communicate(timeout=120)[1]
    finally:
        if proc.poll() is None:
            proc.kill()
    gone, alive = psutil.wait_procs(kids, timeout=10)
    alive = [p for p in alive if p.status() != psutil.STATUS_ZOMBIE]
    for p in alive:
        p.kill()
    assert not alive
    if sig == signal.SIGINT:
        lines = [ln for ln in err.splitlines() if ln.strip() and "t = " not in ln]
        assert proc.returncode == 130 and "Traceback" not in err, err
        assert len(lines) == 1 and lines[0].startswith("error: interrupted (SIGINT)"), err
        assert not out.exists() or not any(out.iterdir())


def test_auto_starts_a_helper_only_on_a_free_core(monkeypatch):
    """--parallel-figures auto: a helper only if, of at least two usable cores, half a core is
    free by the 1-minute load average."""
    monkeypatch.setattr(picture_helper.os, "sched_getaffinity", lambda pid: {0, 1})
    for load, free in ((0.3, True), (1.4, True), (1.6, False), (2.5, False)):
        monkeypatch.setattr(picture_helper.os, "getloadavg", lambda: (load, 0.0, 0.0))
        assert picture_helper.core_free() is free, load
    monkeypatch.setattr(picture_helper.os, "sched_getaffinity", lambda pid: {0})
    monkeypatch.setattr(picture_helper.os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert picture_helper.core_free() is False


_COUNT_COMPILES = """
import json, sys
from numba.core import event
from scenarios import nominal
from scenarios.common import picture_helper as ph
n = {"command": 0}

class Count(event.Listener):
    def on_start(self, ev):
        n["command"] += 1

    def on_end(self, ev):
        pass

event.register("numba:compile", Count())
close = ph.PictureHelper.close

def counting_close(self):
    if self.proc is not None:
        n["helper"] = self.compiles()
    close(self)

ph.PictureHelper.close = counting_close
nominal.run(duration=0.2, out=sys.argv[1], quiet=True, parallel_figures=True)
print(json.dumps(n))
"""


def test_with_a_cold_cache_only_the_command_compiles_the_kernels(tmp_path):
    """A first run (an empty numba cache): the command compiles the contact kernels, the helper
    loads them from the cache the command wrote (its model is built after the command's static
    equilibrium) and compiles nothing; its static snapshot is used."""
    import json
    env = {**ENV, "NUMBA_CACHE_DIR": str(tmp_path / "numba_cache")}
    proc = subprocess.run([sys.executable, "-c", _COUNT_COMPILES, str(tmp_path / "out")],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert "picture helper" not in proc.stderr, proc.stderr[-2000:]     # the helper was used
    n = json.loads(proc.stdout.strip().splitlines()[-1])
    assert n["command"] > 0, n              # the cache was cold: the command compiled
    assert n["helper"] == 0, n


def test_the_helper_starts_without_the_contact_package():
    """The helper's start (its module and the parent-death watchdog) imports no contact
    package: on a fresh clone the package's one-line "compiling the contact kernels" notice is
    the command's alone (the helper imports the package for its model, once the kernels are
    cached)."""
    code = ("import multiprocessing as mp, os, sys\n"
            "from scenarios.common import picture_helper\n"
            "jobs_r, jobs_w = mp.Pipe(duplex=False)\n"
            "answers_r, answers_w = mp.Pipe(duplex=False)\n"
            "jobs_w.close()\n"                      # no jobs: the helper starts and ends
            "picture_helper._serve(jobs_r, answers_w, os.getppid())\n"
            "print('contact' in sys.modules, 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "False"], out.stdout
