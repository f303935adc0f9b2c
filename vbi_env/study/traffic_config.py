"""The study's traffic keys: ``study.traffic`` (one traffic case) and ``study.meeting``.

A study with ``traffic`` runs every crossing as ``vbi_env.simulate(traffic=[...])`` (docs/model.md
§13): the entries exactly as ``simulate`` takes them (vehicle, front-axle position x0 in m,
signed speed in m/s, acceleration in m/s^2), the same for every cell (levels x conventions);
its one speed (m/s), the speed its rows are reported under, is the first entry's |speed|
unless ``speeds`` says otherwise. A study with ``meeting`` runs two vehicles crossing
in opposite directions whose front axles meet at chosen points of the deck, at each of the
study's speeds, and each vehicle alone, every case a ``traffic`` study of its own (like a
platoon, :mod:`vbi_env.study.traffic_report`).

**The meeting's kinematics.** Vehicle 1 drives towards increasing x at v1 = v (the cell's
speed, m/s), vehicle 2 towards x = 0 at v2 = r v (r = ``speed_ratio``), both at constant
speed on a deck of length L (m). Their front axles meet at the deck coordinate x_m at

    t_m = max((x_m + a) / v1, (L - x_m + a) / v2)      (s)

when they start at x1(0) = x_m - v1 t_m and x2(0) = x_m + v2 t_m (front-axle deck coordinates
at t = 0, m): the vehicle with the longer way to x_m starts a = ``env.approach_length`` (m)
before its deck entrance, the other farther away, so that each has at least a of road before
the deck. Alone, vehicle 1 starts at -a and vehicle 2 at L + a, at the same speeds.
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from vbi_env.config import BridgeConfig
from vbi_env.config.rigid_vehicle import coerce_vehicle
from vbi_env.config.traffic import TRAFFIC_SPEED, coerce_traffic
from vbi_env.core import DtWarning, RoadModel, build_bridge
from vbi_env.core.plan import check_monitors
from vbi_env.core.traffic import traffic_case
from vbi_env.envs.config import CrossingConfig
from vbi_env.errors import ConfigError, check_flag, check_keys, check_real, check_sequence, fail
from vbi_env.study.sections import resolve_points

__all__ = [
    "MEETING_DEFAULTS",
    "MEETING_KEYS",
    "TRAFFIC_ENV_KEYS",
    "TrafficCase",
    "case_studies",
    "check_meeting",
    "check_traffic",
    "check_traffic_cells",
    "check_traffic_study",
    "meeting_cases",
    "meeting_start",
    "n_cases",
]

#: Keys of a ``study.meeting`` table.
MEETING_KEYS = ("vehicles", "points", "speed_ratio", "alone")
#: Their defaults: two FOTON trucks meeting at midspan of span 1, at one speed, each alone too.
MEETING_DEFAULTS: dict[str, Any] = {
    "vehicles": ["foton-dumper", "foton-dumper"],
    "points": ["midspan-1"],
    "speed_ratio": 1.0,
    "alone": True,
}
#: ``[env]`` keys a traffic study refuses: each traffic entry gives its vehicle and start.
TRAFFIC_ENV_KEYS = ("vehicle", "approach_length")
_MEETING_TABLE = (
    "a table {vehicles = [v1, v2], points = [x_m (m) or section names], speed_ratio = r, "
    "alone = true}"
)


def check_traffic(path: str, value: Any) -> tuple[dict[str, Any], ...]:
    """Check ``study.traffic``: empty, or a traffic list as ``simulate(traffic=...)`` takes it.

    Parameters
    ----------
    path : str
        Name of the key, for the messages (``config.study.traffic[1].speed``).
    value : Any
        ``[]`` (no traffic) or the entries ``{vehicle, position (m), speed (m/s, signed),
        acceleration (m/s^2, optional)}``.

    Returns
    -------
    tuple of dict
        The entries, plain (positions, speeds and accelerations as floats).

    Raises
    ------
    ConfigError
        An entry :func:`vbi_env.config.traffic.coerce_traffic` refuses, naming it.
    """
    items = check_sequence(path, value)
    if not items:
        return ()
    for i, item in enumerate(items):
        if not isinstance(item, Mapping):
            fail(f"{path}[{i}]", item, "a traffic entry {vehicle, position, speed, acceleration}")
    cfg = coerce_traffic(items, path)
    return tuple(
        {
            "vehicle": copy.deepcopy(item["vehicle"]),
            "position": e.position,
            "speed": e.speed,
            "acceleration": e.acceleration,
        }
        for item, e in zip(items, cfg.entries, strict=True)
    )


def check_meeting(path: str, value: Any) -> dict[str, Any] | None:
    """Check ``study.meeting``: None, or the meeting table (:data:`MEETING_KEYS`).

    Parameters
    ----------
    path : str
        Name of the key, for the messages.
    value : Any
        None or a table: ``vehicles`` two vehicle settings (vehicle 1 drives towards increasing
        x, vehicle 2 towards x = 0), ``points`` the meeting points (deck positions 0 < x_m < L
        in m, or standard section names such as ``"midspan-1"``, ``"link-1-middle"``,
        :mod:`vbi_env.study.sections`), ``speed_ratio`` v2 / v1 (> 0), ``alone`` (run each
        vehicle alone too).

    Returns
    -------
    dict or None
        The table with every key (defaults :data:`MEETING_DEFAULTS`), plain values.
    """
    if value is None:
        return None
    if not isinstance(value, Mapping):
        fail(path, value, f"must be {_MEETING_TABLE}, or None")
    check_keys(value, MEETING_KEYS, path)
    out = {**copy.deepcopy(MEETING_DEFAULTS), **copy.deepcopy(dict(value))}
    vehicles = check_sequence(f"{path}.vehicles", out["vehicles"], min_len=2)
    if len(vehicles) != 2:
        fail(f"{path}.vehicles", vehicles, "must be two vehicles [v1 (towards +x), v2 (towards 0)]")
    for i, v in enumerate(vehicles):
        coerce_vehicle(v, f"{path}.vehicles[{i}]")
    points: list[Any] = []
    for i, p in enumerate(check_sequence(f"{path}.points", out["points"], min_len=1)):
        where = f"{path}.points[{i}]"
        if isinstance(p, str):
            if not p.strip():
                fail(where, p, "must be a deck position (m) or a section name")
            points.append(p.strip())
        else:
            points.append(check_real(where, p, low=0.0, low_open=True, unit="m"))
    for i, p in enumerate(points):
        if points.index(p) != i:
            fail(f"{path}.points[{i}]", p, "must not repeat a meeting point")
    ratio = check_real(f"{path}.speed_ratio", out["speed_ratio"], low=0.0, low_open=True)
    alone = check_flag(f"{path}.alone", out["alone"], numpy_bool=False)
    return {"vehicles": list(vehicles), "points": points, "speed_ratio": ratio, "alone": alone}


def n_cases(meeting: Mapping[str, Any] | None) -> int:
    """Traffic cases of a meeting per speed: its points, and the two vehicles alone."""
    if not meeting:
        return 1
    return len(meeting["points"]) + (2 if meeting["alone"] else 0)


def check_traffic_study(
    values: dict[str, Any], speeds_given: bool, env: Mapping[str, Any], path: str
) -> None:
    """Refuse what a study with ``traffic`` or ``meeting`` cannot combine; set its speeds.

    With ``traffic`` the study has one speed (m/s), the speed its rows are reported under
    (each entry drives at its own): the first entry's |speed| when ``speeds`` is not given (a
    meeting's cases give vehicle 1's speed v). Changes ``values`` in place.

    Parameters
    ----------
    values : dict
        The validated ``[study]`` keys.
    speeds_given : bool
        Whether the table gave ``speeds``.
    env : Mapping
        The checked ``[env]`` table.
    path : str
        Name of the config, for the messages.

    Raises
    ------
    ConfigError
        ``traffic`` with ``meeting`` or ``platoons``, ``meeting`` with ``platoons``, an
        ``[env]`` key of :data:`TRAFFIC_ENV_KEYS` with ``traffic``, ``env.vehicle`` with
        ``meeting``; more than one speed with ``traffic``.
    """
    traffic, meeting = values["traffic"], values["meeting"]
    for key, other in (("traffic", "meeting"), ("traffic", "platoons"), ("meeting", "platoons")):
        if values[key] and values[other]:
            fail(f"{path}.study.{other}", values[other], f"cannot be given with study.{key}")
    if traffic or meeting:
        name, why = (
            ("traffic", "each traffic entry gives its vehicle and start position")
            if traffic
            else ("meeting", "the vehicles are study.meeting.vehicles")
        )
        for key in TRAFFIC_ENV_KEYS if traffic else ("vehicle",):
            if key in env:
                fail(f"{path}.env.{key}", env[key], f"cannot be given with study.{name}: {why}")
    if traffic and not speeds_given:
        values["speeds"] = (abs(traffic[0]["speed"]),)
    elif traffic and len(values["speeds"]) != 1:
        fail(
            f"{path}.study.speeds",
            list(values["speeds"]),
            "must be one speed (m/s) with study.traffic: the speed its rows are reported under "
            f"(left out: the first entry's |speed|, {abs(traffic[0]['speed']):g} m/s)",
        )


@dataclass(frozen=True)
class TrafficCase:
    """One traffic case of a meeting study at one speed.

    Attributes
    ----------
    label : str
        Its folder (``meet-midspan-1-10mps``, ``alone-1-10mps``).
    case : str
        The case without the speed (``meet-midspan-1``, ``alone-1``, ``alone-2``).
    kind : str
        ``"meeting"`` or ``"alone"``.
    point : str
        The meeting point as given (``"midspan-1"``, ``"23.05"``; ``""`` alone).
    x_m, t_m : float
        Meeting point (m) and time (s) of the front axles (nan alone).
    speed : float
        Vehicle 1's speed v (m/s; vehicle 2's is speed_ratio x v).
    vehicles : int
        Vehicles on the deck (2 meeting, 1 alone).
    traffic : tuple of dict
        The ``simulate(traffic=...)`` entries.
    """

    label: str
    case: str
    kind: str
    point: str
    x_m: float
    t_m: float
    speed: float
    vehicles: int
    traffic: tuple[dict[str, Any], ...]

    def info(self) -> dict[str, Any]:
        """Return the case's columns in the combined tables (``meeting.csv``)."""
        return {
            "case": self.case,
            "kind": self.kind,
            "meeting_point": self.point,
            "x_m": self.x_m,
            "t_m": self.t_m,
            "vehicles": self.vehicles,
        }


def meeting_start(x_m: float, v1: float, v2: float, length: float, a: float) -> tuple[float, ...]:
    """Return t_m (s), x1(0) and x2(0) (m) of front axles meeting at x_m (module docstring).

    Parameters
    ----------
    x_m : float
        Meeting point, deck coordinate (m).
    v1, v2 : float
        Speeds of vehicle 1 (towards increasing x) and 2 (towards x = 0), > 0 (m/s).
    length : float
        Deck length L (m).
    a : float
        Least road before each deck entrance (m).
    """
    t1, t2 = (x_m + a) / v1, (length - x_m + a) / v2
    if t1 >= t2:  # vehicle 1 has the longer way: it starts exactly a before x = 0
        return t1, -a, x_m + v2 * t1
    return t2, x_m - v1 * t2, length + a


def _points(meeting: Mapping[str, Any], bridge: Any, path: str) -> list[tuple[str, str, float]]:
    """(label, as given, x_m in m) of each meeting point on the built bridge.

    The points resolve as ``study.points`` does (:func:`~vbi_env.study.sections.resolve_points`):
    a standard section's name, or a deck position 0 < x < L (m).
    """
    sections = resolve_points(meeting["points"], (), bridge, 0.0, f"{path}.study.meeting.points")
    return [(f"{s.x:g}m", f"{s.x:g}", s.x) if s.given else (s.name, s.name, s.x) for s in sections]


def meeting_cases(
    meeting: Mapping[str, Any], env: Mapping[str, Any], speeds: tuple[float, ...], path: str
) -> list[TrafficCase]:
    """Every traffic case of a meeting study: per speed, each vehicle alone, then each point.

    Parameters
    ----------
    meeting : Mapping
        The checked ``study.meeting`` table.
    env : Mapping
        The study's ``[env]`` table (its ``bridge`` and ``approach_length`` a, m).
    speeds : tuple of float
        Vehicle 1's speeds (m/s).
    path : str
        Name of the config, for the messages.

    Returns
    -------
    list of TrafficCase
        Speeds outer; at each the alone cases (if ``alone``), then the meeting points in order.
    """
    bridge = build_bridge(BridgeConfig.coerce(copy.deepcopy(env.get("bridge"))))
    length = float(bridge.length)
    a = float(env.get("approach_length", 0.0))
    points = _points(meeting, bridge, path)
    (veh1, veh2), ratio = meeting["vehicles"], meeting["speed_ratio"]
    out = []
    for v in speeds:
        tag, v2 = f"{v:g}mps", ratio * v
        if not TRAFFIC_SPEED.low <= v2 <= TRAFFIC_SPEED.high:
            fail(
                f"{path}.study.meeting.speed_ratio",
                ratio,
                f"gives vehicle 2 a speed of {v2:g} m/s at {v:g} m/s (allowed "
                f"[{TRAFFIC_SPEED.low:g}, {TRAFFIC_SPEED.high:g}] m/s)",
            )
        one = {"vehicle": copy.deepcopy(veh1), "position": -a, "speed": v, "acceleration": 0.0}
        two = {"vehicle": copy.deepcopy(veh2), "position": length + a, "speed": -v2}
        two.update(acceleration=0.0)
        if meeting["alone"]:
            for k, entry in ((1, one), (2, two)):
                name = f"alone-{k}"
                nan = math.nan
                out.append(
                    TrafficCase(f"{name}-{tag}", name, "alone", "", nan, nan, v, 1, (entry,))
                )
        for label, given, x_m in points:
            t_m, x1, x2 = meeting_start(x_m, v, v2, length, a)
            pair = ({**one, "position": x1}, {**two, "position": x2})
            name = f"meet-{label}"
            out.append(TrafficCase(f"{name}-{tag}", name, "meeting", given, x_m, t_m, v, 2, pair))
    return out


def check_traffic_cells(config: Any, path: str) -> None:
    """Plan every cell of a traffic study as ``simulate`` would, refusing what cannot run.

    Parameters
    ----------
    config : StudyConfig
        A study with ``traffic`` (its cells, ``core_kwargs``, profiles and chunk size).
    path : str
        Name of the config, for the messages.

    Raises
    ------
    ConfigError
        What :func:`vbi_env.core.traffic.traffic_case` or its plan refuses (a vehicle that
        never reaches the deck, too many steps, a road table too large, a solver option a
        traffic cannot run), a monitor where the DAF is undefined.
    """
    batch = min(config.profiles, config.chunk_size or 100)
    for conv, _, gd, _, v in config.cells:
        try:
            env = CrossingConfig.from_kwargs(**config.env_kwargs(conv, gd, v))
            case = traffic_case(env.bridge, config.traffic, env.solver, env.monitor)
            check_monitors(case.model, f"{path}.env")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DtWarning)  # simulate warns when it runs
                case.plan(RoadModel(env.road), env.tail_time, batch)
        except ConfigError as err:
            msg = str(err).replace("vbi/Crossing-v0", f"{path}.env")
            where = f"{path}.study." if msg.startswith("traffic") else f"{path}.study.traffic: "
            raise ConfigError(where + msg) from None


def case_studies(config: Any, build: Any) -> list[tuple[TrafficCase, Any]]:
    """(case, study) of each case of a meeting study: a traffic study of one speed.

    Parameters
    ----------
    config : StudyConfig
        A study with ``meeting`` (none: an empty list).
    build : callable
        ``StudyConfig._build(study, env, path)``: validates a case's study.

    Returns
    -------
    list of (TrafficCase, StudyConfig)
        In :func:`meeting_cases` order; each case's study is ``config`` with ``traffic`` its
        entries, its one speed, ``meeting`` and ``approach_length`` dropped, no paper
        reference, named ``<name>-<label>``; it runs (and resumes) as a study of its own.
    """
    if not config.meeting:
        return []
    env = {k: v for k, v in config.env.items() if k != "approach_length"}
    out = []
    for case in meeting_cases(config.meeting, config.env, config.speeds, "config"):
        study = {**config.study_dict(), "meeting": None, "traffic": list(case.traffic)}
        study.update(speeds=[case.speed], name=f"{config.name}-{case.label}")
        study["paper_reference"] = False
        out.append((case, build(study, env, f"config.meeting[{case.label}]")))
    return out
