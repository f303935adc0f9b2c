"""Native numpy-batched vector environments: N episodes on ONE batched simulator.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", **config)``
builds these. Sub-env i runs exactly the code of the single env (a batch-1
:class:`~vbi_env.envs.task.BatchedTask`) on row i of a batch-N one, so with seeds s, s+1, ...
sub-env i reproduces a single env seeded with s+i (to floating-point rounding: a batch whose
kinematics differ takes the core's per-crossing path instead of the shared one; with
``integrator="rk-merson"`` the adaptive step is shared by the batch, so to the RK tolerances).

Autoreset: ``autoreset_mode`` = ``"NextStep"`` (Gymnasium's default: the step after an episode
ends resets that sub-env, ignoring its action, with reward 0 and no termination),
``"SameStep"`` (the ending step returns the new episode's first observation and info, and puts
the last ones in ``info["final_obs"]`` / ``info["final_info"]``) or ``"Disabled"`` (reset
sub-envs with ``reset(options={"reset_mask": mask})``). ``info`` is a dict of arrays with
``_key`` masks, as Gymnasium's vector envs.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from vbi_env.envs.engine import PolicyAttributes, StepOutput, TaskBase
from vbi_env.envs.options import check_options, check_render_mode
from vbi_env.envs.render import Renderer
from vbi_env.envs.task import BatchedTask
from vbi_env.errors import fail

__all__ = ["VBIVectorEnv"]


class VBIVectorEnv(PolicyAttributes, VectorEnv):
    """Base of the native vector envs (see the module docstring).

    ``call`` / ``get_attr`` / ``set_attr`` follow Gymnasium's ``SyncVectorEnv`` (a tuple of
    one result per sub-env; ``set_attr`` takes one value or ``num_envs`` of them). There is
    one batched env, not N Python envs, so a *sub-env attribute* is:

    - per sub-env, what a single env of the id shows: ``np_random`` and ``np_random_seed``
      (sub-env i's generator and seed), ``observation_space`` and ``action_space`` (the
      single spaces), ``render`` (sub-env i's frame);
    - any other name: the attribute of this env object (``config``, ``action_map``,
      ``observation_layout``, ``geometry``, ``render_mode``, ``spec`` ...), which every sub-env
      shares, repeated per sub-env; a method of it is called once on the batch and its result
      repeated. ``reset``, ``step`` and ``close`` act on the batch and are refused by ``call``.

    ``set_attr`` sets ``np_random`` per sub-env; a shared name takes equal values only (the
    batch cannot hold different ones); a name that does not exist is created, as Gymnasium's.
    A name that exists nowhere raises ``AttributeError`` naming it.

    Each id's vector env class names ``gymnasium.vector.VectorEnv`` among its direct bases too
    (``class CrossingVectorEnv(VBIVectorEnv, VectorEnv)``): skrl's ``wrap_env`` tells the kind
    of env from the direct bases of its class only.

    Parameters
    ----------
    num_envs : int
        Number of sub-envs (>= 1), stepped in lock-step as one batch.
    autoreset_mode : AutoresetMode or str
        An :class:`AutoresetMode` or its value.
    max_episode_steps : int or None
        Truncate after this many steps (>= 1); None: no limit.
    render_mode : str or None
        None or ``"rgb_array"`` (``render()`` returns one frame per sub-env).
    **config
        The config keys of the id, in SI units (as for the single env).

    Raises
    ------
    ConfigError
        If an argument or a config key is not allowed (the message names the key, the value
        and what is allowed).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    task_class: ClassVar[type[TaskBase]] = BatchedTask

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **config: Any,
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            fail("num_envs", num_envs, "must be an integer >= 1")
        if num_envs < 1:
            fail("num_envs", num_envs, "must be an integer >= 1")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            fail(
                "autoreset_mode",
                autoreset_mode,
                f"must be one of {', '.join(repr(m.value) for m in AutoresetMode)}",
            )
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool)
            or not isinstance(max_episode_steps, int | np.integer)
            or max_episode_steps < 1
        ):
            fail("max_episode_steps", max_episode_steps, "must be None or an integer >= 1")
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = render_mode
        self.config = self.task_class.config_class.from_kwargs(**config)
        self.task = self.task_class(self.config, self.num_envs)
        self.metadata = {
            **type(self).metadata,
            "autoreset_mode": mode,
            "render_fps": max(1, round(1.0 / self.config.decision_interval)),
        }
        self.single_action_space = self.task.single_action_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = self.task.single_observation_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._seeds: list[int | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._episode_steps = np.zeros(self.num_envs, dtype=np.int64)
        self._renderer = None

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """Every config key of this id with its default (SI units)."""
        return cls.task_class.config_class.default_config()

    # ------------------------------------------------------------------ sub-env attributes
    def sub_env_values(self, name: str) -> tuple[Any, ...]:
        """Return the attribute ``name`` of each sub-env, without calling it (see the class).

        Raises
        ------
        AttributeError
            If neither the sub-envs nor the vector env have ``name`` (the message names it).
        """
        if name == "np_random":
            return self.np_random
        if name == "np_random_seed":
            return self.np_random_seed
        if name in ("observation_space", "action_space"):
            return (getattr(self, f"single_{name}"),) * self.num_envs
        try:
            value = getattr(self, name)
        except AttributeError:
            raise AttributeError(
                f"{type(self).__name__} has no attribute {name!r} (its sub-envs neither)"
            ) from None
        return (value,) * self.num_envs

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """Call the method ``name`` of each sub-env, as ``SyncVectorEnv.call``.

        A method of the batched env is called ONCE, on the whole batch, and its result repeated
        per sub-env; ``render`` gives each sub-env's own frame; a value that is not callable is
        returned as it is (per sub-env). ``reset``, ``step`` and ``close`` act on the batch:
        call them directly.

        Returns
        -------
        tuple
            One result per sub-env (length ``num_envs``).

        Raises
        ------
        AttributeError
            If ``name`` does not exist (the message names it).
        ValueError
            If ``name`` is ``reset``, ``step`` or ``close``.
        """
        if name in _BATCH_METHODS:
            raise ValueError(
                f"call({name!r}) is not allowed: {name} acts on the whole batch of a native "
                f"vector env; call env.{name}(...) directly"
            )
        if name == "render":
            frames = self.render(*args, **kwargs)
            return (None,) * self.num_envs if frames is None else frames
        values = self.sub_env_values(name)
        if not callable(values[0]):
            return values
        result = values[0](*args, **kwargs)
        return (result,) * self.num_envs

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """Return the attribute ``name`` of each sub-env, as ``SyncVectorEnv.get_attr``.

        As Gymnasium's, this is ``call(name)``: a method is called (once, see :meth:`call`).
        """
        return self.call(name)

    def set_attr(self, name: str, values: Any) -> None:
        """Set the attribute ``name`` of the sub-envs, as ``SyncVectorEnv.set_attr``.

        Parameters
        ----------
        name : str
            The attribute. ``np_random`` sets each sub-env's generator (where it is a new
            one, its ``np_random_seed`` becomes -1, as ``gymnasium.Env``); any other name is
            shared by the batch, so the values must all be the same (a new name is created,
            as Gymnasium's ``set_wrapper_attr`` does).
        values : Any or list or tuple
            One value for every sub-env, or a list/tuple of ``num_envs`` values.

        Raises
        ------
        ValueError
            If a list/tuple does not hold ``num_envs`` values, if shared values differ, or if
            a ``np_random`` value is not a ``numpy.random.Generator``.
        AttributeError
            If ``name`` is read-only per sub-env (``np_random_seed``, ``observation_space``,
            ``action_space``).
        """
        if not isinstance(values, list | tuple):
            values = [values for _ in range(self.num_envs)]
        if len(values) != self.num_envs:
            raise ValueError(
                "Values must be a list or tuple with length equal to the number of environments. "
                f"Got `{len(values)}` values for {self.num_envs} environments."
            )
        if name == "np_random":
            for rng in values:
                if not isinstance(rng, np.random.Generator):
                    raise ValueError(
                        f"np_random = {rng!r} is not allowed: must be a numpy.random.Generator"
                    )
            for i, rng in enumerate(values):
                if rng is not self._rngs[i]:  # a sub-env given its own generator keeps its seed
                    self._rngs[i], self._seeds[i] = rng, -1
            return
        if name in _READ_ONLY:
            raise AttributeError(
                f"{name!r} of a sub-env cannot be set on {type(self).__name__}: it follows from "
                "the config (make a new env)"
            )
        first = values[0]
        if not all(_same(value, first) for value in values[1:]):
            raise ValueError(
                f"set_attr({name!r}, {list(values)!r}) is not allowed: the {self.num_envs} "
                f"sub-envs of a native vector env share one {name!r}; give one value or "
                f"{self.num_envs} equal values"
            )
        setattr(self, name, first)

    # ------------------------------------------------------------------ seeding
    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:
        """The sub-envs' generators (created from random entropy where never seeded)."""
        for i, rng in enumerate(self._rngs):
            if rng is None:
                self._rngs[i], self._seeds[i] = seeding.np_random()
        return tuple(self._rngs)

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:
        """The seed each sub-env's generator was last created from."""
        self.np_random  # noqa: B018  (creates missing generators)
        return tuple(self._seeds)

    def _seed_rows(self, seed, rows: np.ndarray) -> None:
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(
                    f"seed = {seed!r} is not allowed: a list of seeds needs num_envs = "
                    f"{self.num_envs} entries"
                )
        for i in rows:
            if seeds[i] is not None:
                self._rngs[i], self._seeds[i] = seeding.np_random(seeds[i])
            elif self._rngs[i] is None:
                self._rngs[i], self._seeds[i] = seeding.np_random()

    # ------------------------------------------------------------------ reset / step
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        """Reset every sub-env (or those of ``options["reset_mask"]``).

        ``seed``: None, an int s (sub-env i gets s + i) or a list of N ints/None. The v1 ids
        also take the task's ``option_keys`` (``road``, ``payload``, ``initial_speed``): a
        value for every reset sub-env, or a sequence of one per sub-env.
        """
        mask = None
        check_options(options, ("reset_mask", *self.task.option_keys))
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] = {options['reset_mask']!r} is not allowed: "
                    f"must be a bool array of shape ({self.num_envs},) with a True value"
                )
        rows = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        self._seed_rows(seed, rows)
        rngs = [self._rngs[i] for i in rows]
        pins = {k: v for k, v in (options or {}).items() if k != "reset_mask"}
        self.task.reset(rngs, index=None if mask is None else rows, options=pins)
        self._autoreset[rows] = False
        self._episode_steps[rows] = 0
        info = self.task.reset_info()
        present = np.zeros(self.num_envs, dtype=bool)
        present[rows] = True
        out = _vector_info(info, present)
        if "numerical_error" in out:  # rows that cannot run (see BatchedTask)
            out["_numerical_error"] = present & self.task.doomed
        return self.task.observation(), out

    def step(self, actions):
        """Hold each sub-env's action over one ``decision_interval`` (s).

        Returns
        -------
        tuple
            (observations, rewards, terminated, truncated, info) with leading axis N; ``info``
            is a dict of arrays with ``_key`` masks; autoreset as ``autoreset_mode``.
        """
        values = self.task.parse_actions(actions)
        task = self.task
        frozen = None
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset.any():
            rows = np.flatnonzero(self._autoreset)
            task.reset([self._rngs[i] for i in rows], index=rows)
            self._episode_steps[rows] = 0
            frozen = self._autoreset.copy()
        # the reset rows stay put and report their fresh episode (reward terms 0)
        out: StepOutput = task.step(values, frozen)
        if frozen is None:
            frozen = np.zeros(self.num_envs, dtype=bool)
        moved = ~frozen
        self._episode_steps[moved] += 1
        terminated, truncated = out.terminated, out.truncated
        if self.max_episode_steps is not None:
            truncated |= (self._episode_steps >= self.max_episode_steps) & moved & ~terminated
        done = terminated | truncated
        info = _vector_info(out.info, np.ones(self.num_envs, dtype=bool), copy=False)
        if out.failed.any():
            errors = np.full(self.num_envs, None, dtype=object)
            for i, msg in out.errors.items():
                errors[i] = msg
            info["numerical_error"] = errors
            info["_numerical_error"] = out.failed.copy()
        obs = out.observation
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            rows = np.flatnonzero(done)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in rows:
                final_obs[i] = obs[i].copy()
            final_info = {key: value for key, value in info.items() if not key.startswith("_")}
            final_info = _vector_info(final_info, done)
            if "numerical_error" in final_info:
                final_info["_numerical_error"] &= out.failed
            task.reset([self._rngs[i] for i in rows], index=rows)
            self._episode_steps[rows] = 0
            fresh_obs = task.observation()
            fresh = task.reset_info()
            obs[rows] = fresh_obs[rows]
            if "numerical_error" in fresh and "numerical_error" not in info:
                info["numerical_error"] = np.full(self.num_envs, None, dtype=object)
                info["_numerical_error"] = np.zeros(self.num_envs, dtype=bool)
            for key, value in fresh.items():
                if key != "numerical_error":
                    info[key][rows] = value[rows]
            if "numerical_error" in info:
                new = fresh.get("numerical_error", np.full(self.num_envs, None, dtype=object))
                info["numerical_error"][rows] = new[rows]
                info["_numerical_error"][rows] = task.doomed[rows]
                if all(e is None for e in info["numerical_error"]):
                    # the failures are all in final_info: no all-None entry (torchrl stacks
                    # the values of an object array and needs one that is not None)
                    del info["numerical_error"], info["_numerical_error"]
            info["final_obs"] = final_obs
            info["_final_obs"] = done.copy()
            info["final_info"] = final_info
            info["_final_info"] = done.copy()
            self._autoreset[:] = False
        else:
            self._autoreset = done.copy()
        return obs, out.reward.copy(), terminated.copy(), truncated.copy(), info

    # ------------------------------------------------------------------ rendering
    def render(self) -> tuple[np.ndarray, ...] | None:
        """Return one (H, W, 3) uint8 frame per sub-env ("rgb_array")."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; make the vector env with "
                'render_mode="rgb_array"'
            )
            return None
        if self._renderer is None:
            self._renderer = Renderer(self.task, title=self.config.env_id)
        return tuple(self._renderer.frame(self.task.render_state(i)) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        """Drop the renderer."""
        self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the env without its matplotlib objects (rebuilt on demand)."""
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state


#: methods that act on the whole batch (refused by :meth:`VBIVectorEnv.call`)
_BATCH_METHODS = ("reset", "step", "close")
#: sub-env attributes that follow from the config
_READ_ONLY = ("np_random_seed", "observation_space", "action_space")


def _same(a: Any, b: Any) -> bool:
    """Tell whether two values are one object or compare equal (arrays: all elements)."""
    if a is b:
        return True
    try:
        return bool(np.all(a == b))
    except (TypeError, ValueError):
        return False


def _vector_info(
    info: dict[str, np.ndarray], present: np.ndarray, copy: bool = True
) -> dict[str, Any]:
    """Lay out ``info`` as Gymnasium's vector envs: each array with a ``_key`` mask.

    ``present`` is the mask of the sub-envs; ``copy=False`` where the values are fresh arrays
    already (a task's step info).
    """
    out: dict[str, Any] = {}
    for key, value in info.items():
        out[key] = np.array(value) if copy else value
        out[f"_{key}"] = present.copy()
    return out
