"""The drawing helpers of the figures: decimation keeps what the eye sees, labels are exact."""
import numpy as np

from model import postprocess as pp


def test_envelope_keeps_every_extreme_and_the_order():
    rng = np.random.default_rng(1)
    t = np.linspace(0.0, 10.0, 50_001)
    y = np.sin(2 * np.pi * 3 * t) + 0.1 * rng.standard_normal(t.size)
    y[12_345] = 7.0                         # a single spike must survive
    x, v = pp._envelope(t, y, n_max=4000)
    assert len(x) <= 4000 + 50_001 % 2000 and np.all(np.diff(x) >= 0)
    assert v.max() == 7.0 and v.min() == y.min()
    # every bin's min and max are kept: the envelope drawn at 2000 columns is the same
    k = 50_001 // 2000
    for i0 in range(0, 2000 * k, 997 * k):
        seg = y[i0:i0 + k]
        sel = (x >= t[i0]) & (x <= t[i0 + k - 1])
        assert v[sel].max() == seg.max() and v[sel].min() == seg.min()


def test_envelope_leaves_short_curves_alone():
    t = np.arange(100.0)
    x, v = pp._envelope(t, t ** 2)
    assert x is t and np.array_equal(v, t ** 2)


def test_power_of_ten_labels():
    assert pp._power_of_ten(1e-5) == "10\u207b\u2075"
    assert pp._power_of_ten(1e12) == "10\u00b9\u00b2"
    assert pp._power_of_ten(1.0) == "10\u2070"
    assert pp._power_of_ten(3e-5) == "" and pp._power_of_ten(0.0) == ""
