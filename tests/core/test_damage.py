"""Damaged zones of the deck (``bridge.damage``, docs/model.md §11) against independent solutions.

The references are written here from the textbook equations and share no code with vbi_env:

- natural frequencies of a piecewise-uniform Euler-Bernoulli beam by the transfer-matrix
  method: the field matrix of each uniform piece from the Krylov-Duncan functions, chained over
  the pieces, and the determinant of the simply supported boundary conditions root-found in
  the frequency;
- static deflections by the unit-load method, delta(x0) = int M_P m_1 / EI dx over the
  piecewise EI (both moment diagrams of the statically determinate beam are linear between
  breaks, so Simpson's rule on each piece is exact).

SI units: m, N, N m, Pa, kg/m, Hz.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import vbi_env
from vbi_env import ConfigError, build_bridge
from vbi_env.config import BridgeConfig, config_to_dict

L, E, I, RHO, A = 20.0, 3.0e10, 0.5, 2500.0, 1.0  # noqa: E741
SEC = {"youngs_modulus": E, "density": RHO, "area": A, "second_moment": I}


def spans_beam(damage, element_length=0.5, **extra):
    """A simply supported 20 m beam in the shorthand (``spans``) form."""
    return {
        "spans": [L],
        **SEC,
        "element_length": element_length,
        "damping": {"ratio": 0.0},
        "damage": damage,
        **extra,
    }


#: A 12 m and an 8 m segment of different sections, pinned at 0 and 20 m (the general form).
SEG_B = {"length": 8.0, "youngs_modulus": E, "density": RHO, "area": 0.8, "second_moment": 0.35}


def segments_beam(damage, element_length=0.5):
    """The two-segment simply supported beam in the general (``segments``) form."""
    return {
        "segments": [{"length": 12.0, **SEC}, SEG_B],
        "supports": [0.0, L],
        "element_length": element_length,
        "damping": {"ratio": 0.0},
        "damage": damage,
    }


# ------------------------------------------------------------------------------------------
# the independent references
# ------------------------------------------------------------------------------------------


def pieces(sections, zones):
    """Uniform pieces (start, end, EI, m) of a beam of ``sections`` (length, EI, m) under
    damaged ``zones`` (start, end, r, mass_change): the zones scale what lies under them."""
    cuts = [0.0]
    for length, _, _ in sections:
        cuts.append(cuts[-1] + length)
    ends = list(cuts)
    for a, b, _, _ in zones:
        ends.extend([a, b])
    ends = sorted(set(round(x, 12) for x in ends))
    out = []
    for a, b in itertools.pairwise(ends):
        mid = 0.5 * (a + b)
        k = min(np.searchsorted(cuts, mid, side="right") - 1, len(sections) - 1)
        _, ei, m = sections[k]
        for za, zb, r, dm in zones:
            if za < mid < zb:
                ei, m = ei * (1 - r), m * (1 + dm)
        out.append((a, b, ei, m))
    return out


def field_matrix(length, ei, m, omega):
    """Transfer matrix of a uniform Euler-Bernoulli piece at circular frequency omega (rad/s).

    State [w, w', M = EI w'', V = EI w''']; with beta^4 = m omega^2 / EI and the Krylov-Duncan
    functions S, T, U, V of beta x (S' = beta V, T' = beta S, U' = beta T, V' = beta U).
    """
    beta = (m * omega**2 / ei) ** 0.25
    z = beta * length
    S = 0.5 * (math.cosh(z) + math.cos(z))
    T = 0.5 * (math.sinh(z) + math.sin(z))
    U = 0.5 * (math.cosh(z) - math.cos(z))
    V = 0.5 * (math.sinh(z) - math.sin(z))
    b, k = beta, ei
    return np.array(
        [
            [S, T / b, U / (k * b**2), V / (k * b**3)],
            [b * V, S, T / (k * b), U / (k * b**2)],
            [k * b**2 * U, k * b * V, S, T / b],
            [k * b**3 * T, k * b**2 * U, b * V, S],
        ]
    )


def pinned_determinant(parts, omega):
    """Determinant of w(L) = M(L) = 0 for the state [0, theta0, 0, V0] at x = 0."""
    t = np.eye(4)
    for a, b, ei, m in parts:
        t = field_matrix(b - a, ei, m, omega) @ t
    return t[0, 1] * t[2, 3] - t[0, 3] * t[2, 1]


def tmm_frequencies(parts, n, f_max):
    """The first n natural frequencies (Hz) below f_max: sign changes of the determinant on a
    fine grid, each polished by Brent's method."""
    grid = np.linspace(0.05, f_max, 6000) * 2 * np.pi
    d = np.array([pinned_determinant(parts, w) for w in grid])
    roots = []
    for i in np.nonzero(np.sign(d[:-1]) != np.sign(d[1:]))[0]:
        w = brentq(lambda w: pinned_determinant(parts, w), grid[i], grid[i + 1], xtol=1e-13)
        roots.append(w / (2 * np.pi))
    assert len(roots) >= n, roots
    return np.array(roots[:n])


def unit_load_deflection(parts, a, x0, P=1.0):
    """Deflection (m, downward) at x0 of a simply supported beam under P (N) at a (unit-load
    method; the beam spans the pieces)."""
    length = parts[-1][1]

    def moment(x, at):  # bending moment (sagging) at x of a unit load at ``at``
        return np.where(x <= at, x * (length - at) / length, at * (length - x) / length)

    total = 0.0
    for lo, hi, ei, _ in parts:
        cuts = sorted({lo, hi, *(c for c in (a, x0) if lo < c < hi)})
        for s, e in itertools.pairwise(cuts):
            xs = np.array([s, 0.5 * (s + e), e])
            f = P * moment(xs, a) * moment(xs, x0) / ei
            total += (e - s) / 6 * (f[0] + 4 * f[1] + f[2])
    return total


SPANS_ZONES = [{"position": 6.3, "length": 2.4, "stiffness_reduction": 0.4, "mass_change": 0.15}]
#: a zone over the joint of the two segments at 12 m (and lighter), and a second zone
SEGMENT_ZONES = [
    {"position": 12.5, "length": 3.0, "stiffness_reduction": 0.25, "mass_change": -0.1},
    {"position": 17.0, "length": 1.0, "stiffness_reduction": 0.6},
]
PRESET_ZONES = [{"position": 11.175, "length": 1.6, "stiffness_reduction": 0.3}]


def _zones(damage):
    return [
        (
            z["position"] - z["length"] / 2,
            z["position"] + z["length"] / 2,
            z["stiffness_reduction"],
            z.get("mass_change", 0.0),
        )
        for z in damage
    ]


#: name -> (config at an element length, the sections (length, EI, m), the zones)
CASES = {
    "spans": (lambda h: spans_beam(SPANS_ZONES, h), [(L, E * I, RHO * A)], SPANS_ZONES),
    "segments-straddle": (
        lambda h: segments_beam(SEGMENT_ZONES, h),
        [(12.0, E * I, RHO * A), (8.0, E * 0.35, RHO * 0.8)],
        SEGMENT_ZONES,
    ),
    "preset": (
        lambda h: {"preset": "simply-supported", "damage": PRESET_ZONES, "element_length": h},
        [(22.35, 36e9 * 0.097, 2500.0 * 0.723)],
        PRESET_ZONES,
    ),
}


def _f_max(parts):
    """1.3 x an upper bound of the 5th frequency: that of a uniform beam of the largest EI and
    the smallest mass per length of the pieces (Courant's min-max principle)."""
    length = parts[-1][1]
    c = math.sqrt(max(p[2] for p in parts) / min(p[3] for p in parts))
    return 1.3 * (5 * math.pi / length) ** 2 * c / (2 * math.pi)


# ------------------------------------------------------------------------------------------
# (a) frequencies against the transfer-matrix solution, with mesh convergence
# ------------------------------------------------------------------------------------------


def test_the_transfer_matrix_reference_gives_the_textbook_uniform_beam():
    """The reference itself: the uniform simply supported beam's (n pi / L)^2 sqrt(EI / m)."""
    parts = pieces([(L, E * I, RHO * A)], [])
    exact = [(n * math.pi / L) ** 2 * math.sqrt(E * I / (RHO * A)) / (2 * math.pi) for n in (1, 2)]
    split = pieces([(7.0, E * I, RHO * A), (13.0, E * I, RHO * A)], [])  # chaining two pieces
    for p in (parts, split):
        np.testing.assert_allclose(tmm_frequencies(p, 2, 1.3 * exact[1]), exact, rtol=1e-11)


@pytest.mark.parametrize("case", list(CASES))
def test_damaged_frequencies_match_the_transfer_matrix_solution(case):
    make, sections, zones = CASES[case]
    parts = pieces(sections, _zones(zones))
    exact = tmm_frequencies(parts, 5, _f_max(parts))
    errors = []
    for h in (2.0, 1.0, 0.5, 0.25):
        f = build_bridge(make(h)).natural_frequencies(5)
        errors.append(np.max(np.abs(f / exact - 1)))
    # Hermite elements converge as h^4 in frequency: about 16 per halving of the elements
    assert errors[0] > errors[1] > errors[2] > errors[3]
    assert errors[1] / errors[2] > 10 and errors[2] / errors[3] > 10
    assert errors[2] < 1e-4  # the default 0.5 m mesh
    assert errors[3] < 5e-6
    # the damage is resolved: it moves the frequencies by far more than the mesh error
    healthy = tmm_frequencies(pieces(sections, []), 5, _f_max(parts))
    assert np.max(np.abs(healthy / exact - 1)) > 1e-2


# ------------------------------------------------------------------------------------------
# (b) static deflection against the unit-load method
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("a_fraction", [0.31, 0.5, 0.62])
def test_static_deflection_matches_the_unit_load_method(case, a_fraction):
    make, sections, zones = CASES[case]
    parts = pieces(sections, _zones(zones))
    b = build_bridge(make(0.5))
    length = parts[-1][1]
    a, P = a_fraction * length, 1.0e5
    nodes = b.nodes[1:-1]
    got = b.static_deflection([a], [P], nodes)
    exact = np.array([unit_load_deflection(parts, a, x, P) for x in nodes])
    # Hermite elements give exact nodal deflections (the beam solution is cubic between
    # breaks and loads): agreement to rounding
    np.testing.assert_allclose(got, exact, rtol=1e-9, atol=1e-12 * exact.max())
    # a statically determinate beam: the damage changes the deflection, not the moment
    mid = b.nodes[np.argmin(np.abs(b.nodes - length / 2))]
    moment = P * min(a, mid) * (length - max(a, mid)) / length
    assert b.static_bending_moment([a], [P], mid) == pytest.approx(moment, rel=1e-9)


def test_damage_increases_the_static_deflection_by_the_unit_load_amount():
    """A midspan zone (EI x 0.7 over 2 m) under a midspan load, against the closed form:
    delta = P L^3 / (48 EI) + P / EI (1 / (1 - r) - 1) int_zone (x / 2)^2 dx, x from the
    nearer support."""
    r, P = 0.3, 1.0e5
    zone = [{"position": 10.0, "length": 2.0, "stiffness_reduction": r}]
    b = build_bridge(spans_beam(zone, 0.25))
    extra = (1 / (1 - r) - 1) * P / (E * I) * 2 * ((10.0**3 - 9.0**3) / 3) / 4
    exact = P * L**3 / (48 * E * I) + extra
    assert b.static_deflection([10.0], [P], 10.0) == pytest.approx(exact, rel=1e-10)


# ------------------------------------------------------------------------------------------
# (c) no damage, or a zone that changes nothing: the undamaged matrices, bit for bit
# ------------------------------------------------------------------------------------------


def _same_matrices(a, b):
    assert np.array_equal(a.nodes, b.nodes)
    assert np.array_equal(a.mass_matrix, b.mass_matrix)
    assert np.array_equal(a.stiffness_matrix, b.stiffness_matrix)
    assert np.array_equal(a.damping_matrix, b.damping_matrix)


@pytest.mark.parametrize("preset", ["simply-supported", "nguyen-tri-phuong"])
def test_no_damage_and_zero_damage_give_the_undamaged_matrices_bit_for_bit(preset):
    healthy = build_bridge(preset)
    zero = {"position": 7.13, "length": 1.7, "stiffness_reduction": 0.0, "mass_change": 0.0}
    for damage in ([], None, [zero], [zero, {**zero, "position": 12.0}]):
        _same_matrices(build_bridge({"preset": preset, "damage": damage}), healthy)
    general = segments_beam([])
    _same_matrices(build_bridge({**general, "damage": [zero]}), build_bridge(general))


def test_damage_changes_only_the_elements_inside_the_zone():
    """Zone edges on nodes the undamaged mesh has: the same mesh; K changes by -r times the
    zone's elements' own stiffness, M by mass_change times their mass."""
    healthy = build_bridge(spans_beam([]))
    zone = {"position": 6.0, "length": 2.0, "stiffness_reduction": 0.35, "mass_change": 0.2}
    damaged = build_bridge(spans_beam([zone]))
    assert np.array_equal(damaged.nodes, healthy.nodes)
    inside = (damaged.nodes[:-1] >= 5.0 - 1e-12) & (damaged.nodes[1:] <= 7.0 + 1e-12)
    assert np.array_equal(damaged.element_zone >= 0, inside) and inside.sum() == 4
    np.testing.assert_allclose(damaged.element_ei[inside], 0.65 * E * I, rtol=1e-15)
    np.testing.assert_array_equal(damaged.element_ei[~inside], healthy.element_ei[~inside])
    np.testing.assert_allclose(damaged.element_mass[inside], 1.2 * RHO * A, rtol=1e-15)
    dofs = np.unique(damaged.element_dofs[inside])
    free = np.isin(damaged.free_dofs, dofs)
    dk = damaged.stiffness_matrix - healthy.stiffness_matrix
    assert np.all(dk[~free] == 0.0) and np.all(dk[:, ~free] == 0.0)
    # the zone's own stiffness: the difference is -r times it
    zone_only = build_bridge(spans_beam([{**zone, "stiffness_reduction": 0.5, "mass_change": 0}]))
    k_zone = 2 * (healthy.stiffness_matrix - zone_only.stiffness_matrix)
    np.testing.assert_allclose(dk, -0.35 * k_zone, atol=1e-6 * np.abs(k_zone).max())
    # and the zone's own mass: the difference is mass_change times it
    twice = build_bridge(spans_beam([{**zone, "stiffness_reduction": 0.0, "mass_change": 1.0}]))
    m_zone = twice.mass_matrix - healthy.mass_matrix
    dm = damaged.mass_matrix - healthy.mass_matrix
    np.testing.assert_allclose(dm, 0.2 * m_zone, atol=1e-9 * np.abs(m_zone).max())
    assert np.all(dm[~free] == 0.0)


# ------------------------------------------------------------------------------------------
# (d) location: symmetric damage keeps symmetric modes; midspan damage lowers mode 1 most
# ------------------------------------------------------------------------------------------


def _zone(position, r=0.3, length=2.0):
    return {"position": position, "length": length, "stiffness_reduction": r}


def test_symmetric_damage_keeps_symmetric_and_antisymmetric_modes():
    b = build_bridge(spans_beam([_zone(5.0), _zone(15.0), _zone(10.0, 0.5, 1.0)]))
    x = np.linspace(0.0, L / 2, 41)
    _, phi = b.modes(5)
    left = b.field_rows(x, "displacement") @ phi
    right = b.field_rows(L - x, "displacement") @ phi
    for n in range(5):
        parity = 1.0 if n % 2 == 0 else -1.0  # mode 1 symmetric, mode 2 antisymmetric, ...
        scale = np.abs(left[:, n]).max()
        np.testing.assert_allclose(right[:, n], parity * left[:, n], atol=1e-9 * scale)
    # an off-centre zone breaks the symmetry of mode 1
    off = build_bridge(spans_beam([_zone(5.0)]))
    phi1 = off.field_rows(x, "displacement") @ off.modes(1)[1][:, 0]
    phi1_r = off.field_rows(L - x, "displacement") @ off.modes(1)[1][:, 0]
    assert np.abs(phi1 - phi1_r).max() > 1e-3 * np.abs(phi1).max()


def test_damage_lowers_each_mode_where_it_bends_most():
    healthy = build_bridge(spans_beam([])).natural_frequencies(2)
    drop = {
        x: 1 - build_bridge(spans_beam([_zone(x)])).natural_frequencies(2) / healthy
        for x in (2.0, 5.0, 10.0)
    }
    assert np.all(drop[2.0] > 0) and np.all(drop[10.0] > 0)
    # mode 1 bends most at midspan: damage there lowers it most, near a support least
    assert drop[10.0][0] > drop[5.0][0] > drop[2.0][0]
    # mode 2 has no curvature at midspan and the most at the quarter points
    assert drop[5.0][1] > drop[10.0][1] and drop[5.0][1] > drop[2.0][1]
    # more damage, a lower frequency; a heavier zone, a lower frequency
    f = [build_bridge(spans_beam([_zone(10.0, r)])).natural_frequencies(1)[0] for r in (0.2, 0.5)]
    assert f[1] < f[0] < healthy[0]
    heavy = {**_zone(10.0, 0.0), "mass_change": 0.5}
    assert build_bridge(spans_beam([heavy])).natural_frequencies(1)[0] < healthy[0]


# ------------------------------------------------------------------------------------------
# (e) bad input: ConfigError naming the zone, before any computation
# ------------------------------------------------------------------------------------------

GOOD = {"position": 5.0, "length": 2.0, "stiffness_reduction": 0.3}


@pytest.mark.parametrize(
    ("damage", "field", "allowed"),
    [
        ([GOOD, {**GOOD, "position": 12.0, "stiffness_reduction": 1.2}], None, None),
        ([{**GOOD, "stiffness_reduction": 1.0}], "bridge.damage[0].stiffness_reduction", "< 1"),
        ([{**GOOD, "stiffness_reduction": -0.1}], "bridge.damage[0].stiffness_reduction", ">= 0"),
        ([{**GOOD, "stiffness_reduction": math.nan}], "bridge.damage[0].stiffness_reduction", ""),
        ([{**GOOD, "stiffness_reduction": "0.3"}], "bridge.damage[0].stiffness_reduction", "real"),
        ([{**GOOD, "stiffness_reduction": True}], "bridge.damage[0].stiffness_reduction", "real"),
        ([{**GOOD, "mass_change": -1.0}], "bridge.damage[0].mass_change", "> -1"),
        ([{**GOOD, "mass_change": 1e3}], "bridge.damage[0].mass_change", "<= 100"),
        ([{**GOOD, "length": 0.0}], "bridge.damage[0].length", ">= 0.001"),
        ([{**GOOD, "length": -2.0}], "bridge.damage[0].length", ""),
        ([{**GOOD, "position": -1.0}], "bridge.damage[0].position", ">= 0"),
        ([{**GOOD, "position": math.inf}], "bridge.damage[0].position", "finite"),
        ([{"length": 2.0, "stiffness_reduction": 0.3}], "bridge.damage[0]", "position"),
        ([{"position": 5.0, "stiffness_reduction": 0.3}], "bridge.damage[0]", "length"),
        ([{"position": 5.0, "length": 2.0}], "bridge.damage[0]", "stiffness_reduction"),
        ([{**GOOD, "stiffnes_reduction": 0.3}], "bridge.damage[0]", "did you mean"),
        ([GOOD, {**GOOD, "position": 9.0, "crack_width": 1e-3}], "bridge.damage[1]", ""),
        ([3.0], "bridge.damage[0]", "mapping"),
        (GOOD, "bridge.damage", "a list"),
        ("crack", "bridge.damage", "a list"),
    ],
    ids=lambda v: str(v)[:40],
)
def test_bad_zone_values_are_refused_naming_the_key(damage, field, allowed):
    for cfg in (spans_beam(damage), segments_beam(damage), {"preset": "nguyen-tri-phuong"}):
        cfg = {**cfg, "damage": damage}
        with pytest.raises(ConfigError) as info:
            BridgeConfig.coerce(cfg)  # the config alone: no FE model is built
        msg = str(info.value)
        if field is None:  # the wording the issue asks for
            assert msg == (
                "bridge.damage[1].stiffness_reduction = 1.2 is not allowed: must be >= 0 and < 1"
            )
            continue
        assert field in msg and ("is not allowed:" in msg or "unknown key" in msg), msg
        assert allowed in msg, msg


def test_overlapping_zones_are_refused_naming_both():
    damage = [GOOD, _zone(15.0), {**GOOD, "position": 6.5, "stiffness_reduction": 0.1}]
    for cfg in (spans_beam(damage), segments_beam(damage)):
        with pytest.raises(ConfigError) as info:
            BridgeConfig.coerce(cfg)
        msg = str(info.value)
        assert msg.startswith("bridge.damage[2] = ") and "bridge.damage[0]" in msg, msg
        assert "[5.5, 7.5] m overlaps" in msg and "[4, 6] m" in msg, msg
    # touching zones are allowed, and share the node at their common edge
    b = build_bridge(spans_beam([GOOD, {**GOOD, "position": 7.0, "stiffness_reduction": 0.1}]))
    assert np.sum(np.isclose(b.nodes, 6.0, atol=1e-9)) == 1


def test_a_zone_off_the_deck_is_refused_naming_its_extent_and_the_deck_length():
    for cfg, length in (
        (spans_beam([_zone(19.5)]), "20"),
        (segments_beam([_zone(0.5)]), "20"),
        ({"preset": "nguyen-tri-phuong", "damage": [_zone(45.5)]}, "46.1"),
    ):
        with pytest.raises(ConfigError) as info:
            BridgeConfig.coerce(cfg)
        msg = str(info.value)
        assert msg.startswith("bridge.damage[0] = "), msg
        assert f"must lie on the deck, [0, {length}] m" in msg, msg
    assert "spans [18.5, 20.5] m" in _message(spans_beam([_zone(19.5)]))
    # on the deck to rounding: accepted, the edges on the deck ends
    b = build_bridge(spans_beam([_zone(1.0 - 1e-12), _zone(19.0 + 1e-12)]))
    assert b.nodes[0] == 0.0 and b.nodes[-1] == L and b.element_length.min() > 0.2


def _message(cfg):
    with pytest.raises(ConfigError) as info:
        build_bridge(cfg)
    return str(info.value)


def test_a_zone_edge_too_close_to_a_break_is_refused_as_a_sliver():
    """The mesh's sliver rule (breaks closer than 1 % of element_length) covers zone edges."""
    msg = _message(spans_beam([{**GOOD, "position": 1.002}]))
    assert msg.startswith("bridge.damage[0] = ") and "edge at 0.002 m" in msg, msg
    assert "a segment end/support at 0 m" in msg and "element_length" in msg, msg
    msg = _message(segments_beam([{**GOOD, "position": 11.0 - 0.001}]))  # by the 12 m end
    assert msg.startswith("bridge.damage[0] = ") and "11.999 m" in msg, msg
    msg = _message(spans_beam([GOOD, {**GOOD, "position": 7.003}]))
    assert "bridge.damage[1]'s edge at 6.003 m" in msg or "bridge.damage[0]'s edge" in msg, msg
    # shorter elements, or an edge on the break, are accepted
    build_bridge(spans_beam([{**GOOD, "position": 1.002}], element_length=0.1))
    build_bridge(segments_beam([{**GOOD, "position": 11.0}]))


def test_damage_round_trips_through_plain_dicts():
    cfg = BridgeConfig.coerce(segments_beam(SEGMENT_ZONES))
    plain = config_to_dict(cfg)
    assert plain["damage"][1] == {**SEGMENT_ZONES[1], "mass_change": 0.0}
    assert BridgeConfig.coerce(plain) == cfg
    assert BridgeConfig.coerce({"preset": "simply-supported"}).damage == ()


def test_an_undamaged_config_keeps_its_plain_form_and_hash():
    """No ``damage`` key in the plain form of an undamaged bridge (``omit_default``): the
    canonical JSON, and so the config hashes of the published benchmark tables, stay as they
    were before the key existed; the plain form still round-trips."""
    undamaged = BridgeConfig.coerce({"preset": "simply-supported"})
    plain = config_to_dict(undamaged)
    assert "damage" not in plain and BridgeConfig.coerce(plain) == undamaged
    assert "damage" in config_to_dict(BridgeConfig.coerce(segments_beam(SEGMENT_ZONES)))


# ------------------------------------------------------------------------------------------
# (f) a crossing over a damaged bridge
# ------------------------------------------------------------------------------------------


def test_a_crossing_over_a_damaged_bridge_deflects_more():
    zone = [{"position": 11.175, "length": 4.0, "stiffness_reduction": 0.4}]
    damaged_cfg = {"preset": "simply-supported", "damage": zone}
    runs = {
        name: vbi_env.simulate(cfg, speed=20.0, record=())
        for name, cfg in (("healthy", "simply-supported"), ("damaged", damaged_cfg))
    }
    healthy, damaged = runs["healthy"], runs["damaged"]
    assert np.all(np.isfinite(damaged.daf_all))
    # the static reference R_S and the dynamic peak at midspan both grow
    assert damaged.max_static_deflection[0, 0] > 1.05 * healthy.max_static_deflection[0, 0]
    assert damaged.max_dynamic_deflection[0, 0] > 1.05 * healthy.max_dynamic_deflection[0, 0]
    assert abs(damaged.daf[0] - healthy.daf[0]) > 1e-5
    # R_S against the unit-load method: the FOTON dumper's axles (0, 3.8, 5.15 m behind the
    # front one) at each step, the largest midspan deflection
    parts = pieces([(22.35, 36e9 * 0.097, 2500.0 * 0.723)], _zones(zone))
    loads = damaged.static_axle_loads
    front = 20.0 * damaged.time
    worst = 0.0
    for p in front:
        xs = p - np.array([0.0, 3.8, 5.15])
        on = (xs >= 0.0) & (xs <= 22.35)
        static = [
            unit_load_deflection(parts, x, 11.175, w)
            for x, w in zip(xs[on], loads[on], strict=True)
        ]
        worst = max(worst, sum(static))
    assert damaged.max_static_deflection[0, 0] == pytest.approx(worst, rel=1e-9)
