"""The frozen envs' golden rollouts: fixed seeds, actions and reset options, and how to record them.

``tests/envs/test_v0_golden.py`` and ``tests/envs/test_v1_golden.py`` replay these cases and
compare observations, rewards, flags and every numeric ``info`` entry with the stored files
under the reproducibility policy (``vbi_env.core.reproducibility``). Regenerate a file only for
a change that is meant to alter that version's trajectories (none is: v0 and v1 are frozen)::

    python -m tests.envs.golden v1     # from the repository root; writes tests/data/v1_golden.npz

``tests/data/v0_golden.npz`` was written at commit 75389fa (OpenBLAS SkylakeX kernels),
``tests/data/v1_golden.npz`` at the commit that built every model under one BLAS thread
(OpenBLAS Haswell kernels, AMD EPYC).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

import vbi_env  # noqa: F401  (registers the env ids)
from vbi_env.core.reproducibility import (
    REPRODUCIBILITY_RTOL,
    RUNNING_RATIO_RTOL,
    assert_reproducible,
)

DATA = Path(__file__).resolve().parents[1] / "data"


class Case(NamedTuple):
    """One recorded rollout."""

    name: str
    env_id: str
    config: dict[str, Any]
    num_envs: int | None  # None: a single env (reset again when an episode ends)
    steps: int
    seed: int
    options: dict[str, Any] | None = None  # the first reset's options


CASES: dict[str, tuple[Case, ...]] = {
    "v0": (
        Case("crossing_default", "vbi/Crossing-v0", {"road": "C"}, None, 30, 3),
        Case("speed_default", "vbi/SpeedControl-v0", {}, None, 60, 7),
        Case("braking_default", "vbi/Braking-v0", {}, None, 60, 8),
        Case("crossing_vec", "vbi/Crossing-v0", {"road": "B", "decision_interval": 0.2}, 3, 25, 4),
        Case("speed_vec", "vbi/SpeedControl-v0", {"road": "B", "decision_interval": 0.2}, 3, 40, 5),
        Case("braking_vec", "vbi/Braking-v0", {"road": "B", "decision_interval": 0.2}, 3, 40, 6),
        Case(
            "speed_numpy",
            "vbi/SpeedControl-v0",
            {"backend": "numpy", "bridge": "simply-supported", "decision_interval": 0.2},
            None,
            30,
            9,
        ),
    ),
    "v1": (
        Case("speed_full", "vbi/SpeedControl-v1", {}, None, 150, 11),
        Case(
            "speed_onboard",
            "vbi/SpeedControl-v1",
            {"observation": "onboard", "sensor_noise": 0.05},
            None,
            60,
            12,
        ),
        Case(
            "speed_pinned",
            "vbi/SpeedControl-v1",
            {},
            None,
            40,
            13,
            {"road": "D", "payload": 0.0, "initial_speed": 14.0},
        ),
        Case("braking_full", "vbi/Braking-v1", {}, None, 60, 14),
        Case("braking_onboard", "vbi/Braking-v1", {"observation": "onboard"}, None, 60, 15),
        Case(
            "braking_pinned",
            "vbi/Braking-v1",
            {"observation": "onboard"},
            None,
            40,
            16,
            {"road": "A", "payload": 1.0},
        ),
        Case(
            "speed_vec",
            "vbi/SpeedControl-v1",
            {"road_classes": ("B", "C", "D")},
            3,
            40,
            17,
            {"payload": [0.0, 0.5, 1.0]},
        ),
        Case("braking_vec", "vbi/Braking-v1", {"observation": "onboard"}, 3, 40, 18),
        Case(
            "speed_numpy",
            "vbi/SpeedControl-v1",
            {"backend": "numpy", "bridge": "simply-supported"},
            None,
            30,
            19,
        ),
    ),
}


def golden_file(version: str) -> Path:
    """The stored rollouts of one env version."""
    return DATA / f"{version}_golden.npz"


def actions_for(env_id: str, steps: int, num_envs: int | None, seed: int) -> np.ndarray:
    """Uniform actions in [-1, 1] (zeros for the passive ``Crossing`` ids), fixed by ``seed``."""
    rng = np.random.default_rng(1000 + seed)
    shape = (steps,) if num_envs is None else (steps, num_envs)
    if env_id.startswith("vbi/Crossing"):
        return np.zeros(shape, dtype=np.int64)
    return rng.uniform(-1.0, 1.0, size=(*shape, 1)).astype(np.float32)


def numeric_info(info: dict[str, Any]) -> dict[str, np.ndarray]:
    """Every numeric info entry (bools as 0/1) as a float64 array; private '_' masks dropped."""
    out = {}
    for key, value in sorted(info.items()):
        if key.startswith("_") or isinstance(value, dict | str):
            continue
        arr = np.asarray(value)
        if arr.dtype.kind in "biuf":
            out[key] = arr.astype(np.float64)
    return out


def rollout(case: Case) -> dict[str, np.ndarray]:
    """Stacked observations, rewards, terminated, truncated and info of one seeded rollout."""
    if case.num_envs is None:
        env = gym.make(case.env_id, **case.config)
    else:
        env = gym.make_vec(
            case.env_id,
            num_envs=case.num_envs,
            vectorization_mode="vector_entry_point",
            **case.config,
        )
    obs, info = env.reset(seed=case.seed, options=case.options)
    record: dict[str, list[np.ndarray]] = {"obs": [np.asarray(obs, np.float64)]}
    infos = [numeric_info(info)]
    for action in actions_for(case.env_id, case.steps, case.num_envs, case.seed):
        obs, reward, terminated, truncated, info = env.step(action)
        record["obs"].append(np.asarray(obs, np.float64))
        record.setdefault("reward", []).append(np.asarray(reward, np.float64))
        record.setdefault("terminated", []).append(np.asarray(terminated, np.float64))
        record.setdefault("truncated", []).append(np.asarray(truncated, np.float64))
        infos.append(numeric_info(info))
        if case.num_envs is None and (terminated or truncated):
            obs, info = env.reset()
            record["obs"].append(np.asarray(obs, np.float64))
            infos.append(numeric_info(info))
    env.close()
    out = {key: np.stack(values) for key, values in record.items()}
    # the info of every step, key by key (keys absent at a step, e.g. reset infos, are NaN)
    keys = sorted({k for i in infos for k in i})
    for key in keys:
        shape = next(i[key].shape for i in infos if key in i)
        out[f"info.{key}"] = np.stack(
            [
                i[key] if key in i and i[key].shape == shape else np.full(shape, np.nan)
                for i in infos
            ]
        )
    return out


def stored(version: str, name: str) -> dict[str, np.ndarray]:
    """The recorded arrays of one case, keyed as :func:`rollout` returns them."""
    with np.load(golden_file(version)) as data:
        return {k.split("/", 1)[1]: data[k] for k in data.files if k.startswith(name + "/")}


#: The running ratios R_D(t) / R_S(t) among the recorded arrays (``RUNNING_RATIO_RTOL``).
RUNNING_RATIOS = frozenset({"info.daf", "info.im", "info.daf_monitors"})


def assert_unchanged(version: str, case: Case) -> None:
    """Replay ``case`` and compare every array with the stored one under the policy."""
    expected = stored(version, case.name)
    got = rollout(case)
    # new info keys are allowed (CHANGELOG: versioning policy); every recorded one must stay
    missing = sorted(set(expected) - set(got))
    assert not missing, f"{case.name}: no longer recorded: {missing}"
    for key, want in expected.items():
        rtol = RUNNING_RATIO_RTOL if key in RUNNING_RATIOS else REPRODUCIBILITY_RTOL
        assert_reproducible(
            got[key], want, float32=key == "obs", rtol=rtol, err_msg=f"{case.name}: {key}"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("version", choices=sorted(CASES), help="the env version to record")
    args = parser.parse_args(argv)
    data = {
        f"{case.name}/{key}": value
        for case in CASES[args.version]
        for key, value in rollout(case).items()
    }
    out = golden_file(args.version)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, **data)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
