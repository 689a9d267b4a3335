"""Two options of the contact model used by the paper-reproducing parameter set.

* Flexible roller/rail supports: a Hertz contact in series with a linear support spring, checked
  against the closed form of two springs in series (the approach splits into the Hertz part
  (N/K_H)^(2/3) and the support part N/k_s) and between the Exudyn model and the independent
  reference ODE (which solves the series law its own way).
* The creep reduction factor k (f = k G a b C): in FASTSIM's adhesion regime every creep force
  is proportional to 1/L = G C / (8 a / 3), so k scales the creep forces exactly."""
import math
from pathlib import Path

import numpy as np
import pytest

from contact.wheelset import support_series_force
from validation.reference_ode import _series_hertz


def _params_with(folder, name, value, unit):
    """The estimates file with one [contact] parameter added (the reference ODE reads files)."""
    src = (Path(__file__).resolve().parents[1] / "model" / "y21_boglab.toml").read_text()
    f = Path(folder) / "params.toml"
    f.write_text(src.replace("[contact]\n", f"[contact]\n{name} = {{ value = {value!r}, unit = "
                             f"\"{unit}\", source = \"estimate\", note = \"test\" }}\n"))
    return str(f)


@pytest.mark.parametrize("kh", [1e10, 2.4e11])
@pytest.mark.parametrize("ks", [1e6, 1e8, 1e10])
@pytest.mark.parametrize("N", [10.0, 3.3e4, 1.2e5])
def test_series_law_closed_form(kh, ks, N):
    d = (N / kh) ** (2.0 / 3.0) + N / ks          # total approach that carries N
    assert support_series_force(d, kh, ks) == pytest.approx(N, rel=1e-12)
    assert _series_hertz(d, kh, ks) == pytest.approx(N, rel=1e-12)


def test_rigid_support_is_plain_hertz():
    kh, d = 2.4e11, 5e-5
    assert support_series_force(d, kh, 0.0) == kh * d * math.sqrt(d)
    # a stiff support tends to the rigid contact, a soft one to the linear spring ks d
    assert support_series_force(d, kh, 1e15) == pytest.approx(kh * d ** 1.5, rel=1e-5)
    assert support_series_force(d, kh, 1.0) == pytest.approx(1.0 * d, rel=1e-6)


def test_exudyn_and_reference_statics_with_flexible_supports(tmp_path):
    from model.bogie import BogieModel
    from model.parameters import load_parameters
    from validation.reference_ode import ReferenceModel
    p = load_parameters().replace(support_stiffness=1e8)
    m = BogieModel(p, speed_kmh=50.0, load_t=10.0, graphics=False)
    q = m.static_equilibrium()
    rigid = BogieModel(load_parameters(), speed_kmh=50.0, load_t=10.0, graphics=False)
    q_rigid = rigid.static_equilibrium()
    # the front wheelset sinks further by the support deflection N / k_s along each roller's
    # normal, N = Q / (2 cos delta): dz = N / (k_s cos delta)
    i = m.index("z1")
    delta = math.radians(m.contact_angle_deg)
    wheel_load = m.loads.wheel_front
    extra = wheel_load / (2 * math.cos(delta)) / 1e8 / math.cos(delta)
    assert q_rigid[i] - q[i] == pytest.approx(extra, rel=2e-2)
    qr = ReferenceModel(_params_with(tmp_path, "support_stiffness", 1e8, "N/m"), 50.0,
                        10.0).static_equilibrium()
    assert np.max(np.abs(q - qr)) < 1e-9


def test_creep_reduction_scales_flexibilities_and_linear_creep_forces(tmp_path):
    from model.bogie import BogieModel
    from model.parameters import load_parameters
    from contact.fastsim import fastsim_kernel
    from validation.reference_ode import ReferenceModel, C_L1, C_L2, C_L3
    k = 0.6
    full = BogieModel(load_parameters(), speed_kmh=50.0, load_t=10.0, graphics=False).contacts[0]
    red = BogieModel(load_parameters().replace(creep_reduction=k), speed_kmh=50.0, load_t=10.0,
                     graphics=False).contacts[0]
    for name in ("l1a", "l2a", "l3a"):
        np.testing.assert_allclose(getattr(red, name), getattr(full, name) / k, rtol=1e-14)
    # FASTSIM in its adhesion regime (tiny creepage, no spin): forces proportional to 1/L
    a, b, N, mu = 2.57e-3, 4.56e-3, 3.27e4, 0.3
    L = [full.l1a[0] * a, full.l2a[0] * a, full.l3a[0] * a]
    f1 = np.array(fastsim_kernel(a, b, 1e-6, 2e-6, 0.0, N, mu, *L, 40, 12))
    fk = np.array(fastsim_kernel(a, b, 1e-6, 2e-6, 0.0, N, mu, *(x / k for x in L), 40, 12))
    np.testing.assert_allclose(fk[:2], k * f1[:2], rtol=1e-9)
    # the reference model applies the same factor on its own
    r_red = ReferenceModel(_params_with(tmp_path, "creep_reduction", k, "-"), 50.0, 10.0)
    r_full = ReferenceModel(None, 50.0, 10.0)
    for col in (C_L1, C_L2, C_L3):
        np.testing.assert_allclose(r_red.ct[:, col], r_full.ct[:, col] / k, rtol=1e-14)


def test_creep_reduction_out_of_range_is_refused():
    from model.parameters import load_parameters
    with pytest.raises(ValueError, match="creep_reduction"):
        load_parameters().replace(creep_reduction=1.5)
