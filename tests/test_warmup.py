"""The numba compile ahead: the cold-cache notice and python -m model.warmup."""
import contact
from model import warmup


def test_cold_cache_notice_only_when_no_index_file(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    assert contact._announce_cold_compile(tmp_path) is True          # empty cache folder
    err = capsys.readouterr().err
    assert err.startswith("compiling the contact kernels (first run only") and err.count("\n") == 1
    (tmp_path / "wheelset.bogie_generalized_forces-611.py311.nbi").write_bytes(b"")
    assert contact._announce_cold_compile(tmp_path) is False
    assert contact._announce_cold_compile(tmp_path / "missing") is True
    capsys.readouterr()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert contact._announce_cold_compile(tmp_path / "missing") is False
    assert capsys.readouterr().err == ""


def test_warmup_covers_every_variant_and_compiles_its_items(capsys):
    """The items are the model, every variant a parameter file and a rig can select (each
    compiled for the model's own argument types), and the reference ODE; the model items and one
    variant of each other kind (another law, profiles, irregularities, bearings) compile."""
    from contact import wheelset as ws
    names = [name for name, _ in warmup.ITEMS]
    variants = ws.bogie_variants()
    assert len(set(variants)) == len(variants)
    assert [f"variant: {ws.describe_variant(*v)}" for v in variants] == names[2:-1]
    modes = {law.mode for law in ws.cl.LAWS.values() if law.parameter_file}
    assert {v[0][0] for v in variants} == modes
    assert ((ws.cl.EXACT_TABLE, ws.PROFILES), (ws.cl.COULOMB, ws.PROFILES), 0, False) \
        not in variants                                    # the exact table covers the cone only
    chosen = [names[0], names[1], "the independent reference ODE (validation.reference_ode)",
              "variant: front fastrip on profiles, rear coulomb on profiles, irregularities, "
              "roller bearings"]
    took = warmup.warm(quiet=True, items=[it for it in warmup.ITEMS if it[0] in chosen])
    assert sorted(took) == sorted(chosen)
    assert all(t >= 0 for t in took.values())
    assert capsys.readouterr().err == ""
    key = ((ws.cl.FASTRIP, ws.PROFILES), (ws.cl.COULOMB, ws.PROFILES), 1, True)
    assert len(ws.bogie_kernel(*key).signatures) == 1     # compiled, not only created


def test_variant_notice_once_and_only_for_an_uncached_variant(capsys, monkeypatch):
    """A variant whose compiled call is cached gives no notice; one that is not (a variant no
    command selects: never compiled) gives one line, once per process."""
    import numpy as np
    from contact import wheelset as ws
    from model.bogie import BogieModel
    monkeypatch.delenv("NUMBA_DISABLE_JIT", raising=False)
    m = BogieModel(graphics=False)
    m.contact_loads.generalized(np.zeros(21), np.zeros(21), 0.0)
    assert ws.variant_cached(m.contact_loads._call21[0]) is True
    monkeypatch.setattr(contact, "_notice_given", False)
    capsys.readouterr()
    rare = ((ws.cl.NONE, ws.PROFILES), (ws.cl.NONE, ws.CONE), 1, True)
    monkeypatch.delitem(ws._BOGIE_KERNELS, tuple(rare[0]) + tuple(rare[1]) + (1, True),
                        raising=False)
    kernel = ws.bogie_kernel(*rare)
    assert ws.variant_cached(kernel) is False
    err = capsys.readouterr().err
    assert err.startswith("compiling the contact kernels of this case (front none on profiles, "
                          "rear none on the cone, irregularities, roller bearings;")
    assert err.count("\n") == 1
    assert contact.announce_variant("front fastrip on the cone") is False    # once per process
    assert capsys.readouterr().err == ""


_PROBE = """
import sys
from numba.core import event
compiled = []
class Listener(event.Listener):
    def on_start(self, e):
        pass
    def on_end(self, e):
        compiled.append(e.data["dispatcher"].py_func.__qualname__)
event.register("numba:compile", Listener())
import numpy as np
from model.bogie import BogieModel
m = BogieModel(graphics=False)
m.contact_loads.generalized(np.zeros(21), np.zeros(21), 0.0)
print(" ".join(compiled))
"""


def test_a_case_compiles_only_its_own_kernels_and_loads_them_from_the_cache(tmp_path):
    """The nominal case (cone, FASTSIM in front, Coulomb behind, no irregularity) compiled with
    an empty numba cache: FASTSIM and the cone's contact point (contact_point_scalars) are compiled, the profile search,
    FaStrip, the exact-theory table and the roughness interpolation are not; a second process
    loads everything from the cache (no compile at all)."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
           "MPLBACKEND": "Agg"}
    env.pop("NUMBA_DISABLE_JIT", None)

    def compiled():
        r = subprocess.run([sys.executable, "-c", _PROBE], cwd=root, env=env,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
        return r.stdout.split()
    first = compiled()
    assert {"fastsim_kernel", "contact_point_scalars", "regularised_coulomb"} <= set(first)
    assert not {"search", "profile_candidates", "fastrip_kernel", "exact_table_kernel",
                "table_deviation", "harmonic_deviation"} & set(first)
    assert compiled() == []
