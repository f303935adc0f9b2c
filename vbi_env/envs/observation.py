"""The envs' observation builders: their layouts, names and scales (docs/model.md §9).

One builder per ``observation`` mode: the v0 ids' state observation (:func:`observation_layout`),
and the actuator ids' (v1, v2) ``"full"`` (:func:`full_layout`), ``"onboard"`` and ``"preview"``
(:func:`onboard_layout`, with :func:`onboard_state` and :func:`road_preview`).

**The v0 observation** (every v0 id)
(float32, one row per episode), in this order:

=================================  ======  ========================================================
block                              size    scaled by
=================================  ======  ========================================================
deck deflection at the monitors    n_mon   ``deflection_scale`` (m): the largest static deflection
                                           at the monitored points along the path
deck deflection rate               n_mon   ``deflection_scale * 2 pi f1`` (m/s), f1 = first mode
vehicle DOF displacements          n_v     ``VEHICLE_DISPLACEMENT_SCALE`` = 0.01 m
vehicle DOF velocities             n_v     ``VEHICLE_VELOCITY_SCALE`` = 0.1 m/s
front-axle position                1       the deck length L (m); 0 at the entrance
speed                              1       ``SPEED_SCALE`` = 10 m/s
=================================  ======  ========================================================

Deflections are positive downward; vehicle DOFs (per axle: body, then axle mass unless the axle
is a sprung mass bearing on the deck) are upward from static equilibrium, in metres. A
rigid-body vehicle (docs/model.md §6; ``vbi/Crossing-v0`` only) has the DOFs of the v1 full
observation (:func:`full_layout`; :func:`vehicle_dof_names`): body bounce (m),
body pitch (rad, nose up), the trailer's pitch (rad) if it has one, then each axle's hop (m);
bounce and hop are divided by 0.01 m, the pitches by 0.01 rad, their rates by 0.1 m/s and
0.1 rad/s.

Every env has an :class:`ObservationLayout` (``env.observation_layout``; through the SB3
adapter ``venv.get_attr("observation_layout")[0]``): a policy reads the position and the speed
with :meth:`ObservationLayout.position` and :meth:`ObservationLayout.speed`.

**The actuator ids' observations** (``vbi/SpeedControl-v1``, ``vbi/Braking-v1`` and their v2).

``observation="full"`` (float32, one row per episode), in this order:

=====================================  =======  ===============================================
block                                  size     divided by
=====================================  =======  ===============================================
deck deflection at the monitors        n_mon    ``deflection_scale`` (m): the largest static
                                                deflection of the laden truck's crossing
deck deflection rate                   n_mon    ``deflection_scale`` pi v_ref / L_1 (m/s): the
                                                quasi-static rate of a load crossing the first
                                                span L_1 at v_ref = 15 m/s
vehicle displacements                  n_v      bounce :data:`BOUNCE_SCALE` (m), pitch
                                                :data:`PITCH_SCALE` (rad), axle hop
                                                :data:`HOP_SCALE` (m)
vehicle velocities                     n_v      :data:`BOUNCE_RATE_SCALE` (m/s),
                                                :data:`PITCH_RATE_SCALE` (rad/s),
                                                :data:`HOP_RATE_SCALE` (m/s)
running amplification at the monitors  n_mon    1: R_D / R_S,ref so far (the reward's IM_ref is
                                                max(this - 1, 0) over the counted points)
actuator command, drive, brake         3        :data:`ACCELERATION_SCALE` (m/s^2); the forces
                                                as accelerations F / m_total
achieved longitudinal acceleration     1        :data:`ACCELERATION_SCALE` (m/s^2)
payload fraction                       1        1
front-axle position                    1        the deck length L (m); 0 at the entrance
speed                                  1        ``SPEED_SCALE`` = 10 m/s
=====================================  =======  ===============================================

``observation="onboard"``: what the truck itself measures, in this order: the vertical body
acceleration above each axle (n, m/s^2, / :data:`BODY_ACCELERATION_SCALE`), the pitch rate of
each body (rad/s, / :data:`PITCH_RATE_SCALE`), the longitudinal acceleration (m/s^2,
/ :data:`ACCELERATION_SCALE`), the front-axle position along the route (/ L) and the speed
(/ ``SPEED_SCALE``). ``sensor_noise`` adds Gaussian noise of that many scale units to every
entry, drawn from the episode's generator.

``observation="preview"``: the onboard entries plus, before the position and the speed, the
road ahead as a vehicle-mounted profilometer (a laser or camera road-preview sensor) measures
it: ``preview_points`` = n elevations (m) at d_j = j ``preview_distance`` / n ahead of the
front axle (j = 1 ... n; by default 16 points every 0.5 m up to 8 m), each relative to the
elevation under the front axle, r(x + d_j) - r(x), as a sensor fixed to the vehicle measures
height, plus a Gaussian error of std ``preview_noise`` (m, default 1 mm) drawn from the
episode's generator once per reset and step (after the ``sensor_noise`` draws), all divided
by :data:`PREVIEW_SCALE` (m). r is the road the simulator runs on (its road table, which in this
mode reaches ``preview_distance`` beyond the truck's path, so the profile continues past the
exit as its own harmonics do; beyond a table the exact harmonic sum, ~50x slower).
*Why these defaults:* 8 m is what the truck covers in 0.5-0.7 s at 12-16 m/s, the brake lag
(0.45 s) plus a decision or two, so that an action can still change the speed at which the axles
meet the road seen; 0.5 m resolves wavelengths down to 1 m, which excite the body (2-5 Hz) and
the axles (about 10 Hz) at the tasks' speeds; 1 mm is of the order of the error of vehicle-
mounted road-preview sensors, and below the class-A relative elevation 0.5 m ahead (1.2 mm RMS).

The scales were chosen from rollouts of the default configs (tests/envs/test_v1_observation.py
pins every block's RMS between 0.05 and 3 over seeded rollouts of both tasks).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from vbi_env.core import RigidBodyVehicle
from vbi_env.core.response import vehicle_accelerations
from vbi_env.errors import ConfigError

__all__ = [
    "ACCELERATION_SCALE",
    "BODY_ACCELERATION_SCALE",
    "BOUNCE_RATE_SCALE",
    "BOUNCE_SCALE",
    "HOP_RATE_SCALE",
    "HOP_SCALE",
    "PITCH_RATE_SCALE",
    "PITCH_SCALE",
    "PREVIEW_SCALE",
    "SPEED_SCALE",
    "VEHICLE_DISPLACEMENT_SCALE",
    "VEHICLE_VELOCITY_SCALE",
    "ObservationLayout",
    "full_layout",
    "observation_layout",
    "onboard_layout",
    "onboard_state",
    "preview_offsets",
    "road_preview",
    "static_reference",
    "vehicle_dof_names",
]

#: Scale of the vehicle DOF displacements in the observation (m).
VEHICLE_DISPLACEMENT_SCALE = 0.01
#: Scale of the vehicle DOF velocities in the observation (m/s).
VEHICLE_VELOCITY_SCALE = 0.1
#: Scale of the speed in the observation (m/s).
SPEED_SCALE = 10.0


@dataclasses.dataclass(frozen=True)
class ObservationLayout:
    """Where each quantity sits in an observation row, and its scale.

    Parameters
    ----------
    names : tuple of str
        Name of each entry (monitor positions in m), e.g. ``"deflection@11.175m"``,
        ``"body1_velocity"``, ``"position"``, ``"speed"``.
    scale : tuple of float
        The divisor of each entry, in the entry's SI unit (m, m/s): observation = value / scale.
    n_monitor : int
        Number of monitored deck points.
    n_vehicle_dofs : int
        Number of vehicle degrees of freedom.
    blocks : tuple of (str, int, int)
        Named blocks (name, start, stop) of the v1 layouts (:meth:`block`); empty for v0.
    """

    names: tuple[str, ...]
    scale: tuple[float, ...]
    n_monitor: int
    n_vehicle_dofs: int
    blocks: tuple[tuple[str, int, int], ...] = ()

    def block(self, name: str) -> slice:
        """Return the entries of the named block (v1 layouts, e.g. ``"running_amplification"``)."""
        for block, start, stop in self.blocks:
            if block == name:
                return slice(start, stop)
        names = ", ".join(b[0] for b in self.blocks) or "none (a v0 layout)"
        raise KeyError(f"block {name!r} is not in this layout: its blocks are {names}")

    @property
    def size(self) -> int:
        """Number of entries of one observation."""
        return len(self.names)

    @property
    def position_index(self) -> int:
        """Index of the front-axle position (scaled by the deck length)."""
        return self.size - 2

    @property
    def speed_index(self) -> int:
        """Index of the speed (scaled by :data:`SPEED_SCALE`)."""
        return self.size - 1

    @property
    def deflection(self) -> slice:
        """The deck deflections at the monitored points."""
        return slice(0, self.n_monitor)

    @property
    def deflection_rate(self) -> slice:
        """The deck deflection rates at the monitored points."""
        return slice(self.n_monitor, 2 * self.n_monitor)

    @property
    def vehicle_displacement(self) -> slice:
        """The vehicle DOF displacements."""
        start = 2 * self.n_monitor
        return slice(start, start + self.n_vehicle_dofs)

    @property
    def vehicle_velocity(self) -> slice:
        """The vehicle DOF velocities."""
        start = 2 * self.n_monitor + self.n_vehicle_dofs
        return slice(start, start + self.n_vehicle_dofs)

    def position(self, observation: Any) -> np.ndarray:
        """Front-axle position (m, 0 at the deck entrance) from observations (..., size)."""
        i = self.position_index
        return np.asarray(observation, dtype=np.float64)[..., i] * self.scale[i]

    def speed(self, observation: Any) -> np.ndarray:
        """Speed (m/s) from observations (..., size)."""
        i = self.speed_index
        return np.asarray(observation, dtype=np.float64)[..., i] * self.scale[i]

    def unscaled(self, observation: Any) -> np.ndarray:
        """Observations (..., size) in SI units (m, m/s), float64."""
        return np.asarray(observation, dtype=np.float64) * np.asarray(self.scale)


def static_reference(
    model, x_start: float, x_end: float, spacing: float = 0.01, static_loads=None
) -> np.ndarray:
    """Largest |static deflection| at each monitored point along a path.

    Parameters
    ----------
    model : vbi_env.core.model.CoupledModel
        The coupled bridge-vehicle model.
    x_start, x_end : float
        Front-axle positions (m) where the path starts and ends.
    spacing : float
        Sampling step of the front-axle position (m).
    static_loads : array_like, optional
        Static axle loads (N) on the model's axles: (n,), or (L, n) for L load cases of the
        same axles (e.g. a truck's payload levels), whose influence lines are evaluated once;
        default the model's own ``static_loads``.

    Returns
    -------
    numpy.ndarray
        (n_monitor,) largest |static deflection| (m), (L, n_monitor) for L load cases: the
        R_S of a complete crossing, known in advance (docs/model.md §8).

    Raises
    ------
    ValueError
        If ``static_loads`` does not hold one load per axle.
    """
    loads = model.static_loads if static_loads is None else np.asarray(static_loads, dtype=float)
    n = model.n_axles
    if loads.ndim not in (1, 2) or loads.shape[-1] != n:
        raise ValueError(
            f"static_loads of shape {loads.shape} is not allowed: must be ({n},) or (L, {n}), "
            "one load (N) per axle of the model"
        )
    W = np.atleast_2d(loads)
    xs = np.arange(x_start, x_end + spacing, spacing)
    nm = model.n_monitor
    out = np.zeros((len(W), nm))
    for start in range(0, len(xs), 4096):  # bounded memory
        X = xs[start : start + 4096, None] - model.vehicle.axle_offsets
        _, _, il, _ = model.shapes_at(X)
        for case, w in zip(out, W, strict=True):
            static = np.einsum("xnc,n->xc", il[..., :nm], w)
            np.maximum(case, np.abs(static).max(axis=0), out=case)
    return out if loads.ndim == 2 else out[0]


def vehicle_dof_names(vehicle) -> list[str]:
    """Name the vehicle's DOFs, in the core's order.

    Parameters
    ----------
    vehicle : vbi_env.core.IndependentAxleVehicle or vbi_env.core.RigidBodyVehicle
        The core's vehicle.

    Returns
    -------
    list of str
        An independent-axle vehicle: per axle ``body<i>``, then ``axle<i>`` unless the axle
        is a sprung mass bearing on the deck (m). A rigid-body vehicle (docs/model.md §6):
        ``body_bounce`` (m), ``body_pitch`` (rad, nose up), ``trailer_pitch`` (rad) if it has
        a semitrailer, then ``axle<i>_hop`` (m) per axle; the v1 full observation's names.
    """
    if isinstance(vehicle, RigidBodyVehicle):
        pitches = vehicle.n_dofs - vehicle.n_axles - 1  # the body's, and a trailer's
        names = ["body_bounce", "body_pitch"] + (["trailer_pitch"] if pitches == 2 else [])
        return names + [f"axle{i}_hop" for i in range(1, vehicle.n_axles + 1)]
    names = []
    for i, axle in enumerate(vehicle.config.axles, start=1):
        names.append(f"body{i}")
        if not axle.degenerate:
            names.append(f"axle{i}")
    return names


def observation_layout(model, deflection_scale: float) -> ObservationLayout:
    """Lay out the observation of a model (see the module docstring).

    Parameters
    ----------
    model : vbi_env.core.model.CoupledModel
        The coupled bridge-vehicle model.
    deflection_scale : float
        The largest static deflection at the monitored points along the path (m, > 0).

    Returns
    -------
    ObservationLayout
        Names and scales of every entry.
    """
    if not deflection_scale > 0:
        raise ConfigError(
            f"monitor = {model.monitor.tolist()!r} is not allowed: no monitored point deflects "
            "under the truck's static loads (put one inside a span)"
        )
    f1 = float(model.omega[0]) / (2 * np.pi)
    nm, nv = model.n_monitor, model.nv
    scale = np.concatenate(
        [
            np.full(nm, deflection_scale),
            np.full(nm, deflection_scale * 2 * np.pi * f1),
            np.full(nv, VEHICLE_DISPLACEMENT_SCALE),
            np.full(nv, VEHICLE_VELOCITY_SCALE),
            [model.bridge.length, SPEED_SCALE],
        ]
    )
    names = [f"deflection@{x:.3f}m" for x in model.monitor]
    names += [f"deflection_rate@{x:.3f}m" for x in model.monitor]
    dofs = vehicle_dof_names(model.vehicle)
    names += [f"{d}_displacement" for d in dofs]
    names += [f"{d}_velocity" for d in dofs]
    names += ["position", "speed"]
    return ObservationLayout(
        names=tuple(names),
        scale=tuple(float(s) for s in scale),
        n_monitor=int(nm),
        n_vehicle_dofs=int(nv),
    )


#: Body bounce (m).
BOUNCE_SCALE = 0.02
#: Body pitch (rad).
PITCH_SCALE = 0.005
#: Axle hop (m).
HOP_SCALE = 0.02
#: Body bounce velocity (m/s).
BOUNCE_RATE_SCALE = 0.2
#: Body pitch rate (rad/s).
PITCH_RATE_SCALE = 0.05
#: Axle hop velocity (m/s).
HOP_RATE_SCALE = 0.4
#: Speed of the deflection-rate scale (m/s): a load crossing the first span at it.
RATE_REFERENCE_SPEED = 15.0
#: Longitudinal accelerations and actuator forces per unit mass (m/s^2).
ACCELERATION_SCALE = 1.0
#: Vertical body accelerations (m/s^2).
BODY_ACCELERATION_SCALE = 3.0
#: Road-preview elevations relative to the front axle's (m): their RMS over the default
#: classes A-D 0.5-8 m ahead is 3.4 mm (A) to 28 mm (D), 16 mm over the mix
PREVIEW_SCALE = 0.01


def _blocks(sizes: list[tuple[str, int]]) -> tuple[tuple[str, int, int], ...]:
    out, start = [], 0
    for name, n in sizes:
        out.append((name, start, start + n))
        start += n
    return tuple(out)


def _vehicle_names(vehicle) -> tuple[list[str], list[float], list[float]]:
    """DOF names and their displacement and velocity scales of a rigid-body vehicle."""
    nb = vehicle.n_dofs - vehicle.n_axles
    names = vehicle_dof_names(vehicle)
    disp = [BOUNCE_SCALE] + [PITCH_SCALE] * (nb - 1)
    rate = [BOUNCE_RATE_SCALE] + [PITCH_RATE_SCALE] * (nb - 1)
    disp += [HOP_SCALE] * vehicle.n_axles
    rate += [HOP_RATE_SCALE] * vehicle.n_axles
    return names, disp, rate


def full_layout(model, deflection_scale: float) -> ObservationLayout:
    """Lay out the ``"full"`` observation of a model (see the module docstring).

    Parameters
    ----------
    model : vbi_env.core.model.CoupledModel
        The model of the laden truck (the layout is the same for every payload).
    deflection_scale : float
        The laden truck's largest static deflection at the monitored points (m, > 0).
    """
    nm, nv = model.n_monitor, model.nv
    first_span = float(np.diff(model.bridge.span_ranges[0])[0])
    rate_scale = deflection_scale * np.pi * RATE_REFERENCE_SPEED / first_span
    dofs, disp, rate = _vehicle_names(model.vehicle)
    names = [f"deflection@{x:.3f}m" for x in model.monitor]
    names += [f"deflection_rate@{x:.3f}m" for x in model.monitor]
    names += [f"{d}_displacement" for d in dofs] + [f"{d}_velocity" for d in dofs]
    names += [f"running_amplification@{x:.3f}m" for x in model.monitor]
    names += ["actuator_command", "drive_force", "brake_force", "acceleration", "payload"]
    names += ["position", "speed"]
    scale = [deflection_scale] * nm + [rate_scale] * nm + disp + rate + [1.0] * nm
    scale += [ACCELERATION_SCALE] * 4 + [1.0, model.bridge.length, SPEED_SCALE]
    blocks = _blocks(
        [
            ("deflection", nm),
            ("deflection_rate", nm),
            ("vehicle_displacement", nv),
            ("vehicle_velocity", nv),
            ("running_amplification", nm),
            ("actuator", 3),
            ("acceleration", 1),
            ("payload", 1),
            ("position", 1),
            ("speed", 1),
        ]
    )
    return ObservationLayout(
        names=tuple(names),
        scale=tuple(float(s) for s in scale),
        n_monitor=int(nm),
        n_vehicle_dofs=int(nv),
        blocks=blocks,
    )


def preview_offsets(points: int, distance: float) -> np.ndarray:
    """Distances (m) ahead of the front axle of the road preview: j ``distance`` / n, j = 1..n.

    Parameters
    ----------
    points : int
        Number of points n (>= 1).
    distance : float
        The farthest point's distance ahead of the front axle (m, > 0).
    """
    return np.arange(1, int(points) + 1) * (float(distance) / int(points))


def onboard_layout(model, preview: np.ndarray | None = None) -> ObservationLayout:
    """Lay out the ``"onboard"`` observation of a model (see the module docstring).

    Parameters
    ----------
    model : vbi_env.core.model.CoupledModel
        The model (any payload level: the layout is the same).
    preview : numpy.ndarray, optional
        The road preview's distances ahead of the front axle (m, :func:`preview_offsets`):
        the ``"preview"`` layout, with a ``road_preview`` block before the position.
    """
    v = model.vehicle
    n = v.n_axles
    n_pitch = v.n_dofs - n - 1
    ahead = () if preview is None else tuple(float(d) for d in preview)
    names = [f"body_acceleration@axle{i}" for i in range(1, n + 1)]
    names += ["body_pitch_rate"] + (["trailer_pitch_rate"] if n_pitch == 2 else [])
    names += ["acceleration"] + [f"road_preview@{d:.3f}m" for d in ahead]
    names += ["position", "speed"]
    scale = [BODY_ACCELERATION_SCALE] * n + [PITCH_RATE_SCALE] * n_pitch
    scale += [ACCELERATION_SCALE] + [PREVIEW_SCALE] * len(ahead)
    scale += [model.bridge.length, SPEED_SCALE]
    sizes = [("body_acceleration", n), ("pitch_rate", n_pitch), ("acceleration", 1)]
    if ahead:
        sizes.append(("road_preview", len(ahead)))
    blocks = _blocks([*sizes, ("position", 1), ("speed", 1)])
    return ObservationLayout(
        names=tuple(names),
        scale=tuple(float(s) for s in scale),
        n_monitor=0,
        n_vehicle_dofs=0,
        blocks=blocks,
    )


def onboard_state(simulators, acceleration: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return what the truck's sensors read now: body accelerations and pitch rates.

    Parameters
    ----------
    simulators : vbi_env.envs.payload_simulators.PayloadSimulators
        The episodes' simulators, one per payload level.
    acceleration : numpy.ndarray
        (B,) longitudinal acceleration held now (m/s^2): its pitch moment acts on the body.

    Returns
    -------
    body_acceleration : numpy.ndarray
        (B, n) vertical acceleration of the body above each axle (m/s^2, upward), from the
        vehicle's equations of motion (suspension, tyre and known forces).
    pitch_rate : numpy.ndarray
        (B, n_bodies) pitch rate of each body (rad/s, nose up positive).
    """
    B = simulators.batch
    first = simulators.models[0].vehicle
    n = first.n_axles
    n_pitch = first.n_dofs - n - 1
    body = np.zeros((B, n))
    pitch = np.zeros((B, n_pitch))
    for k, sim, rows in simulators.groups():
        m = simulators.models[k]
        v = m.vehicle
        s = sim.s[rows]
        fv = v.known_forces(np.zeros(rows.size), acceleration[rows])
        acc = vehicle_accelerations(m, s, sim.T[rows], fv)
        body[rows] = acc @ v.body_point_map.T
        pitch[rows] = s[:, m.izd][:, 1 : 1 + n_pitch]
    return body, pitch


def road_preview(simulators, offsets: np.ndarray) -> np.ndarray:
    """Return the road ahead of each front axle, relative to the elevation under it (m).

    Parameters
    ----------
    simulators : vbi_env.envs.payload_simulators.PayloadSimulators
        The episodes' simulators, one per payload level: row i's road is its level's road
        table (:class:`~vbi_env.core.RoadTable`, the road the simulator runs on; beyond the
        table, the profile's exact harmonic sum).
    offsets : numpy.ndarray
        (n,) distances ahead of the front axle (m, :func:`preview_offsets`).

    Returns
    -------
    numpy.ndarray
        (B, n) r(x + d_j) - r(x) (m, upward), x each row's front-axle path position.
    """
    x = simulators.x
    at = x[:, None] + np.concatenate(([0.0], offsets))[None, :]
    r = simulators.gather(lambda s: s.roads.evaluate(at, per_profile=True)[0])
    return r[:, 1:] - r[:, :1]
