"""The payload of a rigid-body truck as a fraction of its rated load (v1 envs, docs/model.md §9).

A rigid-body preset is the truck **laden** (payload fraction 1). Its payload is a rigid block
of mass m_p (the rated payload), centre of gravity at ``cg_position`` (m behind the front axle)
and ``cg_height`` (m above the road), and pitch radius of gyration k_p about its own centre of
gravity (:class:`PayloadConfig`). A fraction f in [0, 1] keeps the block's geometry and scales
its mass (a denser or lighter load of the same shape): the body of fraction f is the empty
body (the laden body minus the whole block) plus f m_p. Both steps combine rigid bodies exactly
(the parallel-axis theorem about the combined centre of gravity, with the longitudinal and the
vertical offsets):

    M = sum m_j,   x = sum m_j x_j / M,   h = sum m_j h_j / M,
    I = sum [I_j + m_j ((x_j - x)^2 + (h_j - h)^2)],

with I_p = m k_p^2 for a block of mass m. The axle masses and every spring stay as they are;
the static axle loads follow from the body's new mass and centre of gravity
(:class:`~vbi_env.core.RigidBodyVehicle` solves K u = f), its pitch inertia from the sum.

:data:`PAYLOADS` holds the payload of each single-body preset (assumptions, docs/vehicles.md
for the presets' own parameters): ``foton-dumper-rigid`` carries 13 t of its 25 t (tare 12 t),
``two-axle-truck`` 9 t of its 18 t. Articulated vehicles (a ``trailer``) have no payload model
here: their ``payload_levels`` must be ``[1.0]``.

>>> from vbi_env.config.rigid_vehicle import RigidVehicleConfig
>>> laden = RigidVehicleConfig.coerce("foton-dumper-rigid")
>>> empty = vehicle_with_payload(laden, PayloadConfig.coerce(PAYLOADS["foton-dumper-rigid"]), 0.0)
>>> round(empty.body.mass)
10000
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from vbi_env.config.declare import coerce_declared, param
from vbi_env.config.ranges import RANGES
from vbi_env.config.rigid_vehicle import BodyConfig, RigidVehicleConfig
from vbi_env.errors import fail

__all__ = ["PAYLOADS", "PayloadConfig", "body_with_payload", "vehicle_with_payload"]

#: The payload block of each single-body preset at its rated load (assumptions). The dumper's
#: 25 t is the laden gross weight (the paper's truck; 25 t is the limit of a three-axle rigid
#: truck in China, GB 1589), its tare 12 t (a 6x4 dumper's kerb weight), so it carries 13 t: a
#: heaped load of a 4.2 m box (k = 4.2 / sqrt(12) = 1.2 m) centred 4.1 m behind the front axle,
#: 0.375 m ahead of the tandem's centre, 1.9 m above the road. The empty dumper then has its
#: centre of gravity 2.64 m behind the front axle at 0.98 m height, radius of gyration 1.52 m,
#: and 36 % of its weight on the front axle. The two-axle truck carries 9 t of its 18 t at
#: 3.5 m behind the front axle, 1.7 m high, k = 1.3 m.
PAYLOADS: dict[str, dict[str, float]] = {
    "foton-dumper-rigid": {
        "rated_mass": 13000.0,
        "cg_position": 4.1,
        "cg_height": 1.9,
        "radius_of_gyration": 1.2,
    },
    "two-axle-truck": {
        "rated_mass": 9000.0,
        "cg_position": 3.5,
        "cg_height": 1.7,
        "radius_of_gyration": 1.3,
    },
}


@dataclass(frozen=True)
class PayloadConfig:
    """The payload block at the rated load (fraction 1): mass, centre of gravity, inertia."""

    rated_mass: float = param(
        doc="payload mass at the rated load (fraction 1), part of the vehicle's body mass",
        within=RANGES["body_mass"],
    )
    cg_position: float = param(
        doc="payload centre of gravity, behind the front axle", within=RANGES["vehicle_position"]
    )
    cg_height: float = param(
        doc="payload centre-of-gravity height above the road", within=RANGES["cg_height"]
    )
    radius_of_gyration: float = param(
        doc="pitch radius of gyration of the payload about its own centre of gravity",
        unit="m",
        low=0.0,
        high=100.0,
    )

    @classmethod
    def coerce(cls, data: Any, path: str = "payload") -> PayloadConfig:
        """Build from a dict or self (the generic pass over the declarations)."""
        return coerce_declared(cls, data, path)


def _combine(parts: list[tuple[float, float, float, float]]) -> tuple[float, float, float, float]:
    """Combine rigid blocks (mass kg, I kg m^2 about own CG, x m, h m) into one (same tuple)."""
    mass = sum(p[0] for p in parts)
    x = sum(p[0] * p[2] for p in parts) / mass
    h = sum(p[0] * p[3] for p in parts) / mass
    inertia = sum(p[1] + p[0] * ((p[2] - x) ** 2 + (p[3] - h) ** 2) for p in parts)
    return mass, inertia, x, h


def body_with_payload(
    body: BodyConfig, payload: PayloadConfig, fraction: float, path: str = "payload"
) -> BodyConfig:
    """Return the body carrying ``fraction`` of the rated payload (``body`` is the laden one).

    Parameters
    ----------
    body : BodyConfig
        The laden body (fraction 1): mass (kg), pitch inertia (kg m^2), centre of gravity (m).
    payload : PayloadConfig
        The payload block at the rated load.
    fraction : float
        Payload fraction f in [0, 1] (dimensionless).
    path : str
        Name of the payload table, for the messages.

    Returns
    -------
    BodyConfig
        The body of fraction f (``body`` itself for f = 1).

    Raises
    ------
    ConfigError
        If the empty body the payload leaves is not a body: mass or pitch inertia <= 0.
    """
    if fraction == 1.0:
        return body
    m_p = payload.rated_mass
    k_p = payload.radius_of_gyration
    x_p, h_p = payload.cg_position, payload.cg_height
    m_0 = body.mass - m_p
    if not m_0 > 0.0:
        fail(
            f"{path}.rated_mass",
            m_p,
            f"must be below the laden body mass {body.mass:g} kg (the empty body keeps a mass)",
        )
    # the empty body: the laden body minus the block, about the empty body's centre of gravity
    x_0 = (body.mass * body.cg_position - m_p * x_p) / m_0
    h_0 = (body.mass * body.cg_height - m_p * h_p) / m_0
    i_block = m_p * (k_p**2 + (x_p - body.cg_position) ** 2 + (h_p - body.cg_height) ** 2)
    i_0 = (
        body.pitch_inertia
        - i_block
        - m_0 * ((x_0 - body.cg_position) ** 2 + (h_0 - body.cg_height) ** 2)
    )
    if not i_0 > 0.0 or h_0 < 0.0:
        fail(
            path,
            dataclasses.asdict(payload),
            f"leaves an empty body with pitch inertia {i_0:.4g} kg m^2 and centre-of-gravity "
            f"height {h_0:.4g} m: the block must be lighter, lower or more compact than the "
            "laden body",
        )
    m_f = fraction * m_p
    parts = [(m_0, i_0, x_0, h_0)]
    if m_f > 0.0:
        parts.append((m_f, m_f * k_p**2, x_p, h_p))
    mass, inertia, x, h = _combine(parts)
    return BodyConfig(mass=mass, pitch_inertia=inertia, cg_position=x, cg_height=h)


def vehicle_with_payload(
    vehicle: RigidVehicleConfig, payload: PayloadConfig, fraction: float, path: str = "payload"
) -> RigidVehicleConfig:
    """Return ``vehicle`` (laden) carrying ``fraction`` of its rated payload.

    The body changes as :func:`body_with_payload`; axles, springs, geometry and actuator stay.
    Raises ConfigError where the centre of gravity of fraction 0 leaves the wheelbase.
    """
    body = body_with_payload(vehicle.body, payload, fraction, path)
    if body is vehicle.body:
        return vehicle
    wheelbase = math.fsum(vehicle.axle_spacing)
    if not 0.0 < body.cg_position < wheelbase:
        fail(
            f"{path}.cg_position",
            payload.cg_position,
            f"puts the centre of gravity at payload fraction {fraction:g} at "
            f"{body.cg_position:.4g} m, outside the wheelbase (0, {wheelbase:g}) m",
        )
    return dataclasses.replace(vehicle, body=body, name=f"{vehicle.name}@{fraction:g}")
