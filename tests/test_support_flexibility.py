"""Flexible roller/rail supports: a Hertz contact in series with a linear support spring.

Checked against the closed form of two springs in series (the approach splits into the Hertz
part (N/K_H)^(2/3) and the support part N/k_s) and between the Exudyn model and the independent
reference ODE (which solves the series law its own way)."""
import math

import numpy as np
import pytest

from contact.wheelset import support_series_force
from validation.reference_ode import _series_hertz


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


def test_exudyn_and_reference_statics_with_flexible_supports():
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
    import tempfile, pathlib
    src = pathlib.Path("model/y21_boglab.toml").read_text()
    with tempfile.TemporaryDirectory() as tmp:
        f = pathlib.Path(tmp) / "p.toml"
        f.write_text(src.replace("[contact]\n", "[contact]\nsupport_stiffness = { value = 1.0e8, "
                                 "unit = \"N/m\", source = \"estimate\", note = \"test\" }\n"))
        r = ReferenceModel(str(f), 50.0, 10.0)
        qr = r.static_equilibrium()
    assert np.max(np.abs(q - qr)) < 1e-9
