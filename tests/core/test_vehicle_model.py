"""The one vehicle interface of the core (vbi_env.core.vehicle_model).

Every vehicle kind is a ``VehicleModel``; the independent-axle truck is its block-diagonal
case: its lumped maps are the coupled maps of its diagonal mass matrix and body-selection
map to rounding; a traffic stacks its members' maps; and the coupled model, its integrators
and responses and the kernel's packing hold no branch on the vehicle kind.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from vbi_env.config import ConfigError
from vbi_env.core import vehicle_model
from vbi_env.core.traffic import TrafficVehicle
from vbi_env.core.vehicle import build_vehicle
from vbi_env.core.vehicle_model import CoupledMaps, LumpedMaps, VehicleModel, stack_maps

CORE = Path(vehicle_model.__file__).parent
KINDS = ["foton-dumper", "yang-yau-sprung-mass", "two-axle-truck", "hs20-44"]


@pytest.mark.parametrize("name", KINDS)
def test_every_kind_is_a_vehicle_model(name):
    v = build_vehicle(name)
    assert isinstance(v, VehicleModel)
    n, nv = v.n_axles, v.n_dofs
    assert v.maps.mass_matrix.shape == (nv, nv)
    assert v.maps.body_point_map.shape == (n, nv)
    assert v.equilibrium_map.shape == (nv, n)
    assert v.acceleration_forces().shape == (nv,)
    fv = v.known_dof_forces(np.zeros((2, 3)), np.full((2, 3), -1.5), (2, 3))
    assert fv.shape == (2, 3, nv)
    assert np.array_equal(v.known_dof_forces(np.zeros(4), None, (4,)), np.zeros((4, nv)))
    # the known forces are linear in the acceleration (no engine here)
    np.testing.assert_allclose(fv[0, 0], -1.5 * v.acceleration_forces(), rtol=1e-14, atol=0)
    # on a flat road of unit elevation the vehicle rises by 1 m, no pitch
    z = v.equilibrium_displacement(np.ones((1, n)))
    np.testing.assert_allclose(v.maps.body_points(z), np.ones((1, n)), rtol=1e-12)


def test_the_independent_axle_truck_is_the_block_diagonal_case():
    """Lumped maps = the coupled maps of the same (diagonal) mass, to rounding."""
    v = build_vehicle("foton-dumper")
    assert isinstance(v.maps, LumpedMaps)
    assert v.axle_dofs.shape == (v.n_axles, 2)
    coupled = CoupledMaps(v.maps.mass_matrix, v.maps.body_point_map)
    K, C, cd = v.stiffness, v.damping, v.contact_dof
    for a, b in [
        *zip(v.maps.first_order_rows(K, C), coupled.first_order_rows(K, C), strict=True),
        *zip(
            v.maps.body_acceleration_maps(K, C, cd),
            coupled.body_acceleration_maps(K, C, cd),
            strict=True,
        ),
    ]:
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14 * np.abs(b).max())
    f = np.random.default_rng(0).normal(size=(3, v.n_dofs))
    np.testing.assert_allclose(v.maps.accelerations(f), coupled.accelerations(f), rtol=1e-14)
    assert np.array_equal(v.maps.body_points(f), coupled.body_points(f))
    # the block-diagonal structure: each axle's DOFs couple only among themselves
    owner = np.empty(v.n_dofs, dtype=int)
    for i, (b, c) in enumerate(v.axle_dofs):
        owner[[b, c]] = i
    assert np.all((K != 0) <= (owner[:, None] == owner[None, :]))


def test_rigid_bodies_have_coupled_maps_and_no_axle_blocks():
    for name in ("two-axle-truck", "hs20-44"):
        v = build_vehicle(name)
        assert isinstance(v.maps, CoupledMaps) and v.axle_dofs is None
        with pytest.raises(ConfigError, match="logic-control"):
            v.logic_control_state(0, np.zeros(1))


def test_a_traffic_stacks_its_members_maps():
    ind = [build_vehicle("foton-dumper"), build_vehicle("yang-yau-sprung-mass")]
    mixed = [build_vehicle("foton-dumper"), build_vehicle("hs20-44")]
    for members, kind in ((ind, LumpedMaps), (mixed, CoupledMaps)):
        t = TrafficVehicle(members, config=type("Cfg", (), {"name": "t"})())
        assert type(t.maps) is kind and t.axle_dofs is None
        for g, m in enumerate(members):
            d, a = t.dof_slices[g], t.axle_slices[g]
            assert np.array_equal(t.maps.mass_matrix[d, d], m.maps.mass_matrix)
            assert np.array_equal(t.maps.body_point_map[a, d], m.maps.body_point_map)
        # each member's known forces from its own acceleration
        acc = np.array([[-2.0, 0.5]])
        fv = t.known_dof_forces(np.zeros(1), acc, (1,))
        for g, m in enumerate(members):
            want = m.known_dof_forces(np.zeros(1), acc[:, g], (1,))
            assert np.array_equal(fv[:, t.dof_slices[g]], want)
    one = stack_maps([ind[1].maps], [slice(0, 1)], [slice(0, 1)])
    assert isinstance(one, LumpedMaps) and np.array_equal(one.dof_mass, ind[1].maps.dof_mass)


#: the core's modules that see the vehicle only through its interface
THROUGH_THE_INTERFACE = [
    "model.py",
    "integrators.py",
    "response.py",
    "simulate.py",
    "kernel_pack.py",
    "kernels.py",
    "traffic.py",
]


@pytest.mark.parametrize("module", THROUGH_THE_INTERFACE)
def test_no_branch_on_the_vehicle_kind(module):
    """No ``if ... rigid`` and no read of a ``.rigid`` attribute in the module's code."""
    text = (CORE / module).read_text(encoding="utf-8")
    code = "\n".join(line.split("#")[0] for line in text.splitlines())
    assert not re.search(r"\bif [^\n]*rigid", code)
    assert not re.search(r"\.rigid\b(?!\s*=)", code)
