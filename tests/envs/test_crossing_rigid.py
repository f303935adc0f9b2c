"""vbi/Crossing-v0 with a rigid-body vehicle (docs/model.md §6) equals vbi_env.simulate.

The numba kernel runs the 3-axle ``foton-dumper-rigid`` (its variants are compiled already);
the other axle counts run on the numpy path (solver key ``backend="numpy"``), so that no new
kernel variant compiles. The v0 control tasks keep refusing rigid-body vehicles.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from envs_support import FAST, UNBOUNDED_BOX, check_env_and_renders

import vbi_env
from vbi_env.config import ConfigError
from vbi_env.core import RigidBodyVehicle, build_model
from vbi_env.envs.observation import vehicle_dof_names
from vbi_env.envs.spec import BRAKING_ID, CROSSING_ID, SPEED_CONTROL_ID

pytestmark = pytest.mark.filterwarnings(UNBOUNDED_BOX)

#: FAST on a class-B road at 12 m/s with the paper's truck as one rigid body.
RIGID = {**FAST, "road": {"class": "B", "harmonics": 64}, "speed": 12.0}
RIGID["vehicle"] = "foton-dumper-rigid"
#: Histories of the env against simulate(record=...), which runs the numpy path for a batch of
#: up to 16 while the env runs the compiled kernel: measured at most 7e-15 relative to each
#: history's largest value (deflection 1.3e-15, vehicle DOFs 1.7e-15, their rates 6.9e-15);
#: margin > 100.
HISTORY_RTOL = 1e-12


def rollout(env, seed):
    """Run one episode; return the final info, the observations and the float64 states.

    The states are the step indices, deck deflections (m) and vehicle DOFs (m, rad) and
    their rates after the reset and after every step.
    """
    obs, info = env.reset(seed=seed)
    sim = env.unwrapped.task.sim
    observations, steps, deflection, z, zd = [obs], [], [], [], []

    def keep():
        defl, _ = sim.deck_state()
        disp, vel = sim.vehicle_state()
        steps.append(int(sim.step[0]))
        deflection.append(defl[0].copy())
        z.append(disp[0].copy())
        zd.append(vel[0].copy())

    keep()
    while True:
        obs, _, terminated, truncated, info = env.step(0)
        observations.append(obs)
        keep()
        if terminated or truncated:
            break
    return info, np.array(observations), steps, np.array(deflection), np.array(z), np.array(zd)


def core_kwargs(cfg):
    return {k: v for k, v in cfg.items() if k != "decision_interval"}


def assert_history(got, ref, what, rtol=HISTORY_RTOL):
    """Each column of ``got`` equals ``ref``'s to ``rtol`` of that column's largest value."""
    scale = np.abs(ref).max(axis=0)
    assert (scale > 0).all(), what
    error = np.abs(np.asarray(got) - ref).max(axis=0) / scale
    assert (error <= rtol).all(), f"{what}: {error.max():.3g} relative"


@pytest.mark.parametrize(
    "cfg",
    [
        RIGID,  # the compiled kernel, 3 axles
        {**RIGID, "vehicle": "two-axle-truck", "backend": "numpy", "speed": 15.0},
    ],
    ids=["foton-dumper-rigid", "two-axle-truck"],
)
def test_rigid_rollout_equals_simulate(cfg):
    seed = 5
    env = gym.make(CROSSING_ID, **cfg)
    info, obs, steps, deflection, z, zd = rollout(env, seed)
    ref = vbi_env.simulate(seeds=[seed], record=(), **core_kwargs(cfg))
    # the same physics on the same path: bit for bit (as the independent-axle truck)
    assert info["daf"] == ref.daf[0]
    assert info["im"] == ref.im[0]
    assert info["max_dynamic_deflection"] == ref.max_dynamic_deflection[0, 0]
    assert info["max_static_deflection"] == ref.max_static_deflection[0, 0]
    assert info["lift_off"] == bool(ref.lift_off[0])
    np.testing.assert_array_equal(info["min_contact_force"], ref.min_contact_force[0])
    np.testing.assert_array_equal(info["daf_monitors"], ref.daf_all[0])
    assert info["daf"] > 1.0  # a rough road: the truck amplifies the deflection
    # the histories at every decision step, against simulate's recorded ones
    hist = vbi_env.simulate(seeds=[seed], record=("deflection", "vehicle"), **core_kwargs(cfg))
    assert steps[-1] == len(hist.time) - 1  # the episode ends at simulate's last step
    assert_history(deflection, hist.deflection[0, steps], "deflection")
    assert_history(z, hist.vehicle_displacement[0, steps], "vehicle displacement")
    assert_history(zd, hist.vehicle_velocity[0, steps], "vehicle velocity")
    # the observation's blocks are those states, scaled and rounded to float32 (6e-8)
    layout = env.unwrapped.observation_layout
    si = layout.unscaled(obs)
    for block, ref_block in (
        (layout.deflection, hist.deflection[0, steps]),
        (layout.vehicle_displacement, hist.vehicle_displacement[0, steps]),
        (layout.vehicle_velocity, hist.vehicle_velocity[0, steps]),
    ):
        assert_history(si[:, block], ref_block, f"observation {block}", rtol=1e-6)


@pytest.mark.parametrize(
    ("vehicle", "pitches"),
    [
        ("foton-dumper-rigid", ["body_pitch"]),
        ("five-axle-semitrailer", ["body_pitch", "trailer_pitch"]),
    ],
)
def test_observation_names_the_rigid_vehicles_dofs(vehicle, pitches):
    env = gym.make(CROSSING_ID, **{**RIGID, "vehicle": vehicle, "backend": "numpy"})
    layout = env.unwrapped.observation_layout
    model = build_model(RIGID["bridge"], vehicle)
    v = model.vehicle
    assert isinstance(v, RigidBodyVehicle)
    n_axles = v.n_axles
    # bounce, the pitches, one hop per axle: the core's DOF count
    assert v.n_dofs == 1 + len(pitches) + n_axles
    dofs = ["body_bounce", *pitches, *(f"axle{i}_hop" for i in range(1, n_axles + 1))]
    assert vehicle_dof_names(v) == dofs
    nm = model.n_monitor
    assert layout.n_vehicle_dofs == v.n_dofs
    assert layout.size == 2 * nm + 2 * v.n_dofs + 2
    assert env.observation_space.shape == (layout.size,)
    names = layout.names
    assert names[layout.vehicle_displacement] == tuple(f"{d}_displacement" for d in dofs)
    assert names[layout.vehicle_velocity] == tuple(f"{d}_velocity" for d in dofs)
    assert names[layout.position_index] == "position" and names[layout.speed_index] == "speed"
    obs, _ = env.reset(seed=0)
    assert obs.shape == (layout.size,) and obs.dtype == np.float32


def test_vector_env_of_a_rigid_vehicle_equals_simulate_seed_for_seed():
    cfg = {**RIGID, "vehicle": "two-axle-truck", "backend": "numpy"}
    venv = gym.make_vec(CROSSING_ID, num_envs=2, vectorization_mode="vector_entry_point", **cfg)
    venv.reset(seed=11)
    while True:
        _, _, terminated, truncated, info = venv.step(np.zeros(2, dtype=np.int64))
        if (terminated | truncated).all():
            break
    ref = vbi_env.simulate(seeds=[11, 12], record=(), **core_kwargs(cfg))
    np.testing.assert_array_equal(info["daf"], ref.daf)


def test_gymnasium_check_env_passes_on_a_rigid_vehicle(monkeypatch):
    check_env_and_renders(CROSSING_ID, monkeypatch, **RIGID)


@pytest.mark.parametrize("env_id", [SPEED_CONTROL_ID, BRAKING_ID])
@pytest.mark.parametrize(
    "vehicle",
    ["foton-dumper-rigid", {"preset": "two-axle-truck"}],
    ids=["preset", "table"],
)
def test_v0_control_tasks_refuse_rigid_vehicles_pointing_to_v1(env_id, vehicle):
    with pytest.raises(ConfigError) as err:
        gym.make(env_id, vehicle=vehicle)
    message = str(err.value)
    assert f"{env_id}.vehicle" in message
    assert "rigid-body vehicle" in message
    assert "quasi-static load transfer" in message
    assert "vbi/SpeedControl-v1" in message and "vbi/Braking-v1" in message


def test_a_platoon_of_rigid_vehicles_stays_refused():
    with pytest.raises(ConfigError, match="vehicle"):
        gym.make(CROSSING_ID, vehicle={"vehicles": ["foton-dumper-rigid", "foton-dumper"]})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"initial_state": "logic-control"}, r"vbi/Crossing-v0\.initial_state = 'logic-control'"),
        ({"vehicle": {"preset": "two-axle-truck", "engine": {}}}, "unknown key 'engine'"),
        ({"vehicle": {"preset": "two-axle-truck", "body": {"mass": 1e4}}}, r"vehicle\.body"),
    ],
    ids=["logic-control", "engine", "body"],
)
def test_bad_rigid_vehicle_input_is_refused_at_make(kwargs, match):
    # refused when the env is made, before any simulator exists
    with pytest.raises(ConfigError, match=match):
        gym.make(CROSSING_ID, **{**RIGID, **kwargs})
