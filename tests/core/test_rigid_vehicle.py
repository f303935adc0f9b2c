"""Rigid-body vehicles (docs/model.md §6): static loads, rigid-road modes, energy, pitch moment.

Every expectation here is computed independently of :class:`RigidBodyVehicle`'s matrices:
the lever rule, a hand-written equilibrium of the statically indeterminate body, the Hessian
of the potential energy written out from Lagrange's equations, the classic bounce-pitch
closed form and a Newmark integration written for the test.
"""

import copy
import re

import numpy as np
import pytest
import scipy.linalg

from vbi_env import ConfigError, build_vehicle
from vbi_env.core.vehicle import GRAVITY, IndependentAxleVehicle, RigidBodyVehicle
from vbi_env.presets import vehicle_preset


def two_axle(**over):
    """A two-axle rigid truck (masses of a laden 18 t two-axle rigid, stiffness of the dumper)."""
    p = dict(
        body_mass=15000.0,
        pitch_inertia=15000.0 * 1.6**2,
        cg_position=3.2,
        cg_height=1.4,
        axle_mass=[600.0, 1000.0],
        suspension_stiffness=[6.0e5, 1.2e6],
        suspension_damping=[1.0e4, 2.0e4],
        tyre_stiffness=[1.8e6, 3.5e6],
        tyre_damping=[3000.0, 6000.0],
        axle_spacing=[5.0],
    )
    p.update(over)
    return RigidBodyVehicle(**p)


def three_axle(**over):
    p = dict(
        body_mass=20000.0,
        pitch_inertia=20000.0 * 1.8**2,
        cg_position=3.1,
        cg_height=1.6,
        axle_mass=[500.0, 900.0, 800.0],
        suspension_stiffness=[5.0e5, 1.5e6, 1.1e6],
        suspension_damping=[8.0e3, 2.0e4, 1.5e4],
        tyre_stiffness=[1.5e6, 3.4e6, 3.1e6],
        tyre_damping=[2.0e3, 4.0e3, 4.0e3],
        axle_spacing=[3.6, 1.4],
    )
    p.update(over)
    return RigidBodyVehicle(**p)


def potential(v, ks, z):
    """V = 1/2 sum k_s (z + d_i theta - z_i)^2 + 1/2 sum k_t z_i^2, from the vehicle's data."""
    zb, th, za = z[0], z[1], z[2:]
    d = v.cg_position - v.axle_offsets
    ks = np.asarray(ks)
    return 0.5 * np.sum(ks * (zb + d * th - za) ** 2) + 0.5 * np.sum(v.contact_stiffness * za**2)


def hessian(fun, n, h=1e-3):
    """Central-difference Hessian (exact for a quadratic up to rounding)."""
    H = np.zeros((n, n))
    E = np.eye(n) * h
    for i in range(n):
        for j in range(n):
            H[i, j] = (
                fun(E[i] + E[j]) - fun(E[i] - E[j]) - fun(-E[i] + E[j]) + fun(-E[i] - E[j])
            ) / (4 * h * h)
    return H


def test_two_axle_static_loads_follow_the_lever_rule():
    v = two_axle()
    L, a = 5.0, 3.2  # CG 3.2 m behind the front axle
    front = 15000.0 * (L - a) / L + 600.0
    rear = 15000.0 * a / L + 1000.0
    np.testing.assert_allclose(v.static_axle_loads, GRAVITY * np.array([front, rear]), rtol=1e-12)


def test_three_axle_static_loads_from_an_independent_equilibrium():
    v = three_axle()
    m, ms = 20000.0, np.array([500.0, 900.0, 800.0])
    ks, kt = np.array([5.0e5, 1.5e6, 1.1e6]), np.array([1.5e6, 3.4e6, 3.1e6])
    d = 3.1 - np.array([0.0, 3.6, 5.0])  # ahead of the CG
    ke = ks * kt / (ks + kt)  # suspension and tyre in series
    # suspension compression force F_i = ke (drop - theta d_i - m_i g / kt): the axle's own
    # weight compresses its tyre only. Equilibrium: sum F = m g, sum F d = 0 (about the CG).
    A = np.array([[ke.sum(), -(ke * d).sum()], [(ke * d).sum(), -(ke * d * d).sum()]])
    rhs = np.array(
        [m * GRAVITY + (ke * ms * GRAVITY / kt).sum(), (ke * d * ms * GRAVITY / kt).sum()]
    )
    drop, theta = np.linalg.solve(A, rhs)
    F = ke * (drop - theta * d - ms * GRAVITY / kt)
    np.testing.assert_allclose(v.static_axle_loads, F + ms * GRAVITY, rtol=1e-10)
    assert v.static_axle_loads.sum() == pytest.approx(GRAVITY * v.total_mass, rel=1e-12)
    # indeterminate: a stiffer middle suspension draws load from its neighbours
    stiffer = three_axle(suspension_stiffness=[5.0e5, 3.0e6, 1.1e6])
    assert stiffer.static_axle_loads[1] > v.static_axle_loads[1]


@pytest.mark.parametrize("make", [two_axle, three_axle])
def test_rigid_road_modes_match_an_independent_eigen_solution(make):
    v = make()
    ks = [5.0e5, 1.5e6, 1.1e6] if v.n_axles == 3 else [6.0e5, 1.2e6]
    n = v.n_dofs
    K = hessian(lambda z: potential(v, ks, z), n)
    M = np.diag(np.concatenate([[v.body_mass, v.pitch_inertia], v.dof_mass[2:]]))
    w2, shapes = scipy.linalg.eig(K, M)
    order = np.argsort(w2.real)
    f_exact = np.sqrt(w2.real[order]) / (2 * np.pi)
    f, phi = v.modes()
    np.testing.assert_allclose(f, f_exact, rtol=1e-7)
    for j in range(n):
        a = shapes[:, order[j]].real
        b = phi[:, j]
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        assert min(np.abs(a - b).max(), np.abs(a + b).max()) < 1e-6
    np.testing.assert_allclose(v.natural_frequencies(), f)


def test_two_axle_bounce_and_pitch_against_the_closed_form():
    # negligible unsprung masses: the body on the series springs k = ks kt / (ks + kt)
    v = two_axle(axle_mass=[1e-4, 1e-4])
    m, inertia, a, b = 15000.0, 15000.0 * 1.6**2, 3.2, 1.8
    kf = 6.0e5 * 1.8e6 / (6.0e5 + 1.8e6)
    kr = 1.2e6 * 3.5e6 / (1.2e6 + 3.5e6)
    # Gillespie (1992) Eq. 5-32ff with the body's pitch radius of gyration r^2 = I / m
    alpha = (kf + kr) / m
    beta = (kr * b - kf * a) / m
    gamma = (kf * a**2 + kr * b**2) / m
    r2 = inertia / m
    mean = 0.5 * (alpha + gamma / r2)
    root = np.sqrt(0.25 * (alpha - gamma / r2) ** 2 + beta**2 / r2)
    f_closed = np.sqrt([mean - root, mean + root]) / (2 * np.pi)
    np.testing.assert_allclose(v.natural_frequencies()[:2], f_closed, rtol=1e-6)


def test_damping_ratios_of_stiffness_proportional_damping():
    beta = 2e-3  # C = beta K on a rigid road: zeta_j = beta omega_j / 2
    ks, kt = np.array([6.0e5, 1.2e6]), np.array([1.8e6, 3.5e6])
    v = two_axle(suspension_damping=beta * ks, tyre_damping=beta * kt)
    w = 2 * np.pi * v.natural_frequencies()
    np.testing.assert_allclose(v.damping_ratios(), beta * w / 2, rtol=1e-8)


def test_undamped_vehicle_on_a_smooth_rigid_road_conserves_energy():
    v = three_axle(suspension_damping=[0.0] * 3, tyre_damping=[0.0] * 3)
    K, C = v.rigid_road_matrices()
    assert not C.any()
    M = np.diag(v.dof_mass)
    h = 1e-3
    z = np.array([0.02, 0.01, 0.0, -0.005, 0.003])
    zd = np.zeros(5)
    acc = np.linalg.solve(M, -K @ z)
    E0 = v.energy(z, zd)
    Keff = K + 4.0 / h**2 * M
    energies = []
    for _ in range(4000):  # Newmark average acceleration, written for the test
        rhs = M @ (4.0 / h**2 * z + 4.0 / h * zd + acc)
        z1 = np.linalg.solve(Keff, rhs)
        zd1 = 2.0 / h * (z1 - z) - zd
        acc = 4.0 / h**2 * (z1 - z) - 4.0 / h * zd - acc
        z, zd = z1, zd1
        energies.append(v.energy(z, zd))
    # the trapezoidal rule conserves the quadratic energy of a linear undamped system exactly
    np.testing.assert_allclose(energies, E0, rtol=1e-10)
    assert E0 > 0


def test_steady_pitch_moment_transfers_m_a_h_over_the_wheelbase():
    v = two_axle()
    a = -2.5  # braking
    K, _ = v.rigid_road_matrices()
    u = np.linalg.solve(K, v.known_forces(0.0, a))
    dF = -v.contact_stiffness * u[v.contact_dof]  # tyre load change, compression positive
    expected = v.total_mass * -a * 1.4 / 5.0
    np.testing.assert_allclose(dF, [expected, -expected], rtol=1e-10)
    assert v.pitch_moment(a)[1] < 0  # braking dives the nose


def test_load_sharing_tandem_equalises_its_axles():
    v = three_axle(axle_mass=[500.0, 850.0, 850.0], load_sharing=[(1, 2)])
    W = v.static_axle_loads
    assert W[1] == pytest.approx(W[2], rel=1e-12)
    # a statically determinate body on two supports: front axle and the tandem's mid-point
    L = 3.6 + 0.7
    front = 20000.0 * (L - 3.1) / L + 500.0
    assert W[0] == pytest.approx(GRAVITY * front, rel=1e-12)
    assert v.natural_frequencies().size == 5


def test_equilibrium_on_a_road_step_is_a_static_solution():
    v = three_axle()
    r = np.array([0.01, 0.0, -0.02])
    z = v.equilibrium_displacement(r)
    K, _ = v.rigid_road_matrices()
    f = np.zeros(v.n_dofs)
    f[v.contact_dof] = v.contact_stiffness * r  # tyres grounded on the displaced road
    np.testing.assert_allclose(K @ z, f, atol=1e-9)
    flat = v.equilibrium_displacement(np.full(3, 0.05))
    np.testing.assert_allclose(flat, [0.05, 0.0, 0.05, 0.05, 0.05], atol=1e-14)


# ------------------------------------------------------------------------------------------
# articulated: tractor + semitrailer joined at the fifth-wheel pin
# ------------------------------------------------------------------------------------------

TRACTOR = dict(m=4500.0, inertia=4600.0, cg=1.4, h=1.1)
TRAILER = dict(m=26000.0, inertia=160000.0, cg=7.0, h=1.9, pin=3.6, pin_h=1.25)
AXLES = dict(
    m=np.array([600.0, 1000.0, 800.0]),
    ks=np.array([4.0e5, 1.5e6, 1.9e6]),
    kt=np.array([1.75e6, 3.5e6, 3.5e6]),
    x=np.array([0.0, 3.9, 11.0]),
)


def articulated(**over):
    p = dict(
        body_mass=TRACTOR["m"],
        pitch_inertia=TRACTOR["inertia"],
        cg_position=TRACTOR["cg"],
        cg_height=TRACTOR["h"],
        axle_mass=AXLES["m"],
        suspension_stiffness=AXLES["ks"],
        suspension_damping=[1.0e4, 2.0e4, 2.0e4],
        tyre_stiffness=AXLES["kt"],
        tyre_damping=[3.0e3, 5.0e3, 5.0e3],
        axle_spacing=np.diff(AXLES["x"]),
        trailer={
            "mass": TRAILER["m"],
            "pitch_inertia": TRAILER["inertia"],
            "cg_position": TRAILER["cg"],
            "cg_height": TRAILER["h"],
            "pin_position": TRAILER["pin"],
            "pin_height": TRAILER["pin_h"],
            "first_axle": 2,
        },
    )
    p.update(over)
    return RigidBodyVehicle(**p)


def test_articulated_static_loads_by_free_bodies():
    v = articulated()
    x, g = AXLES["x"], GRAVITY
    # trailer: moments about the pin; the rest of its weight bears on the fifth wheel
    F3 = TRAILER["m"] * g * (TRAILER["cg"] - TRAILER["pin"]) / (x[2] - TRAILER["pin"])
    P = TRAILER["m"] * g - F3
    # tractor on its two axles under its weight and the pin load
    F2 = (TRACTOR["m"] * g * TRACTOR["cg"] + P * TRAILER["pin"]) / x[1]
    F1 = TRACTOR["m"] * g + P - F2
    np.testing.assert_allclose(
        v.static_axle_loads, np.array([F1, F2, F3]) + AXLES["m"] * g, rtol=1e-10
    )
    assert v.n_dofs == 6  # the pin removes the trailer's bounce
    assert v.dof_mass is None  # the mass matrix couples tractor and trailer


def test_articulated_modes_from_lagrange_in_independent_coordinates():
    v = articulated(suspension_damping=[0.0] * 3, tyre_damping=[0.0] * 3)
    x, ks, kt, ma = AXLES["x"], AXLES["ks"], AXLES["kt"], AXLES["m"]
    d1 = TRACTOR["cg"] - x[:2]
    d3 = TRAILER["cg"] - x[2]
    dp1, dp2 = TRACTOR["cg"] - TRAILER["pin"], TRAILER["cg"] - TRAILER["pin"]

    def z2(q):  # trailer CG bounce from the pin constraint
        return q[0] + dp1 * q[1] - dp2 * q[2]

    def V(q):
        za = q[3:]
        s = 0.5 * np.sum(ks[:2] * (q[0] + d1 * q[1] - za[:2]) ** 2)
        s += 0.5 * ks[2] * (z2(q) + d3 * q[2] - za[2]) ** 2
        return s + 0.5 * np.sum(kt * za**2)

    def T(qd):
        return 0.5 * (
            TRACTOR["m"] * qd[0] ** 2
            + TRACTOR["inertia"] * qd[1] ** 2
            + TRAILER["m"] * z2(qd) ** 2
            + TRAILER["inertia"] * qd[2] ** 2
            + np.sum(ma * qd[3:] ** 2)
        )

    K = hessian(V, 6)
    M = hessian(T, 6)
    w2 = np.sort(scipy.linalg.eigvals(K, M).real)
    np.testing.assert_allclose(v.natural_frequencies(), np.sqrt(w2) / (2 * np.pi), rtol=1e-7)
    # energy of the reduced system equals the hand-written one
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=6) * 0.01, rng.normal(size=6) * 0.1
    assert v.energy(q, qd) == pytest.approx(V(q) + T(qd), rel=1e-12)


def test_articulated_steady_braking_by_free_bodies():
    v = articulated()
    a = -3.0
    K, _ = v.rigid_road_matrices()
    u = np.linalg.solve(K, v.known_forces(0.0, a))
    dF = -v.contact_stiffness * u[v.contact_dof]
    x, m_ax = AXLES["x"], AXLES["m"]
    m1 = TRACTOR["m"] + m_ax[:2].sum()
    m2 = TRAILER["m"] + m_ax[2]
    h1, h2, hp = TRACTOR["h"], TRAILER["h"], TRAILER["pin_h"]
    Ft2 = a * v.static_axle_loads[2] / GRAVITY  # trailer brakes by its axle load
    # trailer about the pin (nose up positive): tyre forces at the road, inertia at its CG
    dF3 = (hp * Ft2 + (h2 - hp) * m2 * a) / (x[2] - TRAILER["pin"])
    # whole vehicle about the front tyre contact
    dF2 = (a * (h1 * m1 + h2 * m2) - x[2] * dF3) / x[1]
    dF1 = -dF2 - dF3
    np.testing.assert_allclose(dF, [dF1, dF2, dF3], rtol=1e-9)
    assert dF[0] > 0  # braking loads the steer axle


# ------------------------------------------------------------------------------------------
# configuration, presets, build_vehicle
# ------------------------------------------------------------------------------------------

RIGID = {
    "body": {"mass": 15000.0, "pitch_inertia": 40000.0, "cg_position": 3.0, "cg_height": 1.4},
    "axles": [
        {
            "axle_mass": 700.0,
            "suspension_stiffness": 4e5,
            "suspension_damping": 2e4,
            "tyre_stiffness": 1.75e6,
            "tyre_damping": 1e4,
        },
        {
            "axle_mass": 1100.0,
            "suspension_stiffness": 1e6,
            "suspension_damping": 4e4,
            "tyre_stiffness": 3.5e6,
            "tyre_damping": 1e4,
        },
    ],
    "axle_spacing": [5.0],
    "actuator": {"drive_time_constant": 0.6, "brake_time_constant": 0.45, "max_jerk": 5.0},
}


def with_(path, value):
    """A copy of RIGID with the key at dotted ``path`` set to ``value``."""
    cfg = copy.deepcopy(RIGID)
    *head, last = path.split(".")
    node = cfg
    for key in head:
        node = node[int(key)] if key.isdigit() else node[key]
    node[int(last) if last.isdigit() else last] = value
    return cfg


def test_build_vehicle_of_a_body_table_is_rigid():
    v = build_vehicle(RIGID)
    assert isinstance(v, RigidBodyVehicle)
    f = v.natural_frequencies()
    assert np.all(np.diff(f) > 0) and f.size == 4
    L, a = 5.0, 3.0
    np.testing.assert_allclose(
        v.static_axle_loads, GRAVITY * np.array([15000 * (L - a) / L + 700, 15000 * a / L + 1100])
    )
    act = v.actuator()
    assert act.brake_time_constant == 0.45 and act.mass == pytest.approx(16800.0)
    assert isinstance(
        build_vehicle("foton-dumper"), IndependentAxleVehicle
    )  # independent axles unchanged


@pytest.mark.parametrize(
    "path, value, key",
    [
        ("body.pitch_inertia", -1.0, "vehicle.body.pitch_inertia"),
        ("body.cg_position", 5.5, "vehicle.body.cg_position"),
        ("body.cg_position", 0.0, "vehicle.body.cg_position"),
        ("actuator.brake_time_constant", 0.0, "vehicle.actuator.brake_time_constant"),
        ("actuator.drive_time_constant", -0.2, "vehicle.actuator.drive_time_constant"),
        ("body.mass", float("nan"), "vehicle.body.mass"),
        ("body.cg_height", float("nan"), "vehicle.body.cg_height"),
        ("axles.1.tyre_stiffness", float("nan"), "vehicle.axles[1].tyre_stiffness"),
        ("axles.0.suspension_damping", float("nan"), "vehicle.axles[0].suspension_damping"),
        ("axle_spacing.0", float("nan"), "vehicle.axle_spacing[0]"),
        ("actuator.max_jerk", float("nan"), "vehicle.actuator.max_jerk"),
        ("axles.0.axle_mass", 0.0, "vehicle.axles[0].axle_mass"),
    ],
)
def test_bad_rigid_vehicle_input_names_the_key(path, value, key):
    with pytest.raises(ConfigError, match=re.escape(key)):
        build_vehicle(with_(path, value))


def test_body_mass_on_an_axle_of_a_rigid_vehicle_is_refused():
    with pytest.raises(ConfigError, match=re.escape("vehicle.axles[1].body_mass")):
        build_vehicle(with_("axles.1.body_mass", 8000.0))


def test_bad_trailer_and_load_sharing():
    hs = vehicle_preset("hs20-44")
    bad_pin = copy.deepcopy(hs)
    bad_pin["trailer"]["pin_position"] = 9.0
    with pytest.raises(ConfigError, match=re.escape("vehicle.trailer.pin_position")):
        build_vehicle(bad_pin)
    bad_group = copy.deepcopy(vehicle_preset("foton-dumper-rigid"))
    bad_group["load_sharing"] = [[0, 2]]
    with pytest.raises(ConfigError, match=re.escape("vehicle.load_sharing[0]")):
        build_vehicle(bad_group)


def test_foton_dumper_rigid_keeps_the_paper_truck_loads_and_damps_its_body():
    v = build_vehicle("foton-dumper-rigid")
    paper = build_vehicle("foton-dumper")
    np.testing.assert_allclose(v.static_axle_loads, paper.static_axle_loads, rtol=1e-12)
    assert v.total_mass == pytest.approx(paper.total_mass)
    zeta = v.damping_ratios()[:2]  # body bounce and pitch
    assert np.all((zeta > 0.1) & (zeta < 0.3))
    assert np.all(paper_body_damping() < 0.02)


def paper_body_damping():
    """Damping ratios of the paper truck's body modes (independent axles), for contrast."""
    v = build_vehicle("foton-dumper")
    K, C = v.rigid_road_matrices()
    n = v.n_dofs
    A = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-K / v.dof_mass[:, None], -C / v.dof_mass[:, None]]]
    )
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))][:3]  # the three body modes (about 2 Hz)
    return -lam.real / np.abs(lam)


@pytest.mark.parametrize(
    "name", ["foton-dumper-rigid", "two-axle-truck", "hs20-44", "five-axle-semitrailer"]
)
def test_library_presets_build(name):
    v = build_vehicle(name)
    assert isinstance(v, RigidBodyVehicle)
    assert v.static_axle_loads.sum() == pytest.approx(GRAVITY * v.total_mass, rel=1e-12)
    assert np.all(v.static_axle_loads > 0)
    assert v.natural_frequencies()[0] > 0.5


@pytest.mark.parametrize(
    "name", ["foton-dumper-rigid", "two-axle-truck", "hs20-44", "five-axle-semitrailer"]
)
def test_independent_axle_table_keeps_the_axles_and_the_weight(name):
    rigid = build_vehicle(name)
    table = rigid.independent_axle_table()
    twin = build_vehicle(table)
    assert isinstance(twin, IndependentAxleVehicle) and twin.n_axles == rigid.n_axles
    # the twin loads each axle as the rigid body does, and so weighs what it weighs: vertical
    # equilibrium of the rigid vehicle (its static tyre loads sum to its weight)
    np.testing.assert_allclose(twin.static_axle_loads, rigid.static_axle_loads, rtol=1e-12)
    assert twin.static_axle_loads.sum() == pytest.approx(GRAVITY * rigid.total_mass, rel=1e-12)
    np.testing.assert_allclose(twin.axle_offsets, rigid.axle_offsets, rtol=0, atol=1e-12)
    preset_axles = vehicle_preset(name)["axles"]
    for axle, given in zip(table["axles"], preset_axles, strict=True):
        for key in ("axle_mass", "suspension_stiffness", "suspension_damping"):
            assert axle[key] == given[key]
        assert (axle["tyre_stiffness"], axle["tyre_damping"]) == (
            given["tyre_stiffness"],
            given["tyre_damping"],
        )
