"""Expert baselines of the v1 tasks: batched observation policies built from the env's config.

Both experts are batched callables ``policy(obs) -> actions``: ``obs`` (n, obs_dim) float32 of
a v1 env in one observation mode (``"full"`` or ``"onboard"``), actions (n, 1) float32 in
[-1, 1]. They read only the observation (its layout and scales come from the env, see
:class:`EnvView`), never ``info``. Per-episode state is reset by ``reset(n)`` (which
:func:`agents.rollout_v1.run_batch` calls after each batch reset), lazily when the batch size
changes, and per row when a row's front-axle position moves backward (a new episode).

- :class:`BrakingExpert` (``vbi/Braking-v1``): hold the initial speed, then brake at the
  constant deceleration that reaches ``target_speed - margin`` at ``lead`` metres before the
  target point (the lead covers the actuator's brake lag and jerk limit, docs/model.md §6).
- :class:`SpeedControlExpert` (``vbi/SpeedControl-v1``): hold the initial speed for the first
  ``estimation_distance`` metres, estimate the road class (and, in ``"onboard"``, the payload)
  from the log-RMS of the onboard responses (:class:`RoughnessEstimator`), then hold the speed
  of that (class, payload) cell of a calibrated table. The committed calibration
  (:data:`SPEED_CONTROL_DATA`, written by :mod:`agents.expert_calibration`) is its default.

Set points are tracked with :func:`hold_action`, the speed-hold controller of the v1
references: a_req = (v_set - v) / :data:`HOLD_TIME` through the env's action map.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.roughness import RoughnessEstimator
from vbi_env.envs import V1_IDS, V2_IDS, ActionMap, ObservationLayout  # registers the ids

__all__ = [
    "BRAKING_BOUNDS",
    "BRAKING_DEFAULTS",
    "HOLD_TIME",
    "OBSERVATION_MODES",
    "ROUGHNESS_CHANNELS",
    "SPEED_CONTROL_DATA",
    "TASK_IDS",
    "BrakingExpert",
    "EnvView",
    "RoughnessEstimator",
    "SpeedControlExpert",
    "hold_action",
]

#: time constant of the speed-hold controller (s): the v1 references' (``agents.oracle``)
HOLD_TIME = 1.0
#: the committed calibration of :class:`SpeedControlExpert` (see :mod:`agents.expert_calibration`)
SPEED_CONTROL_DATA = Path(__file__).resolve().parent / "data" / "speed_control_expert.json"
#: the braking expert's defaults, chosen on validation seeds (agents/data/braking_expert.json)
#: (the grid's best of 192 on 200 validation episodes: mean return -5.445 against -5.622 of
#: the best constant speed, 8 m/s, better on 70.5 % of them). With deceleration 1 m/s^2 the
#: braking starts at once on the default config: from 18-24 m/s to 7.5 m/s over the 70 m
#: before the lead point needs 1.9-3.7 m/s^2 (2 m/s^2 scores the same within 0.004).
BRAKING_DEFAULTS: dict[str, float] = {
    "deceleration": 1.0,
    "margin": 0.5,
    "lead": 6.0,
    "release_time": 0.9,
}
#: the range of each braking-expert parameter (m/s^2, m/s, m, s): the policy search's box
#: and the optimiser's ``rule`` family's
BRAKING_BOUNDS: dict[str, tuple[float, float]] = {
    "deceleration": (0.5, 5.0),
    "margin": (0.0, 2.0),
    "lead": (0.0, 15.0),
    "release_time": (0.0, 2.0),
}
#: per observation mode: the channel groups (name patterns of the layout) whose log-RMS over
#: the estimation window are the roughness features (SI units: m/s, rad/s, m/s^2)
ROUGHNESS_CHANNELS: dict[str, tuple[tuple[str, ...], ...]] = {
    "full": (("axle*_hop_velocity",), ("body_bounce_velocity",), ("body_pitch_velocity",)),
    "onboard": (("body_acceleration@axle*",), ("*pitch_rate",)),
    # the onboard channels plus the road ahead as the profilometer measures it
    "preview": (("body_acceleration@axle*",), ("*pitch_rate",), ("road_preview@*",)),
}
#: the env id of each task the experts serve (the v2 suite's); a v1 env gives the same view:
#: the two versions differ only at the 2 m/s speed floor, which no expert reaches
TASK_IDS: dict[str, str] = {"speed-control": V2_IDS[0], "braking": V2_IDS[1]}
_TASK_OF_ID = {
    **dict(zip(V1_IDS, ("speed-control", "braking"), strict=True)),
    **{v: k for k, v in TASK_IDS.items()},
}
#: the observation modes the experts read
OBSERVATION_MODES: tuple[str, ...] = ("full", "onboard", "preview")


def hold_action(v_set: Any, v: Any, action_map: ActionMap) -> np.ndarray:
    """The speed-hold controller's actions: a_req = (v_set - v) / :data:`HOLD_TIME`.

    Parameters
    ----------
    v_set : array_like
        Set-point speeds (m/s), broadcast against ``v``.
    v : array_like
        Current speeds (m/s).
    action_map : vbi_env.envs.actions.ActionMap
        The env's action map (``env.unwrapped.action_map``, ``venv.action_map``).

    Returns
    -------
    numpy.ndarray
        Actions u in [-1, 1] (float32), the shape of ``v_set - v``; ``reshape(n, 1)`` gives
        the vector env's actions.
    """
    a_req = (np.asarray(v_set, dtype=float) - np.asarray(v, dtype=float)) / HOLD_TIME
    return action_map.to_action(a_req)


def _check_positive(name: str, value: Any, allow_zero: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = float("nan")
    if not np.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} = {value!r} is not allowed: must be a finite number {bound}")
    return x


@dataclasses.dataclass(frozen=True)
class EnvView:
    """What an observation policy needs to know of a v1 env: layout, scales, geometry, target.

    Parameters
    ----------
    task : str
        ``"speed-control"`` or ``"braking"``.
    observation : str
        ``"full"`` or ``"onboard"``.
    layout : vbi_env.envs.observation.ObservationLayout
        The observation layout (``env.unwrapped.observation_layout``).
    action_map : vbi_env.envs.actions.ActionMap
        The env's action map.
    start_position, exit_position, deck_length : float
        Front-axle start and exit positions and the deck length (m; 0 at the deck entrance).
    payload_levels : tuple of float
        The payload fractions an episode draws from.
    target_position, target_speed : float or None
        The braking target point (m) and speed (m/s); None on ``speed-control``.
    """

    task: str
    observation: str
    layout: ObservationLayout
    action_map: ActionMap
    start_position: float
    exit_position: float
    deck_length: float
    payload_levels: tuple[float, ...]
    target_position: float | None = None
    target_speed: float | None = None

    @classmethod
    def from_env(cls, env: Any) -> EnvView:
        """The view of a v1 env: a single env (wrapped or not) or a native vector env."""
        base = getattr(env, "unwrapped", env)
        c, g = base.config, base.geometry
        if c.env_id not in _TASK_OF_ID:
            raise ValueError(
                f"env id {c.env_id!r} is not allowed: must be one of {', '.join(_TASK_OF_ID)}"
            )
        return cls(
            task=_TASK_OF_ID[c.env_id],
            observation=str(c.observation),
            layout=base.observation_layout,
            action_map=base.action_map,
            start_position=float(g.start_position),
            exit_position=float(g.exit_position),
            deck_length=float(g.deck_length),
            payload_levels=tuple(float(p) for p in c.payload_levels),
            target_position=None if g.target_position is None else float(g.target_position),
            target_speed=getattr(c, "target_speed", None),
        )

    @classmethod
    def for_task(
        cls, task: str, observation: str = "full", config: Mapping[str, Any] | None = None
    ) -> EnvView:
        """The view of a task's env (:data:`TASK_IDS`) with ``observation`` and ``config``."""
        if task not in TASK_IDS:
            raise ValueError(
                f"task = {task!r} is not allowed: must be one of {', '.join(TASK_IDS)}"
            )
        if observation not in OBSERVATION_MODES:
            raise ValueError(
                f"observation = {observation!r} is not allowed: must be one of "
                f"{', '.join(OBSERVATION_MODES)}"
            )
        env = gym.make(TASK_IDS[task], **{**dict(config or {}), "observation": observation})
        try:
            return cls.from_env(env)
        finally:
            env.close()

    # ------------------------------------------------------------------ reading observations
    def _index(self, name: str) -> int:
        return self.layout.names.index(name)

    def speed(self, obs: np.ndarray) -> np.ndarray:
        """Speeds (m/s) of an observation batch (n, obs_dim)."""
        i = self._index("speed")
        return obs[:, i].astype(float) * self.layout.scale[i]

    def position(self, obs: np.ndarray) -> np.ndarray:
        """Front-axle positions (m from the deck entrance) of an observation batch."""
        i = self._index("position")
        return obs[:, i].astype(float) * self.layout.scale[i]

    def acceleration(self, obs: np.ndarray) -> np.ndarray:
        """Achieved longitudinal accelerations (m/s^2) of an observation batch."""
        i = self._index("acceleration")
        return obs[:, i].astype(float) * self.layout.scale[i]

    def payload(self, obs: np.ndarray) -> np.ndarray | None:
        """Payload fractions of a ``"full"`` observation batch; None in ``"onboard"``."""
        if "payload" not in self.layout.names:
            return None
        return obs[:, self._index("payload")].astype(float)

    def channel_indices(self, groups: Sequence[Sequence[str]]) -> list[np.ndarray]:
        """The layout indices of each group of name patterns (ValueError if one is empty)."""
        out = []
        for group in groups:
            idx = [
                i
                for i, n in enumerate(self.layout.names)
                if any(fnmatch.fnmatch(n, p) for p in group)
            ]
            if not idx:
                raise ValueError(
                    f"channels {list(group)!r} are not allowed: they match no entry of the "
                    f"{self.observation!r} observation ({', '.join(self.layout.names)})"
                )
            out.append(np.asarray(idx))
        return out


def _as_view(env_or_view: Any, task: str, observation: str, config: Any) -> EnvView:
    if isinstance(env_or_view, EnvView):
        view = env_or_view
    elif env_or_view is None:
        view = EnvView.for_task(task, observation, config)
    else:
        view = EnvView.from_env(env_or_view)
    if view.task != task:
        raise ValueError(f"env of task {view.task!r} is not allowed: must be a {task!r} env")
    return view


class _RowState:
    """Lazy per-row reset: on ``reset(n)``, on a new batch size, on a backward position."""

    _n: int = -1

    def reset(self, n: int) -> None:
        """Start ``n`` new episodes (called by :func:`agents.rollout_v1.run_batch`)."""
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"n = {n!r} is not allowed: must be an integer >= 1")
        self._n = int(n)
        self._last_x = np.full(self._n, np.inf)
        self._init_rows(np.arange(self._n))

    def _init_rows(self, rows: np.ndarray) -> None:
        raise NotImplementedError

    def _check(self, obs: Any) -> np.ndarray:
        obs = np.asarray(obs)
        if obs.ndim != 2 or obs.shape[1] != self.view.layout.size:
            raise ValueError(
                f"observations of shape {obs.shape} are not allowed: must be (n, "
                f"{self.view.layout.size}) of the {self.view.observation!r} {self.view.task} env"
            )
        return obs

    def _begin(self, obs: np.ndarray, x: np.ndarray) -> None:
        if obs.shape[0] != self._n:
            self.reset(obs.shape[0])
        new = x < self._last_x - 1e-6
        if new.any() and np.isfinite(self._last_x[new]).any():
            self._init_rows(np.flatnonzero(new & np.isfinite(self._last_x)))
        self._last_x = x


class BrakingExpert(_RowState):
    """Hold the speed, then brake at the constant deceleration that meets the target.

    With v the speed, x the front-axle position, x_t the target point and v_g = v_target -
    ``margin``, the deceleration that reaches v_g at x_t - ``lead`` is
    a_need = (v^2 - v_g^2) / (2 (x_t - lead - x)). The expert holds its speed (u = 0) until
    a_need reaches ``deceleration``, then requests a_need each step (closed loop; the full
    brake once the lead point is passed) until the speed predicted ``release_time`` ahead at
    the achieved (observed) acceleration a, v + a ``release_time``, is <= v_g; then it holds
    again (u = 0, also after the target). The lead and the release time cover the actuator's
    brake lag (0.45 s) and jerk limit (5 m/s^3): the achieved deceleration trails the request
    by about 0.5-0.8 s, at the onset as at the release.

    Parameters
    ----------
    view : EnvView
        The braking env's view (:meth:`for_env`).
    deceleration : float
        Planned braking deceleration (m/s^2, > 0): the onset of braking.
    margin : float
        Speed margin below the target speed (m/s, >= 0).
    lead : float
        Distance before the target point where v_g is to be reached (m, >= 0).
    release_time : float
        Look-ahead of the brake release (s, >= 0).

    Defaults (:data:`BRAKING_DEFAULTS`) were chosen on validation seeds
    (``python -m agents.expert_calibration braking``; agents/data/braking_expert.json).
    """

    def __init__(
        self,
        view: EnvView,
        deceleration: float = BRAKING_DEFAULTS["deceleration"],
        margin: float = BRAKING_DEFAULTS["margin"],
        lead: float = BRAKING_DEFAULTS["lead"],
        release_time: float = BRAKING_DEFAULTS["release_time"],
    ):
        if view.target_position is None or view.target_speed is None:
            raise ValueError(f"view of task {view.task!r} is not allowed: must be a braking env")
        self.view = view
        self.deceleration = _check_positive("deceleration", deceleration)
        self.margin = _check_positive("margin", margin, allow_zero=True)
        self.lead = _check_positive("lead", lead, allow_zero=True)
        self.release_time = _check_positive("release_time", release_time, allow_zero=True)
        if self.margin >= view.target_speed:
            raise ValueError(
                f"margin = {margin!r} is not allowed: must be < target_speed = "
                f"{view.target_speed:g} m/s"
            )

    @classmethod
    def for_env(
        cls,
        env: Any = None,
        *,
        observation: str = "full",
        config: Mapping[str, Any] | None = None,
        **params: float,
    ) -> BrakingExpert:
        """The expert of a braking env (an env, an :class:`EnvView`, or None: the task's env
        with ``observation`` and ``config``); ``params``: the constructor's parameters."""
        return cls(_as_view(env, "braking", observation, config), **params)

    def _init_rows(self, rows: np.ndarray) -> None:
        if not hasattr(self, "braking") or self.braking.shape[0] != self._n:
            self.braking = np.zeros(self._n, dtype=bool)
        self.braking[rows] = False

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (n, 1) float32 of an observation batch (n, obs_dim)."""
        obs = self._check(obs)
        v = self.view.speed(obs)
        x = self.view.position(obs)
        self._begin(obs, x)
        v_goal = self.view.target_speed - self.margin
        remaining = self.view.target_position - self.lead - x
        need = (v**2 - v_goal**2) / (2.0 * np.maximum(remaining, 1e-3))
        need = np.where(remaining > 0.0, need, self.view.action_map.max_deceleration)
        before = x < self.view.target_position
        fast = v > v_goal
        ahead = v + np.minimum(self.view.acceleration(obs), 0.0) * self.release_time
        self.braking |= before & fast & (need >= self.deceleration)
        self.braking &= (ahead > v_goal) & before
        a_req = np.where(self.braking, -need, 0.0)
        return self.view.action_map.to_action(a_req).reshape(-1, 1)


class SpeedControlExpert(_RowState):
    """Hold the initial speed, estimate the road (and payload), hold the cell's speed.

    Each row holds its first observed speed (u = 0 holds it exactly) until the front axle has
    travelled ``estimation_distance`` from the start, accumulating the mean squares of the
    estimator's channel groups; then it estimates the cell (road class, payload level: the
    observed payload in ``"full"``, the estimated one in ``"onboard"``) and holds
    ``speeds[class, payload]`` with :func:`hold_action`.

    Parameters
    ----------
    view : EnvView
        The speed-control env's view.
    estimator : RoughnessEstimator or None
        The class estimator; None only for recording features (the speed is held throughout).
    speeds : array_like
        (n_classes, n_payloads) set-point speeds (m/s, > 0).
    estimation_distance : float
        Travel before the estimate (m, > 0, less than the start-to-exit distance).

    After the estimate, ``features``, ``window_speed`` (m/s), ``road_index``,
    ``payload_index``, ``roughness`` and ``set_speed`` (m/s) hold each row's values (NaN / -1
    before).
    """

    def __init__(
        self,
        view: EnvView,
        estimator: RoughnessEstimator | None,
        speeds: Any,
        estimation_distance: float = 20.0,
    ):
        self.view = view
        self.estimator = estimator
        groups = estimator.channels if estimator else ROUGHNESS_CHANNELS[view.observation]
        self._channels = view.channel_indices(groups)
        self._scales = [np.asarray(view.layout.scale)[i] for i in self._channels]
        self.speeds = np.asarray(speeds, dtype=float)
        shape = (4, len(view.payload_levels)) if estimator is None else estimator.means.shape[:2]
        if self.speeds.shape != shape or not np.all(np.isfinite(self.speeds) & (self.speeds > 0)):
            raise ValueError(
                f"speeds = {self.speeds.tolist()!r} is not allowed: must be a {shape} table "
                "of finite speeds > 0 m/s (road class x payload level)"
            )
        d = _check_positive("estimation_distance", estimation_distance)
        if d >= view.exit_position - view.start_position:
            raise ValueError(
                f"estimation_distance = {estimation_distance!r} is not allowed: must be < "
                f"{view.exit_position - view.start_position:g} m (start to exit)"
            )
        self.estimation_distance = d

    @classmethod
    def for_env(
        cls,
        env: Any = None,
        *,
        observation: str = "full",
        config: Mapping[str, Any] | None = None,
        data: str | Path | Mapping[str, Any] | None = None,
        **params: Any,
    ) -> SpeedControlExpert:
        """The calibrated expert of a speed-control env.

        Parameters
        ----------
        env : env, EnvView or None
            The env (None: the task's env with ``observation`` and ``config``).
        data : path or mapping, optional
            The calibration (default :data:`SPEED_CONTROL_DATA`): its entry of the view's
            observation mode gives the estimator, the speed table and the estimation distance.
        params
            Replace the calibration's ``speeds`` or ``estimation_distance``.
        """
        view = _as_view(env, "speed-control", observation, config)
        if data is None or isinstance(data, str | Path):
            data = json.loads(Path(data or SPEED_CONTROL_DATA).read_text(encoding="utf-8"))
        if view.observation not in data.get("modes", {}):
            raise ValueError(
                f"observation = {view.observation!r} is not allowed: the calibration has modes "
                f"{', '.join(data.get('modes', {}))}"
            )
        mode = data["modes"][view.observation]
        kwargs = {
            "speeds": mode["speeds"],
            "estimation_distance": data["estimation_distance"],
            **params,
        }
        return cls(view, RoughnessEstimator.from_dict(mode["estimator"]), **kwargs)

    def _init_rows(self, rows: np.ndarray) -> None:
        n, k = self._n, len(self._channels)
        if not hasattr(self, "_sumsq") or self._sumsq.shape[0] != n:
            self._sumsq = np.zeros((n, k))
            self._count = np.zeros(n)
            self._vsum = np.zeros(n)
            self._v0 = np.full(n, np.nan)
            self.decided = np.zeros(n, dtype=bool)
            self.features = np.full((n, k), np.nan)
            self.window_speed = np.full(n, np.nan)
            self.road_index = np.full(n, -1)
            self.payload_index = np.full(n, -1)
            self.roughness = np.full(n, np.nan)
            self.payload_estimate = np.full(n, np.nan)
            self.set_speed = np.full(n, np.nan)
        for a in (self._sumsq, self._count, self._vsum):
            a[rows] = 0.0
        for a in (self._v0, self.features, self.window_speed, self.roughness, self.set_speed):
            a[rows] = np.nan
        self.payload_estimate[rows] = np.nan
        self.road_index[rows] = -1
        self.payload_index[rows] = -1
        self.decided[rows] = False

    def _choose(self, rows: np.ndarray, est: dict[str, np.ndarray], payload: Any) -> np.ndarray:
        """Set-point speeds (m/s) of the rows just estimated (subclasses change the rule)."""
        return self.speeds[est["road_index"], est["payload_index"]]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (n, 1) float32 of an observation batch (n, obs_dim)."""
        obs = self._check(obs)
        v = self.view.speed(obs)
        x = self.view.position(obs)
        self._begin(obs, x)
        first = np.isnan(self._v0)
        self._v0[first] = v[first]
        window = ~self.decided & (x < self.view.start_position + self.estimation_distance)
        if window.any():
            for j, (idx, s) in enumerate(zip(self._channels, self._scales, strict=True)):
                ms = np.mean((obs[:, idx].astype(float) * s) ** 2, axis=1)
                self._sumsq[window, j] += ms[window]
            self._count[window] += 1
            self._vsum[window] += v[window]
        now = ~self.decided & ~window & (self._count > 0)
        if now.any():
            rows = np.flatnonzero(now)
            c = self._count[rows]
            f = 0.5 * np.log(np.maximum(self._sumsq[rows] / c[:, None], 1e-300))
            vw = self._vsum[rows] / c
            self.features[rows] = f
            self.window_speed[rows] = vw
            if self.estimator is not None:
                payload = self.view.payload(obs)
                p = None if payload is None else payload[rows]
                est = self.estimator.estimate(f, vw, p)
                self.road_index[rows] = est["road_index"]
                self.payload_index[rows] = est["payload_index"]
                self.roughness[rows] = est["roughness"]
                self.payload_estimate[rows] = est["payload"] if p is None else p
                self.set_speed[rows] = self._choose(rows, est, p)
            self.decided[rows] = True
        target = np.where(self.decided & ~np.isnan(self.set_speed), self.set_speed, self._v0)
        return hold_action(target, v, self.view.action_map).reshape(-1, 1)
