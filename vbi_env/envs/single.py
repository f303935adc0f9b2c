"""The single Gymnasium env: one episode of an env id on a batch-1 task.

:class:`VBIEnv` is the ``gymnasium.Env`` of every id; an id's class (e.g.
:class:`vbi_env.envs.crossing.CrossingEnv`) only names its task class
(:mod:`vbi_env.envs.task`) and documents the id. Policies read :attr:`VBIEnv.action_map`,
:attr:`VBIEnv.observation_layout` and :attr:`VBIEnv.geometry` (through wrappers:
``env.get_wrapper_attr("action_map")``).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from vbi_env.envs.engine import PolicyAttributes, TaskBase
from vbi_env.envs.options import check_options, check_render_mode
from vbi_env.envs.render import HumanViewer, Renderer
from vbi_env.envs.task import BatchedTask

__all__ = ["VBIEnv", "scalar_info"]


def scalar_info(info: dict[str, np.ndarray], row: int = 0) -> dict[str, Any]:
    """Row ``row`` of a batched info dict: Python floats/bools, fresh arrays for the rest."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if value.dtype == object:  # e.g. numerical_error: a str or None per row
            out[key] = value[row]
        else:
            out[key] = value.item(row) if value.ndim == 1 else value[row].copy()
    return out


class VBIEnv(PolicyAttributes, gym.Env):
    """Base of the single environments: one episode on a batch-1 :class:`BatchedTask`.

    Each id's class names ``gymnasium.Env`` among its direct bases too (``class
    CrossingEnv(VBIEnv, gym.Env)``): skrl's ``wrap_env`` tells the kind of env from the direct
    bases of its class only.

    Parameters
    ----------
    render_mode : str or None
        ``None``, ``"rgb_array"`` or ``"human"``.
    **config
        The config keys of the id, in SI units (``default_config()`` lists them with their
        defaults; the generated tables of ``docs/envs.md`` give units and ranges).

    Raises
    ------
    ConfigError
        If a key is unknown or a value is not allowed (the message names the key, the value
        and what is allowed).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    task_class: ClassVar[type[TaskBase]] = BatchedTask

    def __init__(self, render_mode: str | None = None, **config: Any):
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.config = self.task_class.config_class.from_kwargs(**config)
        self.task = self.task_class(self.config, 1)
        self.action_space = self.task.single_action_space()
        self.observation_space = self.task.single_observation_space()
        self.render_mode = render_mode
        self.metadata = {
            **type(self).metadata,
            "render_fps": max(1, round(1.0 / self.config.decision_interval)),
        }
        self._renderer = None
        self._viewer = None
        self._ended = False
        self._done_warned = False

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """Every config key of this id with its default (SI units)."""
        return cls.task_class.config_class.default_config()

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Name of each observation entry (monitor positions in m)."""
        return self.task.observation_names

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: its road from the seeded generator, then its initial speed.

        Parameters
        ----------
        seed : int, optional
            Seed of the env's generator (None: keep drawing from the current one).
        options : dict, optional
            None or empty for the v0 ids; the v1 ids take ``road``, ``payload`` and
            ``initial_speed`` (the task's ``option_keys``), pinning the episode's draws.

        Returns
        -------
        observation : numpy.ndarray
            The first observation (float32, :mod:`vbi_env.envs.observation`).
        info : dict
            The ``info`` entries of the fresh episode (reward terms 0).
        """
        super().reset(seed=seed)
        check_options(options, self.task.option_keys)
        self.task.reset([self.np_random], options=options)
        self._ended = False
        self._done_warned = False
        obs = self.task.observation()[0]
        info = scalar_info(self.task.reset_info())
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        """Hold the action over one ``decision_interval`` (s); the last step is shortened.

        Returns
        -------
        tuple
            (observation, reward, terminated, truncated, info), as ``gymnasium.Env.step``;
            ``info["numerical_error"]`` names a numerical failure (then truncated).
        """
        values = self.task.parse_action(action)
        if self._ended and not self._done_warned:
            gym.logger.warn(
                "step() called after the episode ended; call reset() (the state stays at the "
                "end of the episode)"
            )
            self._done_warned = True
        out = self.task.step(values)
        info = scalar_info(out.info)
        if out.failed[0]:
            info["numerical_error"] = out.errors[0]
        terminated, truncated = bool(out.terminated[0]), bool(out.truncated[0])
        self._ended = terminated or truncated
        if self.render_mode == "human":
            self.render()
        return out.observation[0], float(out.reward[0]), terminated, truncated, info

    # ------------------------------------------------------------------ rendering
    def render(self):
        """Return an (H, W, 3) uint8 frame ("rgb_array") or show it in a window ("human")."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; make the env with "
                'render_mode="rgb_array" or "human"'
            )
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.task, title=self.config.env_id)
        frame = self._renderer.frame(self.task.render_state(0))
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            self._viewer = HumanViewer(self.config.env_id)
        self._viewer.show(frame, self.metadata["render_fps"])
        return None

    def close(self):
        """Close the window, if any, and drop the renderer."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        self._renderer = None
        super().close()

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the env without its matplotlib objects (rebuilt on demand)."""
        state = self.__dict__.copy()
        state["_renderer"] = None  # matplotlib objects are rebuilt on demand
        state["_viewer"] = None
        return state
