"""The agents package: one job per module, layered, no imports inside functions but the
optional heavy libraries, nothing read from inside an env."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

AGENTS = Path(__file__).resolve().parents[2] / "agents"

#: each module may import agents modules of earlier layers only
LAYERS: tuple[tuple[str, ...], ...] = (
    ("policies", "tables", "suite_v1", "plugin", "roughness"),
    ("learned", "suite_v2", "experts"),
    ("registry", "rollout_v1", "learned_v1"),
    ("rollout", "oracle", "pulsing"),
    ("metrics", "scores", "set_point", "references"),
    ("plots", "plots_v1", "discounting", "expert_calibration", "policy_search"),
    ("bench_v1",),
    ("train", "train_v1"),
    ("training",),
    ("bench_v2",),
    ("evaluate",),
)
#: the only imports allowed inside functions: optional, heavy libraries
LAZY = ("torch", "stable_baselines3", "matplotlib", "rliable", "arch", "cma")
#: the env modules an agent may import (the package's public names, the reward helpers and the
#: SB3 adapter) besides the core's kernel threads
ENV_MODULES = (
    "vbi_env.envs",
    "vbi_env.envs.rewards",
    "vbi_env.envs.sb3",
    "vbi_env.core",
    "vbi_env.config.canonical",
)

MODULES = sorted(p.stem for p in AGENTS.glob("*.py") if p.stem != "__init__")


def _imports(tree: ast.Module) -> list[tuple[str, bool]]:
    """(imported module, at module level) of every import statement."""
    top = {id(node) for node in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(alias.name, id(node) in top) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.module, id(node) in top))
    return out


def test_every_module_has_a_layer_and_stays_small():
    layered = {m for layer in LAYERS for m in layer}
    assert set(MODULES) == layered
    for name in MODULES:
        lines = (AGENTS / f"{name}.py").read_text().count("\n")
        assert lines < 600, f"agents/{name}.py has {lines} lines"


@pytest.mark.parametrize("name", MODULES)
def test_imports_follow_the_layers(name):
    level = next(i for i, layer in enumerate(LAYERS) if name in layer)
    below = {m for layer in LAYERS[:level] for m in layer}
    for module, top_level in _imports(ast.parse((AGENTS / f"{name}.py").read_text())):
        if not top_level:
            assert module.split(".")[0] in LAZY, f"agents.{name} imports {module} in a function"
        if module.startswith("agents."):
            assert module.split(".")[1] in below, f"agents.{name} imports {module}"
        if module.startswith("vbi_env"):
            assert module in ENV_MODULES, f"agents.{name} imports {module}"


def test_no_module_reads_inside_an_env():
    for name in MODULES:
        text = (AGENTS / f"{name}.py").read_text()
        for inside in (".task.", ".task\n", "unwrapped.task", "envs.base"):
            assert inside not in text, f"agents/{name}.py reads {inside.strip()!r}"


def test_importing_the_agents_imports_no_torch_sb3_or_matplotlib():
    code = (
        "import sys, agents, agents.evaluate, agents.train, agents.plots, agents.bench_v1\n"
        "import agents.train_v1, agents.pulsing\n"
        f"print(sorted(m for m in {LAZY!r} if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=AGENTS.parent,
    )
    assert out.stdout.strip() == "[]"
