"""The drive-by records (the vehicle as a sensor, docs/model.md §12) against independent
computations: the vehicle's DOF accelerations against the second time-derivative of its
recorded displacements and against the closed-form response of quarter cars on a harmonic road
(the rigid-road limit of a very stiff deck), the deck deflection under each axle against the
deflection monitored where the axle is, the spectrum of a slow crossing against the bridge's
first natural frequency; sampling, sensor noise, bad input, and that nothing else changes.

Every crossing uses ``backend="numpy"`` (records always run there) and the one-span
``simply-supported`` deck (22.35 m) to keep the runs short.
"""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest

import vbi_env
from vbi_env.core import RoadProfile, backends, response
from vbi_env.core.response import RECORDABLE
from vbi_env.errors import ConfigError
from vbi_env.presets import bridge_preset, vehicle_preset
from vbi_env.study.presets import DRIVEBY_CART

#: the module (``vbi_env.core.simulate`` is also the name of the function)
simulate_module = importlib.import_module("vbi_env.core.simulate")
SPAN = "simply-supported"
L = 22.35  # its length (m), vbi_env/presets.py
DRIVE_BY = ("vehicle_acceleration", "contact_response")
#: the drive-by data set's light single-axle cart (1.52 and 16.7 Hz on a rigid road)
CART = DRIVEBY_CART


def run(**kw) -> vbi_env.CrossingResult:
    kw.setdefault("bridge", SPAN)
    kw.setdefault("backend", "numpy")
    return vbi_env.simulate(**kw)


def away_from_deck_events(result, vehicle, margin: float) -> np.ndarray:
    """(N+1,) True at the steps more than ``margin`` (s) from an axle entering or leaving the
    deck: there the tyre's dashpot meets the deck's slope at the support at once, a jump of
    the contact force and so of the accelerations (no derivative converges across it)."""
    t, p = result.time, result.position[0]
    keep = np.ones(t.size, dtype=bool)
    for d in vehicle.axle_offsets:
        for edge in (0.0, L):
            crossing = p - d >= edge
            if crossing.any() and not crossing.all():
                keep &= np.abs(t - t[np.argmax(crossing)]) > margin
    return keep


# ---------------------------------------------------------------- (a) z'' of the recorded z
@pytest.mark.parametrize("vehicle", ["foton-dumper", "two-axle-truck"])
def test_vehicle_accelerations_are_the_second_derivative_of_the_displacements(vehicle):
    """On a class B road over the span, bounce, pitch (the rigid two-axle truck, rad/s^2) and
    axle hops. Newmark's rule is the trapezoidal rule of z' and z'', so the recorded samples
    obey (z[k+1] - 2 z[k] + z[k-1]) / dt^2 = (a[k-1] + 2 a[k] + a[k+1]) / 4 to rounding
    (measured 1e-13 to 4e-12 of each DOF's peak); the central difference itself converges to
    the recorded acceleration at O(dt^2): away from the deck's edges (0.05 s) its error is
    0.0004-0.006 of each DOF's peak at dt = 1 ms and falls by 3.94-3.99 per halving of dt."""
    veh = vbi_env.build_vehicle(vehicle)
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        r = run(
            vehicle=vehicle,
            road="B",
            seeds=[3],
            approach_length=10.0,
            dt=dt,
            record=("vehicle", "vehicle_acceleration", "position"),
        )
        z, a = r.vehicle_displacement[0], r.vehicle_acceleration[0]
        assert a.shape == z.shape == (r.time.size, veh.n_dofs)
        peak = np.abs(a).max(axis=0)
        central = (z[2:] - 2 * z[1:-1] + z[:-2]) / dt**2
        trapezoidal = (a[2:] + 2 * a[1:-1] + a[:-2]) / 4
        assert np.all(np.abs(central - trapezoidal).max(axis=0) < 1e-10 * peak)
        keep = away_from_deck_events(r, veh, 0.05)[1:-1]
        errors.append(np.abs(central - a[1:-1])[keep].max(axis=0) / peak)
        # the body point above each axle (the body_acceleration record, docs/model.md §8) is
        # the same equation of motion through the output maps
        body = a @ veh.body_point_map.T if getattr(veh, "rigid", False) else a[:, veh.body_dof]
        np.testing.assert_allclose(
            r.body_acceleration[0], body, rtol=0, atol=1e-13 * np.abs(body).max()
        )
    errors = np.array(errors)
    assert np.all(errors[1] < 1e-2)
    ratios = errors[:-1] / errors[1:]
    assert np.all((ratios > 3.8) & (ratios < 4.2)), ratios


# ---------------------------------------------------------------- (b) the rigid-road limit
def quarter_car(axle: dict, amplitude, wavenumber, phase, speed, t):
    """Closed-form body and axle displacement (m) and acceleration (m/s^2) of a quarter car.

    The body mass on its suspension over the axle mass on its tyre, driving at ``speed`` over
    the rigid road r = amplitude cos(wavenumber (x0 + speed t) + phase), starting at rest in
    static equilibrium on the road (both masses at r(x0), at rest). Steady state from the
    complex frequency response, transient from the eigen-decomposition of the first-order
    system: exact, written from the equations of motion, sharing no code with vbi_env.
    """
    m1, m2 = axle["body_mass"], axle["axle_mass"]
    k1, c1 = axle["suspension_stiffness"], axle["suspension_damping"]
    k2, c2 = axle["tyre_stiffness"], axle["tyre_damping"]
    Minv = np.diag([1 / m1, 1 / m2])
    K = np.array([[k1, -k1], [-k1, k1 + k2]])
    C = np.array([[c1, -c1], [-c1, c1 + c2]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    w = wavenumber * speed  # rad/s
    U = amplitude * np.exp(1j * phase)  # r(t) = Re(U e^{i w t})
    b = np.array([0, 0, 0, (k2 + 1j * w * c2) / m2])  # the tyre's k r + c r' on the axle
    X = np.linalg.solve(1j * w * np.eye(4) - A, b * U)
    x_steady = np.real(X[:, None] * np.exp(1j * w * t))
    x0 = np.array([np.real(U), np.real(U), 0.0, 0.0]) - np.real(X)
    lam, V = np.linalg.eig(A)
    x = x_steady + np.real(V @ (np.linalg.solve(V, x0)[:, None] * np.exp(lam[:, None] * t)))
    road = np.real(U * np.exp(1j * w * t)), np.real(1j * w * U * np.exp(1j * w * t))
    acc = A @ x
    acc[3] += (k2 * road[0] + c2 * road[1]) / m2
    return x[0], x[1], acc[2], acc[3]


@pytest.mark.parametrize(("stiffen", "bound"), [(1e4, 5e-4), (1.0, None)])
def test_on_a_very_stiff_deck_the_truck_rides_the_road_like_independent_quarter_cars(
    stiffen, bound
):
    """The FOTON truck's axles are independent quarter cars (docs/model.md §2). At 10 m/s over
    a single harmonic (5 mm, 5 m wavelength: 2 Hz, near the body bounce) with 10 m of
    approach, on the span with 10^4 times its I (first mode 437 Hz, 2.4 um under the truck),
    every body and axle acceleration and body displacement equals the closed form to 1.5e-4,
    2.2e-4 and 2.3e-4 of its peak at dt = 0.2 ms (the deck's own deflection is the floor),
    and the road under each axle is the profile (9e-17 m). On the span as it is (25 mm
    under the truck) the same comparison is off by 0.8-2.3 of the peaks: the check sees the
    deck."""
    amplitude, wavelength, phase, speed, approach = 5e-3, 5.0, 0.7, 10.0, 10.0
    k = 2 * np.pi / wavelength
    profile = RoadProfile(np.array([k]), np.array([amplitude]), np.array([phase]))
    bridge = bridge_preset(SPAN)
    bridge["second_moment"] *= stiffen
    r = run(
        bridge=bridge,
        road="C",  # its band (to 17.8 rad/m) holds the harmonic
        profiles=[profile],
        speed=speed,
        approach_length=approach,
        dt=2e-4,
        record=("vehicle", "vehicle_acceleration", "contact_response"),
    )
    truck = vehicle_preset("foton-dumper")
    offsets = np.concatenate([[0.0], np.cumsum(truck["axle_spacing"])])
    veh = vbi_env.build_vehicle("foton-dumper")
    worst = 0.0
    for i, axle in enumerate(truck["axles"]):
        start_phase = k * (-approach - offsets[i]) + phase
        z1, _, a1, a2 = quarter_car(axle, amplitude, k, start_phase, speed, r.time)
        body, hop = veh.body_dof[i], veh.contact_dof[i]
        for got, want in (
            (r.vehicle_acceleration[0, :, body], a1),
            (r.vehicle_acceleration[0, :, hop], a2),
            (r.vehicle_displacement[0, :, body], z1),
        ):
            worst = max(worst, np.abs(got - want).max() / np.abs(want).max())
        road = amplitude * np.cos(k * speed * r.time + start_phase)
        assert np.abs(r.road_elevation[0, :, i] - road).max() < 1e-9 * amplitude
    if bound is None:
        assert worst > 0.1
    else:
        assert worst < bound
        assert np.abs(r.contact_deflection).max() < 1e-3 * amplitude


# ---------------------------------------------------------------- (c) the contact response
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("solver", [{"static_correction": False}, {"modes": None}])
def test_contact_deflection_is_the_deck_deflection_where_the_axle_is(direction, solver):
    """Monitors every metre; at 10 m/s and dt = 1 ms each axle of the FOTON truck passes each
    monitor on a step, where its recorded contact deflection equals the monitored deflection
    (an independent path: the bridge's field rows, not the element table under the axles) to
    9e-16 of the peak, with the retained modes (no static correction) and with the full FE
    model, in both directions, on a class C road. It is exactly 0 off the deck, and the road
    under each axle is the profile's exact harmonic sum there to the road table's
    interpolation error (docs/model.md §3; measured 2.5e-9 of the peak elevation)."""
    speed, dt = 10.0, 1e-3
    monitors = np.arange(1.0, 22.0, 1.0)
    r = run(
        road="C",
        seeds=[0, 1],
        speed=speed,
        direction=direction,
        monitor=monitors,
        record=("deflection", "contact_response", "position"),
        **solver,
    )
    veh = vbi_env.build_vehicle(None)
    scale = np.abs(r.deflection).max()
    assert scale > 0.01
    for i, d in enumerate(veh.axle_offsets):
        for m, x in enumerate(monitors):
            path = x if direction == 1 else L - x
            step = round((path + d) / (speed * dt))
            np.testing.assert_allclose(
                r.contact_deflection[:, step, i], r.deflection[:, step, m], rtol=0, atol=5e-15
            )
    path = r.position[0][:, None] - veh.axle_offsets  # (N+1, n)
    off = (path < 0) | (path > L)
    assert off.any() and (~off).any()
    assert np.all(r.contact_deflection[:, off] == 0.0)
    assert np.all(r.contact_deflection[:, (path > 0.5) & (path < L - 0.5)] != 0.0)
    road_model = vbi_env.build_road("C")
    for b, seed in enumerate(r.seeds):
        exact = road_model.sample(np.random.default_rng(seed)).elevation(path)
        assert np.abs(r.road_elevation[b] - exact).max() < 1e-7 * np.abs(exact).max()
    np.testing.assert_array_equal(r.contact_profile, r.road_elevation - r.contact_deflection)


def test_contact_deflection_leaves_out_the_static_correction_of_the_monitors():
    """With the default modal reduction (7 modes of the span) the monitored deflection adds the
    dropped modes' quasi-static share (docs/model.md §4); the tyre rides the retained modes'
    deck, which the contact deflection reports: under the front axle at midspan they differ by
    2.5e-4 of the deflection."""
    r = run(seeds=[0], monitor=[L / 2], record=("deflection", "contact_response"))
    step = round(L / 2 / (10.0 * 1e-3))
    mid, contact = r.deflection[0, step, 0], r.contact_deflection[0, step, 0]
    assert 1e-5 < (mid - contact) / mid < 1e-3


# ---------------------------------------------------------------- (d) the drive-by idea
@pytest.mark.parametrize("dof", [0, 1])
def test_a_slow_crossing_spectrum_shows_the_first_bridge_frequency(dof):
    """The light cart at 2 m/s over the smooth span, its accelerometer sampled at 100 Hz
    (``record_interval=10``): while it is on the deck (11.2 s, resolution 0.089 Hz) the largest
    peak of the Hann-windowed spectrum of its body (axle) acceleration between 1 and 30 Hz
    lies at 4.372 Hz (4.377 Hz), the span's first natural frequency being 4.371 Hz, not at the
    cart's own bounce (1.52 Hz). The accelerations are small (0.3 and 1 mm/s^2 at most: a
    smooth deck at 2 m/s barely vibrates)."""
    f1 = vbi_env.build_bridge(SPAN).natural_frequencies(1)[0]
    r = run(
        vehicle=CART, speed=2.0, record=("vehicle_acceleration", "position"), record_interval=10
    )
    fs = 1.0 / (r.time[1] - r.time[0])
    assert fs == pytest.approx(100.0)
    on = (r.position[0] >= 0.0) & (r.position[0] <= L)
    a = r.vehicle_acceleration[0, on, dof]
    a = (a - a.mean()) * np.hanning(a.size)
    pad = 16 * a.size
    spectrum = np.abs(np.fft.rfft(a, n=pad))
    freq = np.fft.rfftfreq(pad, 1.0 / fs)
    band = (freq > 1.0) & (freq < 30.0)
    peak = freq[band][np.argmax(spectrum[band])]
    resolution = fs / a.size
    assert abs(peak - f1) < resolution
    assert vbi_env.build_vehicle(CART).natural_frequencies()[0] < f1 - 10 * resolution


# ---------------------------------------------------------------- sampling and sensor noise
def test_record_interval_keeps_every_kth_step_of_every_history():
    """Decimated histories are the full ones' steps 0, k, 2k, ... bit for bit, across chunks
    that k does not divide; the extremes and DAF use every step either way."""
    record = ("deflection", "contact_force", "vehicle", "position", *DRIVE_BY)
    full = run(road="C", seeds=[0, 1], record=record, chunk_steps=37)
    k = 7
    part = run(road="C", seeds=[0, 1], record=record, chunk_steps=37, record_interval=k)
    N = full.time.size - 1
    assert N % k != 0
    np.testing.assert_array_equal(part.time, np.arange(0, N + 1, k) * 1e-3)
    for f in dataclasses.fields(vbi_env.CrossingResult):
        a, b = getattr(full, f.name), getattr(part, f.name)
        if isinstance(a, np.ndarray) and a.ndim >= 2 and a.shape[1] == N + 1:
            np.testing.assert_array_equal(b, a[:, ::k], err_msg=f.name)
        elif f.name != "time":
            np.testing.assert_array_equal(b, a, err_msg=f.name)


def test_sensor_noise_is_gaussian_seeded_and_reaches_no_physics():
    """sigma = 0.2 m/s^2 on the FOTON's front body, 0.05 m/s^2 on its other DOFs and 2 mm on
    the road under each axle: the noise's sample mean and standard deviation are within their
    sampling error of 0 and sigma; the same noise_seed and crossing seed give the same noise
    whatever the batch, another noise_seed other noise; every other field is bit for bit the
    noiseless run's."""
    record = ("deflection", "vehicle", *DRIVE_BY)
    clean = run(road="C", seeds=[4, 7], record=record)
    sigma = [0.2, 0.05, 0.05, 0.05, 0.05, 0.05]
    noise = {"vehicle_acceleration": sigma, "road_elevation": 2e-3}
    noisy = run(road="C", seeds=[4, 7], record=record, sensor_noise=noise, noise_seed=11)
    e = noisy.vehicle_acceleration - clean.vehicle_acceleration
    n = e.shape[0] * e.shape[1]
    assert np.all(np.abs(e.mean(axis=(0, 1))) < 4 * np.array(sigma) / np.sqrt(n))
    np.testing.assert_allclose(e.std(axis=(0, 1)), sigma, rtol=4 / np.sqrt(n))
    er = noisy.road_elevation - clean.road_elevation
    assert er.std() == pytest.approx(2e-3, rel=4 / np.sqrt(er.size))
    corr = np.corrcoef(e[0, :, 1], e[1, :, 1])[0, 1]  # the crossings' streams are independent
    assert abs(corr) < 4 / np.sqrt(e.shape[1])
    np.testing.assert_array_equal(noisy.contact_deflection, clean.contact_deflection)
    for f in dataclasses.fields(vbi_env.CrossingResult):
        if f.name not in ("vehicle_acceleration", "road_elevation"):
            a, b = getattr(clean, f.name), getattr(noisy, f.name)
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(b, a, err_msg=f.name)
    alone = run(road="C", seeds=[7], record=record, sensor_noise=noise, noise_seed=11)
    # the same noise (a batch of one rounds the physics differently, by ~1e-15)
    np.testing.assert_allclose(
        alone.vehicle_acceleration[0], noisy.vehicle_acceleration[1], rtol=0, atol=1e-12
    )
    other = run(road="C", seeds=[4, 7], record=record, sensor_noise=noise, noise_seed=12)
    assert not np.any(other.vehicle_acceleration == noisy.vehicle_acceleration)


# ---------------------------------------------------------------- (e) bad input
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"record_interval": 0}, "record_interval = 0 is not allowed: must be an integer >= 1"),
        ({"record_interval": 2.5}, "record_interval = 2.5 is not allowed"),
        ({"record": ("vehicle_accel",)}, "record = ['vehicle_accel'] is not allowed"),
        ({"sensor_noise": 0.1}, "sensor_noise = 0.1 is not allowed: must be a mapping"),
        (
            {"sensor_noise": {"vehicle_accel": 0.1}, "record": DRIVE_BY},
            "did you mean 'vehicle_acceleration'",
        ),
        (
            {"sensor_noise": {"contact_deflection": 1e-4}},
            "sensor_noise['contact_deflection'] = 0.0001 is not allowed: contact_deflection is "
            "recorded by record entry 'contact_response'",
        ),
        (
            {"sensor_noise": {"vehicle_acceleration": -0.1}, "record": DRIVE_BY},
            "sensor_noise['vehicle_acceleration'] = -0.1 is not allowed: must be >= 0 (m/s^2)",
        ),
        (
            {"sensor_noise": {"vehicle_acceleration": float("nan")}, "record": DRIVE_BY},
            "sensor_noise['vehicle_acceleration'] = nan is not allowed: must be a finite",
        ),
        (
            {"sensor_noise": {"road_elevation": [1e-3, "x"]}, "record": DRIVE_BY},
            "sensor_noise['road_elevation'][1] = 'x' is not allowed: must be a real number (m)",
        ),
        (
            {"sensor_noise": {"vehicle_acceleration": [0.1, 0.1]}, "record": DRIVE_BY},
            "sensor_noise['vehicle_acceleration'] = [0.1, 0.1] is not allowed: give one "
            "standard deviation or one per channel (6 vehicle DOFs)",
        ),
        ({"noise_seed": -1}, "noise_seed = -1 is not allowed: must be an integer >= 0"),
    ],
)
def test_bad_drive_by_arguments_are_refused_before_anything_runs(kwargs, message, monkeypatch):
    def no_run(*args, **kw):
        raise AssertionError("a crossing started")

    monkeypatch.setattr(simulate_module, "Simulator", no_run)
    with pytest.raises(ConfigError) as err:
        vbi_env.simulate(bridge=SPAN, **kwargs)
    assert message in str(err.value)


# ---------------------------------------------------------------- (f) nothing else changes
def test_the_drive_by_records_change_nothing_else_and_cost_nothing_unrequested(monkeypatch):
    """Adding the drive-by records leaves every other field bit for bit as it was; without them
    neither their formulas nor the road under the axles are evaluated (the default record, the
    deck's histories), and the new fields are None."""
    base = tuple(name for name in RECORDABLE if name not in DRIVE_BY)
    with_records = run(road="C", seeds=[0, 1], record=(*base, *DRIVE_BY))
    without = run(road="C", seeds=[0, 1], record=base)
    for f in dataclasses.fields(vbi_env.CrossingResult):
        a = getattr(without, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(getattr(with_records, f.name), a, err_msg=f.name)
    assert with_records.model_info == without.model_info

    def not_wanted(*args, **kw):
        raise AssertionError("computed without being requested")

    for module in (response, simulate_module):
        monkeypatch.setattr(module, "vehicle_accelerations", not_wanted)
        monkeypatch.setattr(module, "contact_deflections", not_wanted)
    monkeypatch.setattr(backends, "_road", not_wanted)  # Newmark reads the road table only
    for record in (("deflection", "contact_force"), ("deflection", "acceleration", "position")):
        r = run(road="C", seeds=[0, 1], record=record)
        for name in ("vehicle_acceleration", "contact_deflection", "road_elevation"):
            assert getattr(r, name) is None
        assert r.contact_profile is None
        np.testing.assert_array_equal(r.deflection, without.deflection)


@pytest.mark.parametrize(
    ("road", "solver"),
    [
        (None, {"integrator": "rk-merson", "dt": 2e-3, "rk_rtol": 1e-4, "rk_atol": 1e-7}),
        ("C", {"contact": "unilateral"}),
    ],
)
def test_drive_by_records_on_the_other_integrator_paths(road, solver):
    """RK-Merson (loosened tolerances, for time) and unilateral contact record the same
    equation of motion: the body point above each axle agrees with the body_acceleration
    record to rounding."""
    r = run(road=road, speed=20.0, seeds=[0], record=("vehicle", *DRIVE_BY), **solver)
    veh = vbi_env.build_vehicle(None)
    body = r.vehicle_acceleration[0][:, veh.body_dof]
    np.testing.assert_allclose(
        r.body_acceleration[0], body, rtol=0, atol=1e-12 * np.abs(body).max()
    )
    assert np.all(np.isfinite(r.contact_deflection)) and np.all(np.isfinite(r.road_elevation))
