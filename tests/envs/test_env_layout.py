"""The env package reads as its architecture: one job per module, imports one way only.

Every import counts, those inside functions too (grimp, import-linter's graph builder). The
generic modules never import an id's module: an id is its config class, its task's hooks and
its env classes, registered through :mod:`vbi_env.envs.spec`.
"""

from __future__ import annotations

from pathlib import Path

import pytest

grimp = pytest.importorskip("grimp")

ENVS = Path(__file__).resolve().parents[2] / "vbi_env" / "envs"

#: What each module of vbi_env.envs may import from its own package (a DAG, top to bottom).
ALLOWED: dict[str, set[str]] = {
    # one module per id: the task's hooks and the env classes
    "crossing": {"config", "single", "task", "vector"},
    # one module per task: its versions side by side (their hooks and env classes)
    "speed_control": {
        "actuator_task",
        "config",
        "actuator_config",
        "rewards",
        "single",
        "task",
        "vector",
    },
    "braking": {
        "actuator_task",
        "config",
        "actuator_config",
        "rewards",
        "single",
        "task",
        "vector",
    },
    # the Gymnasium faces of a task
    "single": {"actions", "engine", "observation", "options", "render", "task"},
    "vector": {"actions", "engine", "observation", "options", "render", "task"},
    "sb3": set(),  # goes through gymnasium.make_vec only
    # the batched scheduler and its parts
    # the v0 drive on the engine
    "task": {"actions", "config", "engine", "guards", "observation", "rewards", "spec"},
    # the engine: every id's and version's reset and decision step
    "engine": {"actions", "guards", "observation", "spec"},
    "spec": {"actions", "config", "actuator_config"},
    # the v1 control tasks: rigid-body trucks through their actuators
    "actuator_task": {
        "actions",
        "engine",
        "actuator_config",
        "guards",
        "observation",
        "options",
        "payload_simulators",
        "rewards",
        "spec",
        "sub_intervals",
        "task",
    },
    "sub_intervals": set(),  # the actuator sub-intervals of a v1 decision, planned first
    "payload_simulators": set(),  # one simulator per payload level
    # the former module paths, thin re-exports with a DeprecationWarning
    "observation_v1": {"observation"},
    "speed_control_v1": {"speed_control"},
    "braking_v1": {"braking"},
    "actuator_config": {"config"},
    "config_v1": {"actuator_config"},
    "actions": set(),
    "observation": set(),
    "rewards": set(),
    "guards": set(),
    "options": set(),
    "render": set(),
    "config": set(),
}


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("vbi_env", cache_dir=None)


def _env_imports(graph, name: str) -> set[str]:
    imported = graph.find_modules_directly_imported_by(f"vbi_env.envs.{name}")
    return {m.rsplit(".", 1)[1] for m in imported if m.startswith("vbi_env.envs.")}


#: the modules of the package
ON_DISK = sorted(p.stem for p in ENVS.glob("*.py") if p.stem != "__init__")


def test_every_module_is_declared():
    assert set(ON_DISK) <= set(ALLOWED)
    assert set(ALLOWED) <= set(ON_DISK)


@pytest.mark.parametrize("name", ON_DISK)
def test_imports_go_one_way(graph, name):
    """No module imports above itself (so no cycles, not even through function imports)."""
    extra = _env_imports(graph, name) - ALLOWED[name]
    assert not extra, f"vbi_env.envs.{name} imports {sorted(extra)}"
    assert "vbi_env.envs" not in graph.find_modules_directly_imported_by(f"vbi_env.envs.{name}"), (
        "a module imports the package (its __init__ imports the modules)"
    )


def test_allowed_imports_form_a_dag():
    done: set[str] = set()
    while len(done) < len(ALLOWED):
        ready = [m for m, deps in ALLOWED.items() if m not in done and deps <= done]
        assert ready, f"cycle among {sorted(set(ALLOWED) - done)}"
        done.update(ready)


def test_modules_stay_small():
    """One job per module: each under ~600 lines."""
    for path in ENVS.glob("*.py"):
        assert len(path.read_text().splitlines()) < 600, path.name
