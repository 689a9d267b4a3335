"""The corner model update (model/monitoring/updating.py) against known answers, without running
the model:

* the linear-Gaussian posterior against the independent information form, and the grid
  posterior (quadratic surrogate with zero curvature) against the same closed form;
* a synthetic library whose features are an exactly known linear function of theta plus
  Gaussian noise of known covariance: the fitted surrogate recovers the model, and the 90 %
  intervals hold the truth (drawn from the prior) in about 90 % of 400 recordings (binomial
  bound);
* the true corner values of library runs against the unit draw and the fault formulas written
  out by hand;
* a library that cannot support an update: a clear UpdateError, and in identify a warning with
  the severity map's values instead of a crash."""
import math

import numpy as np
import pytest

from model.monitoring import updating

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
PARAMS = ROOT / "scenarios" / "designs" / "y21_boglab_rollers.toml"


def _params():
    from model.parameters import load_parameters
    return load_parameters(PARAMS)


def _spd(rng, d, scale=1.0):
    A = rng.normal(size=(d, d))
    return scale * (A @ A.T / d + 0.5 * np.eye(d))


def test_linear_gaussian_against_the_information_form():
    rng = np.random.default_rng(1)
    d = 7
    B = rng.normal(size=(d, 2))
    a = rng.normal(size=d)
    S = _spd(rng, d)
    m0 = np.array([0.1, -0.3])
    P0 = np.array([[0.5, 0.1], [0.1, 0.8]])
    x = rng.normal(size=d)
    for T in (1.0, 3.0):
        m, P = updating.linear_gaussian(a, B, S, x, m0, P0, T)
        Si = np.linalg.inv(T * S)
        P_ref = np.linalg.inv(np.linalg.inv(P0) + B.T @ Si @ B)
        m_ref = P_ref @ (np.linalg.inv(P0) @ m0 + B.T @ Si @ (x - a))
        assert np.allclose(m, m_ref, rtol=0, atol=1e-12)
        assert np.allclose(P, P_ref, rtol=0, atol=1e-12)


def _surrogate(coef, cov, m0, P0, order):
    return updating.Surrogate(coef, np.ones(coef.shape[1], bool), cov, m0, P0, order, 10, 10,
                              np.zeros(2), "1L", (50.0, 10.0))


def test_grid_posterior_equals_the_closed_form_for_a_linear_model():
    """The quadratic surrogate's grid posterior with zero curvature terms is the linear-Gaussian
    one: mean and covariance to 1e-3 of the posterior's standard deviations."""
    rng = np.random.default_rng(2)
    d = 5
    a, B = rng.normal(size=d), rng.normal(size=(d, 2))
    S = _spd(rng, d, 2.0)
    m0, P0 = np.array([0.0, -0.2]), np.diag([0.6 ** 2, 0.5 ** 2])
    x = a + B @ np.array([0.4, -0.5]) + rng.multivariate_normal(np.zeros(d), S)
    coef = np.vstack([a, B.T, np.zeros((3, d))])
    post = updating.posterior(_surrogate(coef, S, m0, P0, "quadratic"), x)
    m, P = updating.linear_gaussian(a, B, S, x, m0, P0)
    sd = np.sqrt(np.diag(P))
    assert np.all(np.abs(post["mean"] - m) < 1e-3 * sd)
    assert np.allclose(post["cov"], P, rtol=0, atol=1e-3 * sd.max() ** 2)
    lin = updating.posterior(_surrogate(coef[:3], S, m0, P0, "linear"), x)
    assert np.allclose(lin["mean"], m) and np.allclose(lin["cov"], P)


def _synthetic_library(rng, a, B, S, n_healthy=400, n_fault=200):
    """Labels and features of runs x = a + B theta + e, e ~ N(0, S): healthy runs with the
    fleet's small theta spread (one unit each), suspension-fault runs at 1L spread wider."""
    d = a.size
    th_h = rng.normal(0, [0.04, 0.2], (n_healthy, 2))
    th_f = rng.normal(0, [0.5, 0.3], (n_fault, 2))
    theta = np.vstack([th_h, th_f])
    X = a + theta @ B.T + rng.multivariate_normal(np.zeros(d), S, theta.shape[0])
    n = theta.shape[0]
    faults = np.array(["none"] * n_healthy + ["weak_spring"] * n_fault, dtype=object)
    labels = {"fault": faults,
              "location": np.array(["-"] * n_healthy + ["1L"] * n_fault, dtype=object),
              "severity": np.r_[np.zeros(n_healthy), np.full(n_fault, 0.5)],
              "speed_kmh": np.full(n, 50.0), "load_t": np.full(n, 10.0),
              "unit": np.array([f"u{i}" for i in range(n)], dtype=object)}
    return X, labels, theta


def test_synthetic_linear_library_recovers_the_model_and_its_intervals_cover():
    from scipy.stats import binomtest
    rng = np.random.default_rng(3)
    d = 6
    a = rng.normal(0, 5, d)
    B = rng.normal(0, 3, (d, 2))
    sd = rng.uniform(0.6, 1.5, d)
    C = np.full((d, d), 0.3) + 0.7 * np.eye(d)          # correlated noise, as the four channels
    S = C * np.outer(sd, sd)
    X, labels, theta = _synthetic_library(rng, a, B, S)
    sur = updating.fit_surrogate(X, labels, theta, "1L", (50.0, 10.0), "linear")
    a_hat, B_hat = sur.jacobian()
    assert np.allclose(a_hat, a, atol=0.2)              # 600 runs: se about 0.05
    assert np.allclose(B_hat, B, atol=0.3)
    n_fit = sur.healthy_runs + sur.faulty_runs
    assert np.allclose(sur.cov / (1 + 1 / n_fit), S, atol=0.25 * sd.max() ** 2)
    p = _params()
    n, hit = 400, [0, 0]
    for i in range(n):
        t = rng.multivariate_normal(sur.prior_mean, sur.prior_cov)
        x = a + B @ t + rng.multivariate_normal(np.zeros(d), S)
        post = updating.posterior(sur, x)
        q = [updating._marginal_quantiles(post, j) for j in (0, 1)]
        for j in (0, 1):
            hit[j] += q[j][0] <= t[j] <= q[j][2]
        if i < 20:       # the reported intervals: the theta quantiles mapped to N/m, N s/m
            est = updating.estimate(sur, x, p)
            ks, cs = updating.from_theta(np.array([[q[0][0], q[1][0]], [q[0][2], q[1][2]]]), p)
            assert est["k_pz"]["interval_90"] == pytest.approx(list(ks), rel=1e-12)
            assert est["c_eq"]["interval_90"] == pytest.approx(list(cs), rel=1e-12)
    for j, h in enumerate(hit):     # 90 % intervals: the count within the binomial 99.9 % range
        assert binomtest(h, n, 0.9).pvalue > 1e-3, (j, h)


def test_true_corner_values_are_the_unit_draw_with_the_fault_applied():
    """run_corner_values against the draw and the fault formulas written out: weak_spring k_pz
    (1 - s) k0, lenoir_seized k0 + s k_px and (1 - s) c0 + s 2 zeta sqrt(k m / 4) with the unit's
    frame mass, the other corners the unit's own draws (k_pz factor, Lenoir friction on c_eq)."""
    from model.monitoring.faults import SEIZED_DAMPING_RATIO
    from model.monitoring.variability import draw_unit, parse_entries
    import tomllib
    p = _params()
    bench = (ROOT / "model" / "bench.toml").read_text()
    labels = {"fault": np.array(["none", "weak_spring", "lenoir_seized"], dtype=object),
              "severity": np.array([0.0, 0.6, 0.5]),
              "location": np.array(["-", "1L", "2R"], dtype=object),
              "unit": np.array(["u7", "u7", "u9"], dtype=object)}
    v = updating.run_corner_values(labels, p, bench, "test-params")
    entries = parse_entries(tomllib.loads(bench)["variability"], p)
    d7, d9 = draw_unit(entries, p, "u7").values, draw_unit(entries, p, "u9").values
    for c in ("1L", "1R", "2L", "2R"):
        assert v[c][0, 0] == pytest.approx(p.k_pz * d7[f"k_pz@{c}"], rel=1e-12)
        assert v[c][0, 1] == pytest.approx(p.c_eq * d7[f"lenoir_friction@{c}"], rel=1e-12)
    assert v["1L"][1, 0] == pytest.approx(0.4 * p.k_pz, rel=1e-12)
    assert v["1L"][1, 1] == pytest.approx(v["1L"][0, 1], rel=1e-12)    # the unit's own c_eq
    k = p.k_pz + 0.5 * p.k_px
    m = 0.25 * p.frame_mass * d9["frame_mass"]
    assert v["2R"][2, 0] == pytest.approx(k, rel=1e-12)
    assert v["2R"][2, 1] == pytest.approx(0.5 * p.c_eq + 0.5 * 2 * SEIZED_DAMPING_RATIO
                                          * math.sqrt(k * m), rel=1e-12)
    assert v["1L"][2, 0] == pytest.approx(p.k_pz * d9["k_pz@1L"], rel=1e-12)


def test_theta_round_trip_and_the_lost_link():
    p = _params()
    k = np.array([0.3e6, 1e6, 6e6])
    c = np.array([0.0, p.c_eq, 2 * p.c_eq])
    kk, cc = updating.from_theta(updating.to_theta(k, c, p), p)
    assert np.allclose(kk, k) and np.allclose(cc, c, atol=1e-6)
    assert updating.from_theta(np.array([0.0, -5.0]), p)[1] == 0.0     # below the shift: 0


def test_insufficient_library_is_a_clear_error():
    rng = np.random.default_rng(4)
    d = 4
    X, labels, theta = _synthetic_library(rng, np.zeros(d), rng.normal(size=(d, 2)), np.eye(d),
                                          n_healthy=5, n_fault=20)
    with pytest.raises(updating.UpdateError, match="5 healthy runs"):
        updating.fit_surrogate(X, labels, theta, "1L", (50.0, 10.0))
    X, labels, theta = _synthetic_library(rng, np.zeros(d), rng.normal(size=(d, 2)), np.eye(d),
                                          n_healthy=20, n_fault=20)
    with pytest.raises(updating.UpdateError, match="0 runs of the suspension faults"):
        updating.fit_surrogate(X, labels, theta, "2R", (50.0, 10.0))
    theta[:] = 0.0                         # runs that do not move the corner: no slopes
    with pytest.raises(updating.UpdateError, match="do not vary"):
        updating.fit_surrogate(X, labels, theta, "1L", (50.0, 10.0))


def test_identify_warns_instead_of_failing_without_an_update(tmp_path):
    """A library of units without the bench file (no draws), and one without suspension-fault
    runs: identify's parameters are the severity map's, with a warning naming why."""
    import json
    import shutil
    pd = pytest.importorskip("pandas")
    from model.monitoring import health
    from scenarios.identify import load_library, updated_parameters
    rng = np.random.default_rng(5)
    names = health.feature_names()
    rows = [{"case": i, "fault": "none", "location": "-", "severity": 0.0, "speed_kmh": 50.0,
             "load_t": 10.0, "seed": i, "unit": 300 + i,
             **dict(zip(names, rng.normal(0, 1, len(names))))} for i in range(12)]
    lib_dir = tmp_path / "lib"
    lib_dir.mkdir()
    pd.DataFrame(rows).to_csv(lib_dir / "features.csv", index=False)
    (lib_dir / "library.json").write_text(json.dumps({"features": names,
                                                      "sample_rate_hz": 5120.0}))
    shutil.copyfile(PARAMS, lib_dir / "params.toml")
    lib, _ = load_library(lib_dir)
    p = _params()
    x = rng.normal(0, 1, len(names))
    warnings = []
    out = updated_parameters("weak_spring", "1L", 0.5, [0.3, 0.7], x, lib, lib_dir,
                             (50.0, 10.0), p, warnings)
    assert out["k_pz"]["value"] == pytest.approx(0.5 * p.k_pz)
    assert "severity map" in out["k_pz"]["how"] and "from_severity" not in out["k_pz"]
    assert len(warnings) == 1 and "no model update" in warnings[0] and "bench" in warnings[0]
    shutil.copyfile(ROOT / "model" / "bench.toml", lib_dir / "bench.toml")
    warnings = []
    out = updated_parameters("lenoir_lost", "2R", 0.5, [0.3, 0.7], x, lib, lib_dir,
                             (50.0, 10.0), p, warnings)
    assert out["c_eq"]["value"] == pytest.approx(0.5 * p.c_eq)
    assert len(warnings) == 1 and "0 runs of the suspension faults" in warnings[0]


def test_blind_parameter_score_counts_and_errors():
    """identify's score of the corner parameters on hand-made recordings: coverage counts,
    median relative errors (c_eq's against at least 0.1 x nominal) and the severity map's."""
    from scenarios.identify import _score_parameters, score_parameters

    def pars(k, k_iv, c, c_iv, map_k, map_c):
        return {"k_pz": {"value": k, "interval_90": k_iv, "nominal": 1e6,
                         "prior_interval_90": [1e5, 1e7],
                         "from_severity": {"value": map_k, "interval_90": [map_k, map_k]}},
                "c_eq": {"value": c, "interval_90": c_iv, "nominal": 1e5,
                         "prior_interval_90": [0.0, 4e5],
                         "from_severity": {"value": map_c, "interval_90": [map_c, map_c]}}}
    truth = {"k_pz": 4e5, "c_eq": 0.0}
    a = _score_parameters(pars(5e5, [3e5, 6e5], 2e4, [0.0, 5e4], 4e5, 1e5), truth)
    b = _score_parameters(pars(2e5, [1e5, 3e5], 1e3, [5e2, 2e3], 3e5, 0.0), truth)
    assert a["k_pz"]["covered"] and not b["k_pz"]["covered"]
    assert a["c_eq"]["rel_error"] == pytest.approx(2e4 / 1e4)          # floor 0.1 x 1e5
    assert b["k_pz"]["map_rel_error"] == pytest.approx(0.25)
    assert a["k_pz"]["width_vs_prior"] == pytest.approx(3e5 / 9.9e6)
    assert _score_parameters({}, truth) is None
    rows = [{"right": True, "location": "1L", "fault": "weak_spring", "parameters": a},
            {"right": True, "location": "2R", "fault": "weak_spring", "parameters": b},
            {"right": False, "location": "1L", "fault": "weak_spring", "parameters": a}]
    g = {(x["group"], x["parameter"]): x for x in score_parameters(rows)}
    allk = g[("all", "k_pz")]
    assert (allk["n"], allk["covered"], allk["map_covered"]) == (2, 1, 1)
    assert allk["median_rel_error"] == pytest.approx(np.median([0.25, 0.5]))
    assert g[("front corners (1L, 1R)", "c_eq")]["n"] == 1
    assert g[("lenoir_lost", "k_pz")]["n"] == 0
