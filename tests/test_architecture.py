"""The layering rules of docs/architecture.md hold: import-linter contracts, no outside refs,
scripts/ and tests/ apart."""

from __future__ import annotations

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_hold():
    """`lint-imports` (contracts in pyproject.toml): layers, forbidden imports, no cycles."""
    exe = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
    if not Path(exe).exists():
        pytest.fail("lint-imports is not installed: install the [dev] extra")
    proc = subprocess.run(
        [exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert re.search(r"Contracts: \d+ kept, 0 broken", proc.stdout), proc.stdout[-2000:]


def test_no_references_to_documents_outside_the_repository():
    pattern = re.compile(
        r"MODEL\.md|INTERFACE\.md|LAYOUT\.md|BENCHMARK\.md|\.\./shared|shared/design"
    )
    hits = []
    for folder in ("vbi_env", "agents", "scripts", "tests", "docs", "examples"):
        for path in sorted((ROOT / folder).rglob("*")):
            if path.suffix not in {".py", ".md", ".toml", ".sh"} or path == Path(__file__):
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if pattern.search(line):
                    hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    for name in ("README.md", "pyproject.toml"):
        for n, line in enumerate((ROOT / name).read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{name}:{n}: {line.strip()}")
    assert not hits, "\n".join(hits)


# ------------------------------------------------------------------------------------------
# scripts/ and tests/ use the packages only: neither imports nor loads the other's files
# ------------------------------------------------------------------------------------------

#: calls that load a Python file or module other than by import (running a script as a
#: subprocess is not one of them)
LOADERS = frozenset(
    {"spec_from_file_location", "SourceFileLoader", "run_path", "run_module", "exec", "compile"}
)
#: the calls that put a folder on the import path
PATH_EDITS = frozenset({"insert", "append", "extend", "addsitedir"})


def _names_folder(node: ast.AST, folder: str, tainted: set[str]) -> bool:
    """Whether expression ``node`` refers to ``folder``: a string naming it as a path part
    (``"tests"``, ``"tests/robustness"``, ``".../tests/x.py"``), or a name bound to such."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
            parts = re.split(r"[/\\]", sub.value)
            if folder in parts or (parts[0] == folder and len(parts) == 1):
                return True
            if re.fullmatch(rf"{folder}(\.\w+)*", sub.value):  # a module name
                return True
        if isinstance(sub, ast.Name) and sub.id in tainted:
            return True
    return False


def _call_name(func: ast.AST) -> str:
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")


def _is_sys_path(node: ast.AST) -> bool:
    return (
        isinstance(node, ast.Attribute)
        and node.attr == "path"
        and isinstance(node.value, ast.Name)
        and node.value.id == "sys"
    )


def crossings(source: str, folder: str) -> list[str]:
    """What in ``source`` imports or loads a file of ``folder`` (``"tests"`` or ``"scripts"``),
    or puts it on ``sys.path``: one line per finding, empty if none."""
    tree = ast.parse(source)
    tainted: set[str] = set()
    assigns = [n for n in ast.walk(tree) if isinstance(n, ast.Assign | ast.AnnAssign)]
    changed = True
    while changed:  # names bound to paths into the folder, through other names too
        changed = False
        for node in assigns:
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names = [t.id for t in targets if isinstance(t, ast.Name) and t.id not in tainted]
            if names and node.value is not None and _names_folder(node.value, folder, tainted):
                tainted.update(names)
                changed = True
    out = []
    for node in ast.walk(tree):
        where = f"line {getattr(node, 'lineno', '?')}"
        if isinstance(node, ast.Import):
            out += [
                f"{where}: import {a.name}"
                for a in node.names
                if a.name == folder or a.name.startswith(f"{folder}.")
            ]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == folder or node.module.startswith(f"{folder}."):
                out.append(f"{where}: from {node.module} import ...")
        elif isinstance(node, ast.Call):
            name = _call_name(node.func)
            args = [*node.args, *(k.value for k in node.keywords)]
            refers = any(_names_folder(a, folder, tainted) for a in args)
            on_path = name in PATH_EDITS and (
                _is_sys_path(getattr(node.func, "value", None)) or name == "addsitedir"
            )
            if refers and (name in LOADERS or name == "import_module" or on_path):
                out.append(f"{where}: {name}(...) of a path or module in {folder}/")
        elif isinstance(node, ast.Assign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            hits_path = any(
                _is_sys_path(t) or (isinstance(t, ast.Subscript) and _is_sys_path(t.value))
                for t in targets
            )
            if hits_path and _names_folder(node.value, folder, tainted):
                out.append(f"{where}: sys.path edited with a path in {folder}/")
    return out


@pytest.mark.parametrize(
    ("source", "folder", "found"),
    [
        ("import tests.robustness.fuzz_support", "tests", True),
        ("from tests.robustness import fuzz_support", "tests", True),
        ("import testsuite\nfrom vbi_env import tests", "tests", False),
        ("import sys\nsys.path.insert(0, str(ROOT / 'tests' / 'robustness'))", "tests", True),
        ("import sys\nP = ROOT / 'tests'\nQ = P / 'x'\nsys.path.append(str(Q))", "tests", True),
        ("import sys\nsys.path[:0] = ['tests/robustness']", "tests", True),
        ("import sys\nsys.path += [str(ROOT / 'tests')]", "tests", True),
        ("import sys\nsys.path.insert(0, str(ROOT))", "tests", False),
        ("print('see tests/robustness/test_robust_fuzz.py')", "tests", False),
        ("from scripts.fuzz import main", "scripts", True),
        (
            "S = Path(__file__).parents[2] / 'scripts' / 'x.py'\n"
            "spec = importlib.util.spec_from_file_location('x', S)",
            "scripts",
            True,
        ),
        ("runpy.run_path(str(ROOT / 'scripts' / 'soak.py'))", "scripts", True),
        ("runpy.run_module('scripts.soak')", "scripts", True),
        ("importlib.import_module('scripts.soak')", "scripts", True),
        ("exec(open('scripts/soak.py').read())", "scripts", True),
        (
            "S = ROOT / 'scripts' / 'soak.py'\nsubprocess.run([sys.executable, str(S)])",
            "scripts",
            False,
        ),
        (
            "E = ROOT / 'examples'\nimportlib.util.spec_from_file_location('e', E / 'a.py')",
            "scripts",
            False,
        ),
    ],
)
def test_the_crossing_check_finds_imports_loads_and_path_edits(source, folder, found):
    assert bool(crossings(source, folder)) == found, crossings(source, folder)


@pytest.mark.parametrize(("where", "other"), [("scripts", "tests"), ("tests", "scripts")])
def test_scripts_and_tests_neither_import_nor_load_each_other(where, other):
    """scripts/ never imports tests/ nor puts it on sys.path; tests/ never imports from
    scripts/ nor loads a file of it by path (running a script as a subprocess is fine): what
    both need lives in the packages."""
    hits = []
    for path in sorted((ROOT / where).rglob("*.py")):
        for finding in crossings(path.read_text(encoding="utf-8"), other):
            hits.append(f"{path.relative_to(ROOT)}: {finding}")
    assert not hits, "\n".join(hits)
