"""The fuzz harness (vbi_env.fuzz) reads as its architecture: one job per module, imports one
way only (every import counts, those inside functions too), and ``import vbi_env`` leaves it
out."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

grimp = pytest.importorskip("grimp")

FUZZ = Path(__file__).resolve().parents[2] / "vbi_env" / "fuzz"

#: what each module of vbi_env.fuzz may import from its own package (a DAG, top to bottom)
ALLOWED: dict[str, set[str]] = {
    "runner": {"cases", "configs", "options"},
    "cases": {"configs", "mutations"},
    "configs": set(),
    "mutations": set(),
    "options": set(),
}


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("vbi_env", cache_dir=None)


def test_every_module_is_declared():
    assert {p.stem for p in FUZZ.glob("*.py") if p.stem != "__init__"} == set(ALLOWED)


@pytest.mark.parametrize("name", sorted(ALLOWED))
def test_imports_go_one_way(graph, name):
    imported = graph.find_modules_directly_imported_by(f"vbi_env.fuzz.{name}")
    own = {m.rsplit(".", 1)[1] for m in imported if m.startswith("vbi_env.fuzz.")}
    assert own <= ALLOWED[name], f"vbi_env.fuzz.{name} imports {sorted(own - ALLOWED[name])}"
    assert "vbi_env.fuzz" not in imported, "a module imports the package (its __init__)"
    outside = {m for m in imported if m.startswith("vbi_env.") and "fuzz" not in m}
    assert all(not m.startswith("vbi_env.study.") or m == "vbi_env.study.config" for m in outside)


@pytest.mark.parametrize("path", sorted(FUZZ.glob("*.py")), ids=lambda p: p.name)
def test_modules_stay_small(path):
    assert len(path.read_text(encoding="utf-8").splitlines()) < 600, path.name


def test_importing_the_package_leaves_the_harness_out():
    code = "import sys, vbi_env, vbi_env.study; print('vbi_env.fuzz' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
