"""The envs' observation: its layout, names and scales (docs/model.md §9).

Observation (float32, one row per episode), in this order:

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
observation (:mod:`vbi_env.envs.observation_v1`; :func:`vehicle_dof_names`): body bounce (m),
body pitch (rad, nose up), the trailer's pitch (rad) if it has one, then each axle's hop (m);
bounce and hop are divided by 0.01 m, the pitches by 0.01 rad, their rates by 0.1 m/s and
0.1 rad/s.

Every env has an :class:`ObservationLayout` (``env.observation_layout``; through the SB3
adapter ``venv.get_attr("observation_layout")[0]``): a policy reads the position and the speed
with :meth:`ObservationLayout.position` and :meth:`ObservationLayout.speed`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from vbi_env.core import RigidBodyVehicle
from vbi_env.errors import ConfigError

__all__ = [
    "SPEED_SCALE",
    "VEHICLE_DISPLACEMENT_SCALE",
    "VEHICLE_VELOCITY_SCALE",
    "ObservationLayout",
    "observation_layout",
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
