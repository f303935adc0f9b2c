"""The unit of work of a drive-by data set: a chunk of labelled crossings, planned and computed.

A *chunk* is up to ``chunk_size`` road seeds of one cell (damage scenario x vehicle x road
level x speed), computed in ONE batched :func:`vbi_env.simulate` call with the drive-by
records (docs/model.md §12): the vehicle's DOF accelerations, the deck deflection and the
road under each axle, sampled every ``record_interval`` steps. Its arrays (:data:`SCHEMA`:
every key, shape, dtype and unit) are what one chunk file holds. The chunks are a fixed
function of the config (:func:`plan_driveby_chunks`), so a chunk computes the same numbers
wherever and whenever it runs (in-process, resumed, on a Dask worker): bit for bit under
the same BLAS thread count at model build, else to
:data:`~vbi_env.core.simulate.REPRODUCIBILITY_RTOL`. :func:`compute_driveby_chunk` takes a
plain, picklable description (:func:`driveby_chunk_spec`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vbi_env.core import build_model, simulate
from vbi_env.study.driveby_config import DrivebyCell, DrivebyConfig
from vbi_env.study.values import road_class_of

__all__ = [
    "DEFAULT_DRIVEBY_CHUNK",
    "RECORDS",
    "SCHEMA",
    "DrivebyChunk",
    "Field",
    "compute_driveby_chunk",
    "dof_labels",
    "driveby_chunk_spec",
    "plan_driveby_chunks",
]

#: Seeds per chunk when the config does not say.
DEFAULT_DRIVEBY_CHUNK = 100
#: The ``simulate`` records of every crossing.
RECORDS = ("vehicle_acceleration", "contact_response", "position")


@dataclass(frozen=True)
class Field:
    """One array of a chunk file.

    Attributes
    ----------
    name : str
        Its key in the file.
    shape : tuple of str
        Its dimensions: ``B`` crossings, ``N_r`` samples, ``n_v`` vehicle DOFs, ``n`` axles,
        ``n_f`` bridge frequencies; ``()`` a scalar.
    dtype : str
        ``"float64"``, ``"int64"`` or ``"str"`` (numpy unicode).
    unit : str
        SI unit, ``"-"`` for a dimensionless number or a label.
    doc : str
        What it holds.
    """

    name: str
    shape: tuple[str, ...]
    dtype: str
    unit: str
    doc: str


#: Every array of a chunk file (docs/study.md, "Drive-by data set"), labels first.
SCHEMA: tuple[Field, ...] = (
    Field("seed", ("B",), "int64", "-", "road seed (and sensor-noise key) of the crossing"),
    Field("scenario", ("B",), "int64", "-", "index of the damage scenario"),
    Field("severity", ("B",), "float64", "-", "stiffness reduction r of the zone (0: undamaged)"),
    Field("damage_fraction", ("B",), "float64", "-", "zone centre / span length (nan: none)"),
    Field("damage_position", ("B",), "float64", "m", "zone centre on the deck (nan: none)"),
    Field("damage_length", ("B",), "float64", "m", "zone length (0: undamaged)"),
    Field("mass_change", ("B",), "float64", "-", "fractional mass change of the zone"),
    Field("vehicle", ("B",), "str", "-", "vehicle name"),
    Field("road_class", ("B",), "str", "-", "'smooth' or the ISO 8608 class of gd"),
    Field("gd", ("B",), "float64", "m^3", "road roughness G_d(n0)"),
    Field("speed", ("B",), "float64", "m/s", "constant speed"),
    Field(
        "bridge_frequencies",
        ("B", "n_f"),
        "float64",
        "Hz",
        "FE natural frequencies of the scenario's (damaged) bridge, ascending",
    ),
    Field("daf", ("B",), "float64", "-", "1 + IM of the deflection at midspan of span 1 (§8)"),
    Field(
        "vehicle_acceleration",
        ("B", "N_r", "n_v"),
        "float64",
        "m/s^2",
        "acceleration of each vehicle DOF, upward (rad/s^2 on a pitch DOF: dof_units), "
        "sensor noise added if asked",
    ),
    Field(
        "contact_deflection",
        ("B", "N_r", "n"),
        "float64",
        "m",
        "deck deflection under each axle, downward (0 off the deck)",
    ),
    Field("road_elevation", ("B", "N_r", "n"), "float64", "m", "road under each axle, upward"),
    Field("time", ("N_r",), "float64", "s", "time of each sample from the start of the crossing"),
    Field(
        "position",
        ("N_r",),
        "float64",
        "m",
        "front-axle position, 0 at the deck entrance (-approach_length + speed x time)",
    ),
    Field("sampling_rate", (), "float64", "Hz", "1 / (record_interval dt)"),
    Field("bridge_length", (), "float64", "m", "deck length L"),
    Field("axle_offsets", ("n",), "float64", "m", "distance of each axle behind the front one"),
    Field(
        "contact_dofs",
        ("n",),
        "int64",
        "-",
        "index (of the n_v DOFs) of each axle's hop (its body's where the axle has no mass)",
    ),
    Field("dof_names", ("n_v",), "str", "-", "name of each vehicle DOF"),
    Field("dof_units", ("n_v",), "str", "-", "unit of each DOF's acceleration"),
    Field("vehicle_frequencies", ("n_v",), "float64", "Hz", "the vehicle's rigid-road modes"),
    Field("static_axle_loads", ("n",), "float64", "N", "static axle loads, front to rear"),
    Field("meta", (), "str", "-", "JSON: format, data set hash, chunk index, units by key"),
)


@dataclass(frozen=True)
class DrivebyChunk:
    """Seeds of one cell computed in one batched ``simulate`` call, written as one file.

    Attributes
    ----------
    index : int
        Position in :func:`plan_driveby_chunks` (canonical order).
    cell : DrivebyCell
        Its cell (scenario, vehicle, level, speed).
    seeds : tuple of int
        The crossings' road seeds.
    """

    index: int
    cell: DrivebyCell
    seeds: tuple[int, ...]

    @property
    def file_name(self) -> str:
        """``chunk-00012.npz``."""
        return f"chunk-{self.index:05d}.npz"


def plan_driveby_chunks(config: DrivebyConfig) -> list[DrivebyChunk]:
    """Plan the data set's chunks in canonical order, a fixed function of the config.

    Parameters
    ----------
    config : DrivebyConfig
        The data set.

    Returns
    -------
    list of DrivebyChunk
        Each cell's seeds in runs of ``chunk_size`` (default up to
        :data:`DEFAULT_DRIVEBY_CHUNK`), cells in :attr:`DrivebyConfig.cells` order.
    """
    size = config.chunk_size or DEFAULT_DRIVEBY_CHUNK
    out: list[DrivebyChunk] = []
    for cell in config.cells:
        for start in range(0, len(cell.seeds), size):
            out.append(DrivebyChunk(len(out), cell, cell.seeds[start : start + size]))
    return out


def driveby_chunk_spec(
    config: DrivebyConfig, chunk: DrivebyChunk, threads: int | None = 1
) -> dict[str, Any]:
    """Describe a chunk plainly (picklable) for :func:`compute_driveby_chunk`.

    Parameters
    ----------
    config : DrivebyConfig
        The data set.
    chunk : DrivebyChunk
        The chunk.
    threads : int or None
        BLAS threads while it runs (None: the library's setting).

    Returns
    -------
    dict
        Everything the crossings and their labels need, plain values.
    """
    s, c = chunk.cell.scenario, chunk.cell
    return {
        "chunk": chunk.index,
        "bridge": config.scenario_bridge(s),
        "vehicle": config.vehicle_table(c.vehicle),
        "simulate": {
            "speed": c.speed,
            "road": {"gd": c.gd},
            "seeds": list(chunk.seeds),
            "approach_length": config.approach_length,
            "record": list(RECORDS),
            "record_interval": config.record_interval,
            "sensor_noise": config.sensor_noise,
            "noise_seed": config.noise_seed,
            "blas_threads": threads,
            **config.solver(),
        },
        "frequencies": config.frequencies,
        "labels": {
            "scenario": s.index,
            "severity": s.severity,
            "damage_fraction": s.fraction,
            "damage_position": s.position,
            "damage_length": s.length,
            "mass_change": s.mass_change,
            "vehicle": c.vehicle,
            "road_class": road_class_of(c.gd),
            "gd": c.gd,
            "speed": c.speed,
        },
    }


def dof_labels(vehicle: Any) -> tuple[list[str], list[str]]:
    """Names and acceleration units of a vehicle's DOFs, in the records' order.

    Independent axles: ``body<i>``, ``axle<i>`` per axle (``body<i>`` alone where the axle
    has no mass of its own); rigid bodies: ``bounce``, ``pitch`` (rad/s^2), a trailer's
    ``trailer_pitch`` (rad/s^2), then ``axle<i>``.
    """
    nv = int(vehicle.n_dofs)
    if getattr(vehicle, "rigid", False):
        names = ["bounce", "pitch"] + (["trailer_pitch"] if vehicle.n_bodies > 1 else [])
        names += [f"axle{i}" for i in range(vehicle.n_axles)]
    else:
        names = [""] * nv
        for i, (b, a) in enumerate(zip(vehicle.body_dof, vehicle.contact_dof, strict=True)):
            names[int(b)] = f"body{i}"
            if a != b:
                names[int(a)] = f"axle{i}"
    if len(names) != nv or "" in names:  # pragma: no cover - a vehicle kind added later
        names = [f"dof{i}" for i in range(nv)]
    units = ["rad/s^2" if "pitch" in n else "m/s^2" for n in names]
    return names, units


def compute_driveby_chunk(spec: dict[str, Any]) -> dict[str, Any]:
    """Run a chunk's crossings and return its labelled arrays (:data:`SCHEMA`, but ``meta``).

    A module-level function of a plain dict, so that Dask can ship it to a worker.

    Parameters
    ----------
    spec : dict
        From :func:`driveby_chunk_spec`.

    Returns
    -------
    dict
        ``"chunk"`` (its index) and ``"arrays"``: every :data:`SCHEMA` key but ``meta``.
    """
    sim = spec["simulate"]
    # the model simulate builds (cached): its bridge is build_bridge(spec["bridge"]) as built
    model = build_model(
        spec["bridge"], spec["vehicle"], {"dt": sim["dt"], "backend": sim["backend"]}
    )
    bridge, vehicle = model.bridge, model.vehicle
    r = simulate(bridge=spec["bridge"], vehicle=spec["vehicle"], **sim)
    B = len(r)
    labels = spec["labels"]
    names, units = dof_labels(vehicle)
    arrays: dict[str, np.ndarray] = {"seed": np.asarray(r.seeds, dtype=np.int64)}
    for key in ("scenario",):
        arrays[key] = np.full(B, labels[key], dtype=np.int64)
    for key in ("severity", "damage_fraction", "damage_position", "damage_length"):
        arrays[key] = np.full(B, labels[key], dtype=np.float64)
    arrays["mass_change"] = np.full(B, labels["mass_change"], dtype=np.float64)
    arrays["vehicle"] = np.array([labels["vehicle"]] * B, dtype=np.str_)
    arrays["road_class"] = np.array([labels["road_class"]] * B, dtype=np.str_)
    for key in ("gd", "speed"):
        arrays[key] = np.full(B, labels[key], dtype=np.float64)
    freqs = bridge.natural_frequencies(spec["frequencies"])
    arrays["bridge_frequencies"] = np.repeat(freqs[None, :], B, axis=0)
    arrays["daf"] = np.asarray(r.daf, dtype=np.float64)
    arrays["vehicle_acceleration"] = r.vehicle_acceleration
    arrays["contact_deflection"] = r.contact_deflection
    arrays["road_elevation"] = r.road_elevation
    arrays["time"] = r.time
    arrays["position"] = r.position[0].copy()  # constant speed: the same for every crossing
    arrays["sampling_rate"] = np.float64(1.0 / (sim["record_interval"] * sim["dt"]))
    arrays["bridge_length"] = np.float64(bridge.length)
    arrays["axle_offsets"] = np.asarray(vehicle.axle_offsets, dtype=np.float64)
    arrays["contact_dofs"] = np.asarray(vehicle.contact_dof, dtype=np.int64)
    arrays["dof_names"] = np.array(names, dtype=np.str_)
    arrays["dof_units"] = np.array(units, dtype=np.str_)
    arrays["vehicle_frequencies"] = np.asarray(vehicle.natural_frequencies(), dtype=np.float64)
    arrays["static_axle_loads"] = np.asarray(r.static_axle_loads, dtype=np.float64)
    return {"chunk": spec["chunk"], "arrays": arrays}
