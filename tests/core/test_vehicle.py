"""Vehicle model: matrices, loads, frequencies, engine excitation, braking load transfer."""

import numpy as np
import pytest
import scipy.linalg

import vbi_env
from vbi_env import ConfigError, build_vehicle
from vbi_env.core import GRAVITY, build_road
from vbi_env.core.plan import build_model
from vbi_env.core.simulator import Simulator


def test_foton_dumper_loads_and_layout():
    v = build_vehicle("foton-dumper")
    assert v.n_axles == 3 and v.n_dofs == 6
    np.testing.assert_allclose(v.static_axle_loads, GRAVITY * np.array([5460, 9770, 9770]))
    assert v.total_mass == pytest.approx(25_000)
    np.testing.assert_allclose(v.axle_offsets, [0.0, 3.8, 5.15])


def test_two_mass_axle_frequencies():
    v = build_vehicle("foton-dumper")
    m1, m2, k1, k2 = 5200.0, 260.0, 2.6e6, 3.8e6
    K = np.array([[k1, -k1], [-k1, k1 + k2]])
    exact = np.sqrt(scipy.linalg.eigh(K, np.diag([m1, m2]), eigvals_only=True)) / (2 * np.pi)
    f = v.natural_frequencies()
    for fe in exact:
        assert np.min(np.abs(f - fe)) < 1e-9 * fe


def test_degenerate_sprung_mass_axle():
    v = build_vehicle("yang-yau-sprung-mass")
    assert v.n_dofs == 1 and v.contact_dof[0] == v.body_dof[0]
    assert v.natural_frequencies()[0] == pytest.approx(np.sqrt(1.595e6 / 5750) / (2 * np.pi))


def test_load_transfer_is_balanced_and_sized():
    v = build_vehicle("foton-dumper")
    dF = v.load_transfer(-3.0)
    assert dF.sum() == pytest.approx(0.0, abs=1e-9)
    wheelbase = 3.8 + 1.35 / 2
    assert -dF[0] == pytest.approx(25_000 * 3.0 * 1.5 / wheelbase)
    assert dF[1] == dF[2] > 0


def test_braking_shifts_tyre_load_to_front_quasi_statically():
    model = build_model("nguyen-tri-phuong", "foton-dumper", {"dt": 1e-3})
    sim = Simulator(model, build_road(None), 1, x_min=-500, x_max=10, controlled=True)
    sim.reset([build_road(None).sample(np.random.default_rng(0))], -450.0, 25.0)
    sim.advance(15000, accel=[-1.0])  # suspension transients decay (zeta ~ 2 %)
    resp = sim.advance(5000, accel=[-1.0], record=frozenset({"contact_force"}))
    assert sim.speed[0] == pytest.approx(5.0)
    comp = resp.contact_force[:, 0].mean(axis=0)
    # the closed form m a h / wheelbase (25 t, 1 m/s^2, h = 1.5 m, wheelbase to the tandem's
    # centre 3.8 + 1.35 / 2 m) onto the front axle, taken equally off the two tandem axles
    transfer = 25_000 * 1.0 * 1.5 / (3.8 + 1.35 / 2)
    expected = np.array([transfer, -transfer / 2, -transfer / 2])
    np.testing.assert_allclose(comp - model.static_loads, expected, rtol=2e-3)
    assert sim.x[0] < 0  # still on the approach


def test_engine_excitation_steady_state_matches_frequency_response():
    axle = {
        "body_mass": 4000.0,
        "axle_mass": 400.0,
        "suspension_stiffness": 4.0e5,
        "suspension_damping": 3.0e4,
        "tyre_stiffness": 2.0e6,
        "tyre_damping": 2.0e4,
    }
    G, f = 2000.0, 3.0
    veh = {"axles": [axle], "axle_spacing": [], "engine": {"amplitude": [G], "frequency": f}}
    v = 10.0
    res = vbi_env.simulate(
        "nguyen-tri-phuong",
        veh,
        None,
        v,
        approach_length=60.0,
        record=("vehicle",),
    )
    t = res.time
    sel = (t > 3.0) & (t < 5.5)  # transients decayed, still on the rigid approach
    z = res.vehicle_displacement[0, sel, 0]
    w = 2 * np.pi * f
    K = np.array([[4.0e5, -4.0e5], [-4.0e5, 2.4e6]])
    C = np.array([[3.0e4, -3.0e4], [-3.0e4, 5.0e4]])
    Mv = np.diag([4000.0, 400.0])
    Z = np.linalg.solve(K - w**2 * Mv + 1j * w * C, np.array([G, 0.0]))
    assert 0.5 * (z.max() - z.min()) == pytest.approx(abs(Z[0]), rel=2e-3)


@pytest.mark.parametrize(
    "cfg, match",
    [
        ({"preset": "foton-dumper", "axle_spacing": [3.8]}, "axle_spacing"),
        (
            {"axles": [{"body_mass": -1, "suspension_stiffness": 1e6}], "axle_spacing": []},
            "body_mass",
        ),
        (
            {
                "axles": [{"body_mass": 1e3, "suspension_stiffness": 1e6, "axle_mass": 100}],
                "axle_spacing": [],
            },
            "tyre_stiffness",
        ),
        (
            {
                "axles": [{"body_mass": 1e3, "suspension_stiffness": float("inf")}],
                "axle_spacing": [],
            },
            "suspension_stiffness",
        ),
        ({"axles": [], "axle_spacing": []}, "axles"),
        ({"preset": "foton-dumper", "axels": []}, "did you mean 'axles'"),
        ("foton", "valid presets"),
        ({"preset": "foton-dumper", "engine": {"amplitude": 100.0}}, "frequency"),
    ],
)
def test_bad_vehicle_config(cfg, match):
    with pytest.raises(ConfigError, match=match):
        build_vehicle(cfg)


def test_vehicle_is_the_deprecated_name_of_the_independent_axle_vehicle():
    """``Vehicle`` (docs/api.md) stays importable, with a DeprecationWarning naming the new name."""
    from vbi_env.core import IndependentAxleVehicle

    for module in (vbi_env, vbi_env.core, vbi_env.core.vehicle):
        with pytest.warns(DeprecationWarning, match="IndependentAxleVehicle"):
            assert module.Vehicle is IndependentAxleVehicle
        assert "Vehicle" not in getattr(module, "__all__", ())
    with pytest.warns(DeprecationWarning):
        from vbi_env import Vehicle
    assert isinstance(build_vehicle("foton-dumper"), Vehicle)
    assert repr(build_vehicle("foton-dumper")).startswith("IndependentAxleVehicle('foton-dumper'")
    with pytest.raises(AttributeError, match="no attribute 'Vehicles'"):
        vbi_env.Vehicles  # noqa: B018
