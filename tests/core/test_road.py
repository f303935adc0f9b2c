"""ISO 8608 road generation: spectra, variance, seeding, conventions, exact grid evaluation."""

import itertools

import numpy as np
import pytest
from scipy.signal import welch

from vbi_env import ConfigError, build_road
from vbi_env.config import ROAD_CLASSES
from vbi_env.core.road import RoadTable, _grid_values


def ensemble_psd(model, n_profiles, dx, seed=0):
    """Welch PSD (m^3 vs cycle/m) averaged over an ensemble of profiles one period long."""
    period = 2 * np.pi / (model.wavenumbers[1] - model.wavenumbers[0])
    n = int(period / dx)
    rng = np.random.default_rng(seed)
    profiles = [model.sample(rng) for _ in range(n_profiles)]
    r = _grid_values(profiles, 0.0, dx, n)[:, 0]
    f, p = welch(r, fs=1.0 / dx, nperseg=n // 2, window="hann", axis=-1)
    return f, p.mean(axis=0), np.var(r, axis=1).mean()


#: ISO 8608's reference wavenumber (cycle/m)
N0 = 0.1


def iso8608_psd(n, gd, w):
    """ISO 8608 (2016) displacement PSD G_d(n) = G_d(n0) (n / n0)^-w (m^3), n in cycle/m."""
    return gd * (np.asarray(n) / N0) ** -w


def iso8608_variance(gd, w, lo, hi):
    """Integral of :func:`iso8608_psd` from ``lo`` to ``hi`` (cycle/m), m^2."""
    if w == 1:
        return gd * N0 * np.log(hi / lo)
    return gd * N0**w * (lo ** (1 - w) - hi ** (1 - w)) / (w - 1)


def band_compare(target, f, p, lo, hi, n_bands=16):
    """Welch estimate over the band average of ``target`` (a PSD in cycle/m), per band - 1."""
    edges = np.geomspace(lo, hi, n_bands + 1)
    rel = []
    for a, b in itertools.pairwise(edges):
        sel = (f >= a) & (f < b)
        fine = np.linspace(a, b, 200)
        rel.append(p[sel].mean() / np.mean(target(fine)) - 1)
    return np.array(rel)


@pytest.mark.parametrize(
    "road, gd, w",
    [({"class": "C"}, 256e-6, 2.0), ({"gd": 32e-6, "waviness": 2.5}, 32e-6, 2.5)],
    ids=["class-C", "gd32-w2.5"],
)
def test_iso_ensemble_psd_and_variance(road, gd, w):
    """Against ISO 8608's formula written out (class C: G_d(n0) = 256e-6 m^3, the geometric
    mean of the class, w = 2), not the model's own psd functions."""
    model = build_road(road)
    f, p, var = ensemble_psd(model, 200, 0.05)
    lo, hi = model.config.band
    assert (lo, hi) == (0.011, 2.83)  # docs/model.md §3: the band in cycle/m

    def target(n):
        return iso8608_psd(n, gd, w)

    # Welch with Hann windows cannot resolve the first few resolution widths of a record;
    # from 0.05 cycle/m (4.5 n_min) up the ensemble estimate must match band by band
    # (measured, seed 0: at most 0.074 / 0.086 in all bands, 0.040 / 0.042 above the first two)
    rel = band_compare(target, f, p, 0.05, hi * 0.9)
    assert np.max(np.abs(rel)) < 0.10, rel
    assert np.max(np.abs(rel[2:])) < 0.05, rel
    exact_var = iso8608_variance(gd, w, lo, hi)
    assert var == pytest.approx(exact_var, rel=0.03)  # measured: -0.8 % and -1.4 %
    # the lowest harmonics carry exactly the target PSD: A_k = sqrt(2 G_d(n_k) dn)
    np.testing.assert_allclose(
        model.amplitudes[:5],
        np.sqrt(2 * target(model.band_centres[:5]) * model.band_width),
        rtol=1e-12,
    )
    # the discrete variance sum A_k^2 / 2 is the midpoint rule (1000 bands) of the exact band
    # integral, low where the PSD is steepest (measured: -5.4e-3 for w = 2, -1.0e-2 for 2.5)
    assert model.variance == pytest.approx(exact_var, rel=0.015)


def test_paper_angular_convention_psd():
    """The paper's angular reading (docs/model.md §3): S(Omega) = G_d (Omega / Omega0)^-2 per
    rad/m, Omega0 = 1 / (2 pi) rad/m, so per cycle/m G(n) = 2 pi S(2 pi n), over Omega in
    [0.011, 2.83] rad/m."""
    gd = 256e-6
    model = build_road({"gd": gd, "convention": "paper-angular"})
    f, p, var = ensemble_psd(model, 100, 0.25)
    lo, hi = np.array([0.011, 2.83]) / (2 * np.pi)  # rad/m -> cycle/m

    def target(n):
        omega = 2 * np.pi * np.asarray(n)
        return 2 * np.pi * gd * (omega * 2 * np.pi) ** -2.0

    rel = band_compare(target, f, p, lo * 5, hi * 0.9)
    assert np.max(np.abs(rel)) < 0.07, rel  # measured: 0.045 (seed 0, 100 profiles)
    exact_var = gd / (2 * np.pi) ** 2 * (1 / 0.011 - 1 / 2.83)  # integral of S over the band
    assert var == pytest.approx(exact_var, rel=0.03)  # measured: -0.8 %
    assert model.variance == pytest.approx(exact_var, rel=0.01)  # measured: -5.4e-3


def test_conventions_are_scaled_as_model_md_says():
    gd = 512e-6
    iso = build_road({"gd": gd})
    lit = build_road({"gd": gd, "convention": "paper-literal"})
    ang = build_road({"gd": gd, "convention": "paper-angular"})
    # iso: G(n0 = 0.1 cycle/m) = gd; paper-literal: S(1/(2 pi) cycle/m) = gd
    assert iso.psd(0.1) == pytest.approx(gd)
    assert lit.psd(1 / (2 * np.pi)) == pytest.approx(gd)
    np.testing.assert_allclose(lit.amplitudes / iso.amplitudes, 1 / (0.1 * 2 * np.pi), rtol=1e-12)
    np.testing.assert_allclose(iso.wavenumbers, lit.wavenumbers)
    # paper-angular: the band is in rad/m and A_k = sqrt(2 S(Omega_k) dOmega)
    om = ang.wavenumbers
    assert om.min() > 0.011 and om.max() < 2.83
    d_om = (2.83 - 0.011) / 1000
    np.testing.assert_allclose(
        ang.amplitudes, np.sqrt(2 * gd * (om * 2 * np.pi) ** -2 * d_om), rtol=1e-12
    )
    # variances: integral of S over each band
    for m, lo, hi, n0 in ((iso, 0.011, 2.83, 0.1), (ang, 0.011, 2.83, 1 / (2 * np.pi))):
        assert m.variance == pytest.approx(gd * n0**2 * (1 / lo - 1 / hi), rel=1e-2)


def test_classes_and_limits():
    assert ROAD_CLASSES["A"] == pytest.approx(16e-6)
    assert ROAD_CLASSES["H"] == pytest.approx(262144e-6)
    up = build_road({"class": "E", "class_value": "upper"})
    lo = build_road({"class": "E", "class_value": "lower"})
    assert up.config.gd == pytest.approx(8192e-6)
    assert lo.config.gd == pytest.approx(2048e-6)
    assert build_road("smooth").smooth and build_road(None).smooth


def test_identical_seeds_identical_profiles():
    m = build_road("D")
    a = m.sample(np.random.default_rng(7))
    b = m.sample(np.random.default_rng(7))
    c = m.sample(np.random.default_rng(8))
    x = np.linspace(-10, 60, 333)
    assert np.array_equal(a.elevation(x), b.elevation(x))
    assert not np.allclose(a.elevation(x), c.elevation(x))
    # smooth roads draw the same phases: later draws do not depend on roughness
    g1, g2 = np.random.default_rng(3), np.random.default_rng(3)
    build_road("smooth").sample(g1)
    build_road("B").sample(g2)
    assert g1.uniform() == g2.uniform()


def test_slope_and_curvature_are_derivatives():
    p = build_road("C").sample(np.random.default_rng(1))
    x = np.linspace(0, 40, 801)
    h = 1e-4
    num = (p.elevation(x + h) - p.elevation(x - h)) / (2 * h)
    np.testing.assert_allclose(p.slope(x), num, rtol=0, atol=1e-6 * np.abs(num).max())
    num2 = (p.slope(x + h) - p.slope(x - h)) / (2 * h)
    np.testing.assert_allclose(p.curvature(x), num2, rtol=0, atol=1e-6 * np.abs(num2).max())


def test_chirp_grid_is_exact():
    p = build_road("C").sample(np.random.default_rng(2))
    x0, dx, n = -13.7, 0.013, 3001
    grid = p.on_grid(x0, dx, n)
    x = x0 + dx * np.arange(n)
    for got, exact in zip(grid, (p.elevation(x), p.slope(x), p.curvature(x)), strict=True):
        assert np.abs(got - exact).max() < 1e-11 * np.abs(exact).max()


def test_road_table_interpolation_accuracy():
    m = build_road("C")
    rng = np.random.default_rng(3)
    profiles = [m.sample(rng) for _ in range(4)]
    table = RoadTable(profiles, -20.0, 70.0)
    x = np.random.default_rng(4).uniform(-20, 70, 2000)
    r, dr = table.evaluate(x)
    for i, p in enumerate(profiles):
        er, es = p.elevation(x), p.slope(x)
        assert np.abs(r[i] - er).max() < 1e-7 * er.std()
        assert np.abs(dr[i] - es).max() < 1e-5 * es.std()
    # per-profile positions, and positions off the table fall back to the exact sum
    xx = np.stack([x[:5] + i for i in range(4)])
    xx[2, 0] = 500.0
    r2, _ = table.evaluate(xx, per_profile=True)
    for i, p in enumerate(profiles):
        np.testing.assert_allclose(r2[i], p.elevation(xx[i]), atol=1e-7 * 0.02)


def test_patch_filter_attenuates_short_waves():
    a = build_road("C")
    b = build_road({"class": "C", "patch_length": 0.2})
    ratio = b.amplitudes / a.amplitudes
    n = a.wavenumbers / (2 * np.pi)
    np.testing.assert_allclose(ratio, np.abs(np.sinc(n * 0.2)), rtol=1e-12)
    assert ratio[-1] < 0.6 and ratio[0] > 0.999


@pytest.mark.parametrize(
    "cfg, match",
    [
        ({"class": "Z"}, "class"),
        ({"gd": -1.0}, "gd"),
        ({"class": "C", "band": [2.0, 1.0]}, "band"),
        ({"class": "C", "convention": "isoo"}, "did you mean 'iso'"),
        ({"class": "C", "harmonics": 0}, "harmonics"),
        ({"class": "C", "clas": "C"}, "did you mean 'class'"),
        ({"class": "C", "gd": 1e-4}, "not both"),
    ],
)
def test_bad_road_config(cfg, match):
    with pytest.raises(ConfigError, match=match):
        build_road(cfg)
