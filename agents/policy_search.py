"""Structured policy search: CMA-ES over the few parameters of an expert-shaped causal policy.

The learned row of the v2 suite. The policy families (:data:`FAMILIES`) are the experts of
:mod:`agents.experts` with free parameters:

- ``speed-control`` (:class:`SearchedSpeedPolicy`): hold the initial speed for the
  estimation distance d (m), then hold v_set = interp(z; v_A, v_B, v_C, v_D) + k (p - 0.5),
  z the estimator's posterior mean road-class index (A = 0 ... D = 3, the committed
  calibration's :class:`~agents.experts.RoughnessEstimator`), p the payload fraction
  (observed in ``"full"``, the estimator's posterior mean in ``"onboard"``); parameters
  v_A ... v_D (m/s), k (m/s per unit payload fraction), d (m); start: the calibrated table's
  class means, k = 0, d = the calibration's.
- ``braking`` (:class:`~agents.experts.BrakingExpert`): deceleration (m/s^2), margin (m/s),
  lead (m), release time (s); start: :data:`agents.experts.BRAKING_DEFAULTS`.

Protocol of a run (:func:`train`): CMA-ES (``cma``) in the parameters scaled to [0, 1] by
their bounds (``bounds`` [0, 1], sigma0 :data:`SIGMA0`, its normal samples from a generator
seeded 1 + run seed), maximising the mean return over the generation's TRAINING episodes:
fresh each generation (env seeds < 20 000 and road classes drawn from the run seed and the
generation), the same for every candidate of the generation (common random numbers); the
candidates of one generation run as one native vector-env batch. After each generation's
update the CMA-ES mean is evaluated on fixed VALIDATION episodes (``validation_episodes``
per road class): the learning curve, with the wall time; the parameters of the best
validation return (the start included, generation 0) are the run's model. State (the CMA-ES
object, curve, best) is saved after every generation
(``<out>/cmaes_<task>_<observation>_s<seed>.json`` and ``.pkl``): a run started again with
the same settings (``generations`` may grow) continues where it stopped.

:func:`load_policy` turns a run's JSON into a batched policy; command line:
``scripts/train_policy_search.py``.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.experts import (
    BRAKING_BOUNDS,
    BRAKING_DEFAULTS,
    OBSERVATION_MODES,
    SPEED_CONTROL_DATA,
    TASK_IDS,
    BrakingExpert,
    EnvView,
    RoughnessEstimator,
    SpeedControlExpert,
)
from agents.oracle import constant_grid
from agents.rollout_v1 import policy_controller, run_batch
from agents.suite_v1 import ROADS, SEED_SETS, episode_seeds, provenance

__all__ = [
    "FAMILIES",
    "SIGMA0",
    "SearchSettings",
    "SearchedSpeedPolicy",
    "centre_parameters",
    "load_policy",
    "make_policy",
    "run_path",
    "train",
]

#: training env seeds are below this one (the validation set's first)
TRAINING_SEED_END = SEED_SETS["validation"]
#: CMA-ES initial step size, in the [0, 1]-scaled parameters
SIGMA0 = 0.2
#: per task: parameter names, lower and upper bounds (SI units: m/s, m/s^2, m)
FAMILIES: dict[str, dict[str, tuple[float, float]]] = {
    "speed-control": {
        "v_A": (4.0, 20.0),
        "v_B": (4.0, 20.0),
        "v_C": (4.0, 20.0),
        "v_D": (4.0, 20.0),
        "payload_slope": (-8.0, 8.0),
        "estimation_distance": (5.0, 60.0),
    },
    "braking": dict(BRAKING_BOUNDS),
}


class SearchedSpeedPolicy(SpeedControlExpert):
    """The speed-control family: v_set = interp(z; v_A ... v_D) + k (p - 0.5) (see module).

    Parameters
    ----------
    view : EnvView
        The speed-control env's view.
    estimator : RoughnessEstimator
        The road-class estimator.
    class_speeds : sequence of float
        v_A ... v_D (m/s) at z = 0 ... 3.
    payload_slope : float
        k (m/s per unit payload fraction).
    estimation_distance : float
        d (m).
    """

    def __init__(
        self,
        view: EnvView,
        estimator: RoughnessEstimator,
        class_speeds: Sequence[float],
        payload_slope: float,
        estimation_distance: float,
    ):
        cs = np.asarray(class_speeds, dtype=float)
        if cs.shape != (4,):
            raise ValueError(f"class_speeds = {cs.tolist()!r} is not allowed: must be 4 speeds")
        table = np.repeat(cs[:, None], len(estimator.payload_levels), axis=1)
        super().__init__(view, estimator, table, estimation_distance)
        self.class_speeds = cs
        self.payload_slope = float(payload_slope)

    def _choose(self, rows, est, payload):
        p = est["payload"] if payload is None else payload
        v = np.interp(est["roughness"], np.arange(4.0), self.class_speeds)
        v = v + self.payload_slope * (p - 0.5)
        am = self.view.action_map
        return np.clip(v, am.min_speed + 0.5, am.max_speed - 0.5)


def _calibration(data: str | Path | Mapping[str, Any] | None) -> dict[str, Any]:
    if data is None or isinstance(data, str | Path):
        return json.loads(Path(data or SPEED_CONTROL_DATA).read_text(encoding="utf-8"))
    return dict(data)


def centre_parameters(task: str) -> dict[str, float]:
    """The uninformed start: every parameter at the middle of its bounds (:data:`FAMILIES`)."""
    if task not in FAMILIES:
        raise ValueError(f"task = {task!r} is not allowed: must be one of {', '.join(FAMILIES)}")
    return {k: 0.5 * (lo + hi) for k, (lo, hi) in FAMILIES[task].items()}


def start_parameters(task: str, observation: str, calibration: Any = None) -> dict[str, float]:
    """The search's start: the experts' calibrated parameters (see the module docstring)."""
    if task == "braking":
        return dict(BRAKING_DEFAULTS)
    cal = _calibration(calibration)
    table = np.asarray(cal["modes"][observation]["speeds"], dtype=float)
    out = {f"v_{c}": float(v) for c, v in zip(ROADS, table.mean(axis=1), strict=True)}
    return {**out, "payload_slope": 0.0, "estimation_distance": float(cal["estimation_distance"])}


def make_policy(
    task: str,
    observation: str,
    params: Mapping[str, float],
    *,
    view: EnvView | None = None,
    estimator: RoughnessEstimator | Mapping[str, Any] | None = None,
) -> Callable[[np.ndarray], np.ndarray]:
    """The batched policy of a family's parameters (``estimator``: speed-control only,
    default the committed calibration's of ``observation``)."""
    if task not in FAMILIES:
        raise ValueError(f"task = {task!r} is not allowed: must be one of {', '.join(FAMILIES)}")
    missing = set(FAMILIES[task]) - set(params)
    if missing:
        raise ValueError(
            f"params = {dict(params)!r} are not allowed: missing {', '.join(sorted(missing))}"
        )
    view = view or EnvView.for_task(task, observation)
    p = {k: float(params[k]) for k in FAMILIES[task]}
    if task == "braking":
        return BrakingExpert(view, **p)
    if estimator is None:
        estimator = _calibration(None)["modes"][observation]["estimator"]
    if not isinstance(estimator, RoughnessEstimator):
        estimator = RoughnessEstimator.from_dict(estimator)
    return SearchedSpeedPolicy(
        view,
        estimator,
        [p[f"v_{c}"] for c in ROADS],
        p["payload_slope"],
        p["estimation_distance"],
    )


@dataclasses.dataclass(frozen=True)
class SearchSettings:
    """The budget of one run.

    Parameters
    ----------
    generations : int
        CMA-ES generations (>= 1).
    popsize : int
        Candidates per generation (>= 2).
    episodes : int
        Training episodes per generation, shared by its candidates (>= 1).
    validation_episodes : int
        Validation episodes per road class (>= 1), the same every generation.

    The defaults are a run of about 10 min on this 2-core machine (shared with other work):
    measured 7.5 s per generation on ``speed-control`` and 4.5 s on ``braking`` at these
    sizes (10 x 64 training + 100 validation rows per batch), plus about 20 s for
    generation 0 (the start's validation return and the constant-speed reference).
    """

    generations: int = 60
    popsize: int = 10
    episodes: int = 64
    validation_episodes: int = 25

    def __post_init__(self) -> None:
        """Refuse budgets out of range."""
        for name, low in (("generations", 1), ("popsize", 2), ("episodes", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} = {value!r} is not allowed: must be an integer >= {low}")
        v = self.validation_episodes
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 2500:
            raise ValueError(
                f"validation_episodes = {v!r} is not allowed: must be an integer in [1, 2500]"
            )


def run_path(out_dir: str | Path, task: str, observation: str, seed: int) -> Path:
    """The run's JSON file: ``<out_dir>/cmaes_<task>_<observation>_s<seed>.json``."""
    return Path(out_dir) / f"cmaes_{task}_{observation}_s{int(seed)}.json"


class _Blocks:
    """Several batched policies, each on its own consecutive block of rows."""

    def __init__(self, policies: Sequence[Any], sizes: Sequence[int]):
        self.policies, self.edges = list(policies), np.cumsum([0, *sizes])

    def reset(self, n: int) -> None:
        for p, lo, hi in zip(self.policies, self.edges[:-1], self.edges[1:], strict=True):
            p.reset(int(hi - lo))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        e = self.edges
        return np.concatenate(
            [p(obs[e[i] : e[i + 1]]) for i, p in enumerate(self.policies)], axis=0
        )


class _Randn:
    """CMA-ES's normal samples from a generator of its own (picklable, so a run resumes)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def _training_episodes(seed: int, generation: int, n: int) -> tuple[list[int], list[str]]:
    rng = np.random.default_rng([int(seed), int(generation), 27])
    seeds = rng.choice(TRAINING_SEED_END, size=n, replace=False)
    roads = rng.choice(ROADS, size=n)
    return [int(s) for s in seeds], [str(r) for r in roads]


def _validation_episodes(n: int) -> tuple[list[int], list[str]]:
    seeds, roads = [], []
    for r in ROADS:
        s = episode_seeds("validation", r, n)
        seeds += s
        roads += [r] * n
    return seeds, roads


def _to_params(names, lo, hi, z) -> dict[str, float]:
    x = lo + np.clip(np.asarray(z, dtype=float), 0.0, 1.0) * (hi - lo)
    return {k: float(v) for k, v in zip(names, x, strict=True)}


def train(
    task: str,
    observation: str,
    seed: int,
    settings: SearchSettings = SearchSettings(),
    *,
    out_dir: str | Path | None = None,
    start: Mapping[str, float] | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """One CMA-ES run (see the module docstring); resumes from ``out_dir`` where it can.

    Parameters
    ----------
    task : str
        ``"speed-control"`` or ``"braking"``.
    observation : str
        ``"full"`` or ``"onboard"``.
    seed : int
        Run seed (>= 0): CMA-ES seed 1 + seed and the training episodes' draws.
    settings : SearchSettings
        The budget.
    out_dir : path, optional
        Where the state is saved after every generation (None: not saved).
    start : mapping, optional
        Start parameters (default :func:`start_parameters`).

    Returns
    -------
    dict
        The run's record (what the JSON holds): ``task``, ``observation``, ``seed``,
        ``settings``, ``bounds``, ``start``, ``best`` (parameters of the best validation
        return), ``best_validation_return``, ``curve`` (per generation: ``generation``,
        ``train_episodes`` so far, ``train_best``, ``train_mean`` (mean returns of the best and
        of all candidates), ``validation_return`` of the CMA-ES mean after the update, its
        ``params``, ``wall_s``), ``reference`` (best single constant speed on the validation
        episodes), ``estimator`` (speed-control) and provenance.
    """
    import cma

    if task not in FAMILIES:
        raise ValueError(f"task = {task!r} is not allowed: must be one of {', '.join(FAMILIES)}")
    if observation not in OBSERVATION_MODES:
        raise ValueError(
            f"observation = {observation!r} is not allowed: must be one of "
            f"{', '.join(OBSERVATION_MODES)}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed = {seed!r} is not allowed: must be an integer >= 0")
    say = log or (lambda m: None)
    names = list(FAMILIES[task])
    lo = np.array([FAMILIES[task][k][0] for k in names])
    hi = np.array([FAMILIES[task][k][1] for k in names])
    view = EnvView.for_task(task, observation)
    cfg = {"observation": observation}
    estimator = None
    if task == "speed-control":
        estimator = _calibration(None)["modes"][observation]["estimator"]
    start = dict(start or start_parameters(task, observation))
    vseeds, vroads = _validation_episodes(settings.validation_episodes)
    path = None if out_dir is None else run_path(out_dir, task, observation, seed)
    key = {"task": task, "observation": observation, "seed": seed, "start": start}
    key["settings"] = dataclasses.asdict(settings)

    def build(params):
        return make_policy(task, observation, params, view=view, estimator=estimator)

    record: dict[str, Any] | None = None
    if path is not None and path.exists() and path.with_suffix(".pkl").exists():
        old = json.loads(path.read_text(encoding="utf-8"))
        same = all(old.get(k) == v for k, v in key.items() if k != "settings")
        same = same and {k: v for k, v in old["settings"].items() if k != "generations"} == {
            k: v for k, v in key["settings"].items() if k != "generations"
        }
        if same:
            with path.with_suffix(".pkl").open("rb") as fh:
                state = pickle.load(fh)
            es = state["es"]
            record = {**old, "settings": key["settings"]}
            say(f"resuming {path.name} at generation {len(record['curve'])}")
    t0 = time.perf_counter()
    if record is None:
        z0 = (np.array([start[k] for k in names]) - lo) / (hi - lo)
        es = cma.CMAEvolutionStrategy(
            z0.tolist(),
            SIGMA0,
            {
                "popsize": settings.popsize,
                "bounds": [0.0, 1.0],
                "randn": _Randn(seed + 1),
                "verbose": -9,
            },
        )
        # generation 0: the start on the validation episodes, and the reference
        v0 = run_batch(TASK_IDS[task], vseeds, vroads, policy_controller(build(start)), config=cfg)
        speeds = [float(v) for v in (range(6, 19) if task == "speed-control" else range(3, 16))]
        grid = constant_grid(TASK_IDS[task], vseeds, vroads, speeds)["return"].mean(axis=0)
        j = int(np.argmax(grid))
        record = {
            **key,
            "bounds": {k: list(FAMILIES[task][k]) for k in names},
            "validation": f"validation seeds, {settings.validation_episodes} per road class",
            "reference": {"best_constant_speed": speeds[j], "validation_return": float(grid[j])},
            "estimator": estimator,
            "curve": [
                {
                    "generation": 0,
                    "train_episodes": 0,
                    "train_best": None,
                    "train_mean": None,
                    "validation_return": float(v0["return"].mean()),
                    "wall_s": round(time.perf_counter() - t0, 2),
                }
            ],
            "best": start,
            "best_validation_return": float(v0["return"].mean()),
            **provenance(),
        }
    wall0 = record["curve"][-1]["wall_s"] - (time.perf_counter() - t0)
    n_tr = settings.episodes
    while len(record["curve"]) <= settings.generations:
        g = len(record["curve"])
        asked = [np.asarray(z) for z in es.ask()]
        cand = [_to_params(names, lo, hi, z) for z in asked]
        tseeds, troads = _training_episodes(seed, g, n_tr)
        p = len(cand)
        out = run_batch(
            TASK_IDS[task],
            tseeds * p,
            troads * p,
            policy_controller(_Blocks([build(c) for c in cand], [n_tr] * p)),
            config=cfg,
        )
        ret = out["return"].reshape(p, n_tr).mean(axis=1)
        es.tell([z.tolist() for z in asked], (-ret).tolist())
        # the CMA-ES mean after this generation's update, on the validation episodes
        mean_params = _to_params(names, lo, hi, es.result.xfavorite)
        val = float(
            run_batch(
                TASK_IDS[task], vseeds, vroads, policy_controller(build(mean_params)), config=cfg
            )["return"].mean()
        )
        record["curve"].append(
            {
                "generation": g,
                "train_episodes": g * n_tr,
                "train_best": float(ret.max()),
                "train_mean": float(ret.mean()),
                "validation_return": val,
                "params": mean_params,
                "wall_s": round(wall0 + time.perf_counter() - t0, 2),
            }
        )
        if val > record["best_validation_return"]:
            record["best"], record["best_validation_return"] = mean_params, val
        say(
            f"{task} {observation} s{seed} gen {g}/{settings.generations}: train best "
            f"{ret.max():.4f} mean {ret.mean():.4f}, validation {val:.4f} "
            f"({record['curve'][-1]['wall_s']:.0f} s)"
        )
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".pkl.tmp")
            with tmp.open("wb") as fh:
                pickle.dump({"es": es}, fh)
            tmp.replace(path.with_suffix(".pkl"))
            tmpj = path.with_suffix(".json.tmp")
            tmpj.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
            tmpj.replace(path)
    record["wall_s"] = record["curve"][-1]["wall_s"]
    if path is not None:
        path.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    return record


def load_policy(path: str | Path) -> Callable[[np.ndarray], np.ndarray]:
    """The batched policy (``policy(obs) -> (n, 1)`` actions, with ``reset(n)``) of a run's
    JSON: its family with the parameters of the best validation return."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"path = {str(path)!r} is not allowed: must be a run's JSON file")
    rec = json.loads(p.read_text(encoding="utf-8"))
    for k in ("task", "observation", "best"):
        if k not in rec:
            raise ValueError(f"path = {str(path)!r} is not allowed: its JSON has no {k!r} entry")
    return make_policy(rec["task"], rec["observation"], rec["best"], estimator=rec.get("estimator"))
