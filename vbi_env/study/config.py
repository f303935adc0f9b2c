"""Configuration of the Monte Carlo impact-factor study: :class:`StudyConfig`, presets, TOML.

A study is a grid of roughness levels x road conventions x speeds, each cell run with the same
``profiles`` road profiles (common random numbers: profile j of every cell uses seed
``seed + j``, so the phases of the harmonics are the same at every roughness level and in every
convention, and only their amplitudes change). Everything else is a ``vbi/Crossing-v0`` config
(the ``env`` table): bridge, vehicle, road template (harmonics, band, waviness, patch length),
approach length, solver, monitors, ... (``docs/envs.md``).

TOML layout (``examples/paper_table3.toml`` documents every key)::

    [study]
    preset = "paper-table3"        # optional: start from a preset, override below
    levels = [0, 32e-6, 128e-6]    # G_d(n0) or the paper's S_r (m^3); "smooth" or "A".."H" too
    conventions = ["iso"]          # or "all"
    speeds = [10.0]                # m/s; strings such as "10 km/h" are accepted
    profiles = 100
    seed = 0

    [env]                          # any vbi/Crossing-v0 key except speed and road gd/convention
    approach_length = 0.0
    [env.road]
    harmonics = 1000

Study defaults that differ from the env's: ``decision_interval`` = 256 dt (the core's own
chunk length, where the batched loop is fastest) and ``backend = "numpy"`` (see
:data:`STUDY_BACKEND`); both can be set in ``[env]``.

The ``[study]`` keys are declared once each (:func:`vbi_env.config.declare.param`: default,
unit, allowed values, doc; ``docs/envs.md`` shows their table) and validated by the generic
pass over the declarations: a bad value raises :class:`~vbi_env.errors.ConfigError` naming the
field, the value and what is allowed; an unknown key names the nearest valid one.
"""

from __future__ import annotations

import copy
import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vbi_env.config.canonical import canonical_json
from vbi_env.config.declare import declared, keys_of, param, validate_declared
from vbi_env.config.platoon import check_platoons, platoon_label
from vbi_env.core import build_model
from vbi_env.envs.config import CrossingConfig
from vbi_env.errors import (
    ConfigError,
    check_keys,
    fail,
)
from vbi_env.study.env_table import (
    CELL_ROAD_KEYS,
    check_env,
    check_env_cells,
    crossing_defaults,
    merge_env,
)
from vbi_env.study.presets import FIELD_SPEEDS, PAPER_LEVELS, PRESETS, QUICK_PROFILES, study_preset
from vbi_env.study.sections import (
    Pair,
    Section,
    check_points,
    check_responses,
    check_sections,
    plan_sections,
)
from vbi_env.study.traffic_config import (
    TrafficCase,
    case_studies,
    check_meeting,
    check_traffic,
    check_traffic_cells,
    check_traffic_study,
    n_cases,
)
from vbi_env.study.values import (
    CONVENTIONS,
    check_conventions,
    check_levels,
    check_name,
    check_speeds,
    parse_speed,
    road_class_of,
)

try:
    import tomllib  # Python >= 3.11
except ImportError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

__all__ = [
    "CONVENTIONS",
    "FIELD_SPEEDS",
    "PAPER_LEVELS",
    "PRESETS",
    "QUICK_PROFILES",
    "STUDY_KEYS",
    "StudyConfig",
    "load_config",
    "parse_speed",
    "preset",
    "road_class_of",
]

#: Upper bound on ``study.profiles`` (crossings per cell), and on the crossings of a study
MAX_PROFILES_PER_CELL = 1_000_000
MAX_CROSSINGS = 10_000_000

#: Integrator steps per env ``step`` in study rollouts (decision_interval = this x dt): about
#: the core's own chunk length, where the batched loop is fastest (scripts/bench_study.py).
ROLLOUT_STEPS = 256
#: Solver backend of study rollouts unless ``env.backend`` says otherwise: the batched numpy
#: GEMM path (one GEMM per step for the whole chunk; what a lock-step Crossing-v0 batch uses
#: at any size with "numpy"), so a study never waits for numba to compile its kernel on a
#: fresh machine ("auto" would use the compiled kernel for chunks of <= 16 crossings).
STUDY_BACKEND = "numpy"
#: Version of the results layout (runs.csv/summary.csv columns); part of the study hash.
#: 2: responses and points (summary.csv's response, point, x and interval columns).
FORMAT_VERSION = 2

# ---------------------------------------------------------------------------------------------
# the study config
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=True)
class StudyConfig:
    """A Monte Carlo impact-factor study.

    Immutable; build it with :meth:`from_dict`, :func:`preset` or :func:`load_config`.
    The ``[study]`` keys are declared once each below (default, unit, allowed values, doc);
    ``env`` holds the ``vbi/Crossing-v0`` config overrides (plain values, as in TOML).
    """

    name: str = param(
        "custom",
        doc="a label (not part of the hash)",
        kind="rule",
        check=check_name,
        allowed="a non-empty string (stripped)",
    )
    description: str = param("", doc="a description (not part of the hash)", kind="text")
    levels: tuple[float, ...] = param(
        PAPER_LEVELS,
        doc="roughness levels G_d(n0) (the paper's S_r; 0: smooth road)",
        unit="m^3",
        kind="rule",
        check=check_levels,
        allowed="a list of distinct values >= 0, 'smooth' or 'A' ... 'H' (geometric mean)",
    )
    conventions: tuple[str, ...] = param(
        ("iso",),
        doc="road conventions of the PSD formula; 'all' expands to every one",
        kind="rule",
        check=check_conventions,
        allowed=f"a list of {', '.join(repr(c) for c in CONVENTIONS)}, or 'all'",
    )
    speeds: tuple[float, ...] = param(
        (10.0,),
        doc="constant truck speeds",
        unit="m/s",
        kind="rule",
        check=check_speeds,
        allowed="a list of distinct speeds > 0; strings such as '10 km/h' too",
    )
    profiles: int = param(
        100,
        doc="road profiles per cell; profile j has seed `seed + j` in every cell",
        kind="int",
        low=1,
        high=MAX_PROFILES_PER_CELL,
    )
    seed: int = param(0, doc="seed of the first profile", kind="int", low=0)
    chunk_size: int | None = param(
        None,
        doc="crossings per vector-env rollout, the unit of work of resume and Dask (None: up "
        "to 100 profiles of a cell)",
        kind="int",
        low=1,
        optional=True,
    )
    responses: tuple[str, ...] = param(
        ("deflection",),
        doc="responses whose 1+IM is reported, each with its own static reference "
        "('deflection', 'moment'; 'all': both)",
        kind="rule",
        check=check_responses,
        allowed="a list of 'deflection' and 'moment', or 'all'",
    )
    points: Any = param(
        "auto",
        doc="deck sections reported: 'auto' (the primary point for deflection alone, else "
        "'standard'), 'primary', 'standard' (midspans, link slabs, beside interior supports) "
        "or a list of section names and deck positions",
        unit="m",
        kind="rule",
        check=check_points,
        allowed="'auto', 'primary', 'standard', or a list of standard section names and deck "
        "positions (m)",
    )
    platoons: tuple[dict[str, Any], ...] = param(
        (),
        doc="several vehicles on the deck: one platoon table each (vehicles, headway in m), "
        "each run as its own study in a folder of its own, reported side by side (empty: the "
        "env's vehicle alone)",
        unit="m",
        kind="rule",
        check=check_platoons,
        allowed="a list of platoon tables {vehicles = [...], headway = [...]}",
    )
    traffic: tuple[dict[str, Any], ...] = param(
        (),
        doc="one traffic case for every cell, run through simulate(traffic=...): entries "
        "{vehicle, position (m, front axle at t = 0), speed (m/s, signed), acceleration "
        "(m/s^2)}; the study's one speed labels the rows (default: the first entry's |speed|) "
        "(empty: the env's vehicle)",
        unit="m",
        kind="rule",
        check=check_traffic,
        allowed="a list of traffic entries {vehicle, position, speed, acceleration}",
    )
    meeting: dict[str, Any] | None = param(
        None,
        doc="two vehicles crossing in opposite directions, their front axles meeting at chosen "
        "points: each point (and each vehicle alone) at each speed run as a traffic study of its "
        "own, reported side by side (None: no meeting)",
        unit="m",
        kind="rule",
        check=check_meeting,
        optional=True,
        allowed="a table {vehicles = [v1, v2], points = [x_m (m) or section names], "
        "speed_ratio = r, alone = true}, or None",
    )
    paper_reference: bool = param(
        True,
        doc="put the paper's Table 3 beside our statistics",
        kind="flag",
        numpy_bool=False,
    )
    env: Mapping[str, Any] = field(default_factory=dict)

    __hash__ = None  # type: ignore[assignment]  (env is a dict)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], path: str = "config") -> StudyConfig:
        """Build from ``{"study": {...}, "env": {...}}`` (the TOML layout) and validate.

        Parameters
        ----------
        data : Mapping
            The ``study`` table (its keys, or a ``preset`` and keys over it) and the ``env``
            table (``vbi/Crossing-v0`` overrides, plain values).
        path : str
            Name of the source, for the messages.

        Returns
        -------
        StudyConfig
            The validated study.

        Raises
        ------
        ConfigError
            If a key is unknown, in the wrong table, or its value is not allowed.
        """
        if not isinstance(data, Mapping):
            fail(path, data, "expected a mapping with the tables 'study' and 'env'")
        for key in data:
            if key in ("study", "env"):
                continue
            if key in STUDY_KEYS:
                raise ConfigError(f"key {key!r} in {path} belongs in the [study] table")
            if key in crossing_defaults():
                raise ConfigError(f"key {key!r} in {path} belongs in the [env] table")
        check_keys(data, ("study", "env"), path)
        study = data.get("study", {})
        env = data.get("env", {})
        check_keys(study, STUDY_KEYS, f"{path}.study")
        if not isinstance(env, Mapping):
            fail(f"{path}.env", env, "expected a table (dict) of vbi/Crossing-v0 keys")
        base: dict[str, Any] = {}
        if "preset" in study:
            base = study_preset(study["preset"], f"{path}.study.preset")
        merged_study = {**base.get("study", {}), **{k: v for k, v in study.items()}}
        merged_study.pop("preset", None)
        merged_env = merge_env(base.get("env", {}), env)
        return cls._build(merged_study, merged_env, path)

    @classmethod
    def _build(cls, study: Mapping[str, Any], env: Mapping[str, Any], path: str) -> StudyConfig:
        values = validate_declared(cls, study, f"{path}.study")
        env = check_env(env, f"{path}.env")
        check_traffic_study(values, "speeds" in study, env, path)
        cfg = cls(**values, env=env)
        cfg.validate_cells(path)
        return cfg

    def replace(self, **changes: Any) -> StudyConfig:
        """Return a validated copy with ``changes`` (study keys, plain values; ``env`` merged)."""
        study = self.study_dict()
        env = dict(self.env)
        for key, value in changes.items():
            if key == "env":
                env = merge_env(env, value)
            else:
                check_keys({key: value}, [k for k in STUDY_KEYS if k != "preset"], "study")
                study[key] = value
        return type(self)._build(study, env, "config")

    def quick(self) -> StudyConfig:
        """Return the quick version: at most :data:`QUICK_PROFILES` profiles a cell, ``-quick``."""
        if self.name.endswith("-quick"):
            return self.replace(profiles=min(self.profiles, QUICK_PROFILES))
        extra = {}  # a preset's quick twin may thin its platoons too
        if self.name in PRESETS and f"{self.name}-quick" in PRESETS:
            twin = PRESETS[f"{self.name}-quick"]["study"]
            desc = twin["description"]
            extra.update({k: twin[k] for k in ("platoons", "meeting") if k in twin})
        else:
            desc = f"{self.description} (quick: {QUICK_PROFILES} profiles per cell)".strip()
        return self.replace(
            profiles=min(self.profiles, QUICK_PROFILES),
            name=f"{self.name}-quick",
            description=desc,
            **extra,
        )

    # ------------------------------------------------------------------ views
    def study_dict(self) -> dict[str, Any]:
        """Return the ``[study]`` table (plain values)."""
        out = {}
        for d in declared(type(self)):
            value = getattr(self, d.name)
            out[d.key] = list(value) if isinstance(value, tuple) else value
        return out

    def to_dict(self) -> dict[str, Any]:
        """``{"study": ..., "env": ...}``: the config as given (``from_dict`` round-trips it)."""
        study = self.study_dict()
        if study["chunk_size"] is None:
            del study["chunk_size"]
        for key in ("platoons", "traffic", "meeting"):  # absent unless given
            if not study[key]:
                del study[key]
        return {"study": study, "env": copy.deepcopy(dict(self.env))}

    @property
    def seeds(self) -> tuple[int, ...]:
        """Seed of each profile (the same in every cell)."""
        return tuple(range(self.seed, self.seed + self.profiles))

    @property
    def cells(self) -> list[tuple[str, int, float, int, float]]:
        """(convention, level index, gd, speed index, speed) of every cell, in study order."""
        return [
            (c, i, gd, j, v)
            for c in self.conventions
            for i, gd in enumerate(self.levels)
            for j, v in enumerate(self.speeds)
        ]

    @property
    def n_crossings(self) -> int:
        """Crossings of the whole study (cells x profiles, x platoons or meeting cases if any)."""
        return len(self.cells) * self.profiles * max(1, len(self.platoons)) * n_cases(self.meeting)

    def platoon_studies(self) -> list[tuple[str, StudyConfig]]:
        """(label, study) of each platoon: this study with that platoon as ``env.vehicle``.

        Empty without ``platoons``. Each runs (and resumes) as a study of its own.
        """
        out = []
        for table in self.platoons:
            label = platoon_label(table)
            study = {**self.study_dict(), "platoons": [], "name": f"{self.name}-{label}"}
            env = {**copy.deepcopy(dict(self.env)), "vehicle": copy.deepcopy(table)}
            out.append((label, type(self)._build(study, env, f"config.platoons[{label}]")))
        return out

    def traffic_studies(self) -> list[tuple[TrafficCase, StudyConfig]]:
        """(case, study) of each meeting case, each run in ``out/<label>`` (empty: no meeting).

        :func:`~vbi_env.study.traffic_config.case_studies`.
        """
        return case_studies(self, type(self)._build)

    @property
    def dt(self) -> float:
        """Integrator step of the study's crossings (s)."""
        return float(self.env.get("dt", crossing_defaults()["dt"]))

    def base_env(self) -> dict[str, Any]:
        """Return the env overrides over the study's own defaults.

        The defaults: ``decision_interval`` = :data:`ROLLOUT_STEPS` x dt and ``backend`` =
        :data:`STUDY_BACKEND`.
        """
        env = copy.deepcopy(dict(self.env))
        env.setdefault("decision_interval", ROLLOUT_STEPS * self.dt)
        env.setdefault("backend", STUDY_BACKEND)
        return env

    def env_kwargs(self, convention: str, gd: float, speed: float) -> dict[str, Any]:
        """``gymnasium.make("vbi/Crossing-v0", **kwargs)`` keywords of one cell.

        ``monitor`` is set when the study's sections add points to the crossings' monitored
        points (after the env's primary point, which stays the primary point).
        """
        env = self.base_env()
        road = dict(env.pop("road", {}) or {})
        road.update(gd=float(gd), convention=convention)
        monitors, _ = self._monitor_plan()
        if monitors is not None:
            env["monitor"] = monitors
        return {**env, "road": road, "speed": float(speed)}

    def _monitor_plan(self) -> tuple[list[float] | None, tuple[Pair, ...]]:
        return plan_sections(self.base_env(), self.points, self.responses)

    @property
    def sections(self) -> list[Section]:
        """The deck sections the study reports (:mod:`vbi_env.study.sections`)."""
        seen: dict[str, Section] = {}
        for p in self.pairs:
            seen.setdefault(p.point, p.section)
        return list(seen.values())

    @property
    def pairs(self) -> tuple[Pair, ...]:
        """Each response at each section that reports it, responses outer (summary order)."""
        return self._monitor_plan()[1]

    @property
    def first_frequency(self) -> float:
        """First natural frequency f1 of the study's bridge (Hz)."""
        env = self.base_env()
        return float(build_model(env.get("bridge")).bridge.natural_frequencies(1)[0])

    def core_kwargs(self, convention: str, gd: float, speed: float) -> dict[str, Any]:
        """``vbi_env.simulate(**kwargs, seeds=...)`` keywords of one cell (same crossings)."""
        kw = self.env_kwargs(convention, gd, speed)
        kw.pop("decision_interval", None)
        if self.traffic:  # each entry gives its vehicle, start and speed
            kw.pop("speed")
            kw["traffic"] = copy.deepcopy(list(self.traffic))
        return kw

    def resolved_env(self) -> dict[str, Any]:
        """Every env key with its value (defaults filled in) for a placeholder cell."""
        kw = self.env_kwargs(self.conventions[0], 0.0, self.speeds[0])
        out = CrossingConfig.from_kwargs(**kw).to_dict()
        out.pop("speed", None)
        road = out.get("road", {})
        for key in CELL_ROAD_KEYS:
            road.pop(key, None)
        return out

    def fingerprint(self) -> dict[str, Any]:
        """Return what the results depend on: the study keys that change them, the resolved env."""
        study = self.study_dict()
        for key in ("name", "description", "paper_reference"):
            study.pop(key)
        for key in ("platoons", "traffic", "meeting"):  # the hashes of studies without them
            if not study[key]:  # stay as they were
                del study[key]
        return {"format": FORMAT_VERSION, "study": study, "env": self.resolved_env()}

    @property
    def hash(self) -> str:
        """SHA-256 (hex, 16 chars) of :meth:`fingerprint`: equal hashes, equal results."""
        text = canonical_json(self.fingerprint(), non_finite="literal")
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def validate_cells(self, path: str = "config") -> None:
        """Build every cell's env config and check what the runs would refuse.

        A ConfigError comes before anything runs: the study's size, monitors where the DAF is
        undefined, dt against the model, and each cell's step count and road table (of each
        platoon's study too).
        """
        if self.n_crossings > MAX_CROSSINGS:
            fail(
                f"{path}.study.profiles",
                self.profiles,
                f"the study would run {self.n_crossings:,} crossings (at most {MAX_CROSSINGS:,}); "
                "use fewer profiles, levels, conventions or speeds",
            )
        check_sections(self.base_env(), self.points, self.responses, path)
        self.platoon_studies()  # each platoon's study is validated as it is built
        if self.meeting:  # each case's study is validated as it is built
            self.traffic_studies()
        elif self.traffic:
            check_traffic_cells(self, path)
        else:
            check_env_cells(self, path)

    def describe(self) -> str:
        """One line: name, grid size and seeds."""
        platoons = f"{len(self.platoons)} platoon(s) x " if self.platoons else ""
        if self.meeting:
            platoons = f"{n_cases(self.meeting)} traffic case(s) x "
        return (
            f"{self.name}: {platoons}{len(self.levels)} level(s) x {len(self.conventions)} "
            f"convention(s) x {len(self.speeds)} speed(s) x {self.profiles} profile(s) = "
            f"{self.n_crossings} crossings, seeds {self.seed}..{self.seed + self.profiles - 1}"
        )


#: Keys of the ``[study]`` table.
STUDY_KEYS: tuple[str, ...] = ("preset", *keys_of(StudyConfig))


# ---------------------------------------------------------------------------------------------
# presets
# ---------------------------------------------------------------------------------------------


def preset(name: str) -> StudyConfig:
    """Return the :class:`StudyConfig` of a named preset.

    Parameters
    ----------
    name : str
        A key of :data:`PRESETS`, e.g. ``"paper-table3"``.

    Returns
    -------
    StudyConfig
        The validated study.

    Raises
    ------
    ConfigError
        If ``name`` is not a preset.
    """
    return StudyConfig.from_dict({"study": {"preset": name}}, path=f"preset {name!r}")


def load_config(path: str | Path) -> StudyConfig:
    """Read a study TOML file (``[study]`` and ``[env]`` tables) and validate it.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    StudyConfig
        The validated study.

    Raises
    ------
    ConfigError
        If the file cannot be read, is not valid TOML or holds a bad setting.
    """
    p = Path(path)
    try:
        text = p.read_bytes()
    except OSError as err:
        raise ConfigError(f"config = {str(p)!r} is not allowed: cannot read it ({err})") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ConfigError(f"config = {str(p)!r} is not valid TOML: {err}") from None
    return StudyConfig.from_dict(data, path=p.name)


def coerce_config(config: Any) -> StudyConfig:
    """Return a StudyConfig from itself, a preset name, a TOML path or a ``{"study", "env"}``."""
    if isinstance(config, StudyConfig):
        return config
    if config is None:
        return preset("paper-table3")
    if isinstance(config, Path) or (isinstance(config, str) and config.endswith(".toml")):
        return load_config(config)
    if isinstance(config, str):
        return preset(config)
    if isinstance(config, Mapping):
        return StudyConfig.from_dict(config)
    fail("config", config, "must be a StudyConfig, a preset name, a .toml path or a dict")
    raise AssertionError  # pragma: no cover
