"""Short env-steps/s measurement of SpeedControl-v0, single and 64-env vector, one line.

    python scripts/bench_env_quick.py          # prints: single vector (env-steps/s)

A few seconds per run (2000 single-env steps after 200 of warm-up, 300 vector steps after 30),
so that two checkouts can be alternated many times in one command on a machine whose speed
drifts (scripts/bench_against.sh): the median of the rounds compares them where one long run
of each (scripts/bench_env.py) meets different machine states. ``decision_interval`` 0.05 s
(50 integrator steps per env step), random actions from a seeded action space.
"""

from __future__ import annotations

import time

import gymnasium as gym

import vbi_env  # noqa: F401  (registers the ids)


def single(steps: int = 2000, warm: int = 200) -> float:
    """Env-steps/s of one env (resets included)."""
    env = gym.make("vbi/SpeedControl-v0", decision_interval=0.05)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(warm + steps)]
    episode = 0

    def run(batch):
        nonlocal episode
        for a in batch:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                episode += 1
                env.reset(seed=episode)

    run(actions[:warm])
    t0 = time.perf_counter()
    run(actions[warm:])
    return steps / (time.perf_counter() - t0)


def vector(num_envs: int = 64, steps: int = 300, warm: int = 30) -> float:
    """Env-steps/s (num_envs x vector steps) of the native vector env (autoreset)."""
    venv = gym.make_vec(
        "vbi/SpeedControl-v0",
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        decision_interval=0.05,
    )
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(warm + steps)]
    for a in actions[:warm]:
        venv.step(a)
    t0 = time.perf_counter()
    for a in actions[warm:]:
        venv.step(a)
    return steps * num_envs / (time.perf_counter() - t0)


if __name__ == "__main__":
    print(f"{single():.0f} {vector():.0f}")
