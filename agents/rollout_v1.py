"""Running v1 episodes: one native vector env per batch, each row with its seed and road class.

:func:`run_batch` runs one episode per row (env seed and pinned road class per row; the payload
level and the initial speed are the seed's own draws) with a controller ``control(obs, info)``
that returns the (n, 1) actions; :func:`policy_controller` turns an observation-only policy
``policy(obs) -> action`` into one. The references and the oracle (:mod:`agents.oracle`) read
``info`` (privileged: exact speed and position); the scored policies see only ``obs``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from agents.suite_v1 import config_hash, task_id
from agents.suite_v2 import TASKS_V2, task_id_v2

__all__ = [
    "EPISODE_FIELDS_V1",
    "Batch",
    "control_id",
    "policy_controller",
    "run_batch",
    "run_stats",
]

#: per-episode fields of :func:`run_batch`
EPISODE_FIELDS_V1: tuple[str, ...] = (
    "seed",
    "road",
    "payload",
    "initial_speed",
    "return",
    "daf",
    "travel_time",
    "peak_body_acc",
    "truncated",
    "steps",
)

#: controller: (observations (n, n_obs) float32, info dict of (n,) arrays) -> actions (n, 1)
Controller = Callable[[np.ndarray, Mapping[str, np.ndarray]], np.ndarray]


class Batch(dict):
    """Per-episode results of :func:`run_batch` (arrays named as :data:`EPISODE_FIELDS_V1`),
    with the env's ``config`` (resolved), ``config_hash``, ``geometry`` and ``action_map`` as
    attributes."""

    config: Any = None
    config_hash: str = ""
    geometry: Any = None
    action_map: Any = None


def policy_controller(policy: Callable[[np.ndarray], Any]) -> Controller:
    """The controller of an observation policy: ``policy(obs)`` with obs (n, n_obs) float32
    must return n actions ((n, 1) or (n,)); anything else raises ValueError naming the shape.

    A policy with per-episode state may define ``reset(n)``: :func:`run_batch` calls it once
    after each batch reset, before the first step (the controller forwards it)."""

    def control(obs: np.ndarray, info: Mapping[str, np.ndarray]) -> np.ndarray:
        action = np.asarray(policy(obs), dtype=np.float32)
        n = obs.shape[0]
        if action.shape not in ((n, 1), (n,)):
            raise ValueError(
                f"the policy returned actions of shape {action.shape} for observations of shape "
                f"{obs.shape}: must be ({n}, 1)"
            )
        return action.reshape(n, 1)

    if callable(getattr(policy, "reset", None)):
        control.reset = policy.reset  # type: ignore[attr-defined]
    return control


def control_id(task: str) -> str:
    """The env id of a v1 task name or id, or a v2 task id / name (:mod:`agents.suite_v2`):
    the control envs whose ``info`` the rollout reads (``speed``, ``position``, ``daf``, ...)."""
    if task in TASKS_V2.values():
        return task
    try:
        return task_id(task)
    except ValueError:
        if task in TASKS_V2:
            return task_id_v2(task)
        raise


def make_env(task: str, n: int, config: Mapping[str, Any] | None = None):
    """The native vector env of a control task with ``n`` sub-envs (autoreset disabled)."""
    return gym.make_vec(
        control_id(task),
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode="Disabled",
        **dict(config or {}),
    )


def run_batch(
    task: str,
    seeds: Sequence[int],
    roads: Sequence[str],
    control: Controller | Callable[[Any], Controller],
    *,
    config: Mapping[str, Any] | None = None,
    max_steps: int = 20_000,
) -> Batch:
    """Run one episode per row on one native vector env of ``len(seeds)`` sub-envs.

    Parameters
    ----------
    task : str
        A v1 task name or id, or a v2 task id (:func:`control_id`).
    seeds, roads : sequence
        Env seed and road class of each row (the road pinned by ``reset`` options).
    control : callable
        ``control(obs, info) -> (n, 1)`` actions; or, with ``control.needs_env`` true, a
        factory ``control(venv)`` returning one (the oracle's profiles read the geometry).
    config : mapping, optional
        Env config keys (e.g. ``{"observation": "onboard"}``).
    max_steps : int
        A batch still running after this many steps raises RuntimeError.

    Returns
    -------
    Batch
        ``return`` (sum of rewards), ``daf`` (final ``info["daf"]``), ``travel_time`` (s, time
        of the terminating step), ``peak_body_acc`` (m/s^2), ``payload`` (fraction of the rated
        load), ``initial_speed`` (m/s), ``truncated``, ``steps`` per row.
    """
    seeds = [int(s) for s in seeds]
    n = len(seeds)
    if len(roads) != n:
        raise ValueError(f"{len(roads)} road classes for {n} seeds: must be one per seed")
    venv = make_env(task, n, config)
    try:
        if getattr(control, "needs_env", False):
            control = control(venv)
        obs, info = venv.reset(seed=seeds, options={"road": list(roads)})
        if callable(getattr(control, "reset", None)):
            control.reset(n)
        payload = np.asarray(info["payload"], dtype=float).copy()
        v0 = np.asarray(info["speed"], dtype=float).copy()
        done = np.zeros(n, dtype=bool)
        ret = np.zeros(n)
        steps = np.zeros(n, dtype=np.int64)
        final = {k: np.zeros(n) for k in ("daf", "time", "body")}
        truncated = np.zeros(n, dtype=bool)
        for _ in range(max_steps):
            obs, reward, term, trunc, info = venv.step(control(obs, info))
            live = ~done
            ret[live] += reward[live]
            steps[live] += 1
            ended = (term | trunc) & live
            if ended.any():
                final["daf"][ended] = info["daf"][ended]
                final["time"][ended] = info["time"][ended]
                final["body"][ended] = np.max(info["max_body_acceleration"], axis=1)[ended]
                truncated[ended] = (trunc & ~term)[ended]
                done |= ended
            if done.all():
                break
        else:
            raise RuntimeError(f"{task}: episodes did not end within {max_steps} steps")
        out = Batch(
            seed=np.asarray(seeds, dtype=np.int64),
            road=np.asarray(list(roads)),
            payload=payload,
            initial_speed=v0,
            **{"return": ret},
            daf=final["daf"],
            travel_time=final["time"],
            peak_body_acc=final["body"],
            truncated=truncated,
            steps=steps,
        )
        out.config_hash = config_hash(venv.config)
        out.config = venv.config
        out.geometry = venv.geometry
        out.action_map = venv.action_map
    finally:
        venv.close()
    return out


def run_stats(results: Sequence[Batch]) -> dict[str, Any]:
    """The scored statistics of one or more runs on the same episodes (one :class:`Batch`
    each): ``return``, ``daf``, ``travel_time`` stacked (runs, n); ``payload`` and
    ``initial_speed`` (n,) and ``config_hash`` of the first (the same episodes, the same env)."""
    stats: dict[str, Any] = {
        k: np.stack([r[k] for r in results]) for k in ("return", "daf", "travel_time")
    }
    stats["payload"] = results[0]["payload"]
    stats["initial_speed"] = results[0]["initial_speed"]
    stats["config_hash"] = results[0].config_hash
    return stats
