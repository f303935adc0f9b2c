"""The study package reads as its architecture: one job per module, imports one way only.

Every import counts, those inside functions too (grimp, import-linter's graph builder).
"""

from __future__ import annotations

from pathlib import Path

import pytest

grimp = pytest.importorskip("grimp")

STUDY = Path(__file__).resolve().parents[2] / "vbi_env" / "study"

#: What each module of vbi_env.study may import from its own package (a DAG, top to bottom).
ALLOWED: dict[str, set[str]] = {
    "cli": {"config", "runner", "values", "driveby_config", "driveby_runner", "driveby_store"},
    "runner": {
        "chunks",
        "config",
        "distributed",
        "figures",
        "figures_extra",
        "platoon_report",
        "presets",
        "report",
        "result",
        "store",
        "summary",
        "traffic_report",
    },
    "result": {"chunks", "config", "report", "store", "summary"},
    "store": {"chunks", "config", "summary", "values"},
    "report": {"codes", "confidence", "figures", "values"},
    "figures_extra": {"codes", "confidence", "figures"},
    "chunks": {"config", "sections", "values"},
    "summary": {"codes", "confidence", "config", "values"},
    "figures": set(),
    "distributed": set(),
    "config": {"env_table", "presets", "sections", "traffic_config", "values"},
    "env_table": set(),
    "platoon_report": {"config", "result", "store"},
    # traffic and the meeting study (docs/study.md, "Traffic: vehicles meeting on the deck")
    "traffic_report": {"config", "figures", "platoon_report", "result", "traffic_config"},
    "traffic_config": {"sections"},
    "presets": set(),
    "values": set(),
    "sections": set(),
    "codes": set(),
    "confidence": set(),
    # the drive-by data set (docs/study.md, "Drive-by data set")
    "driveby_runner": {
        "distributed",
        "driveby_analysis",
        "driveby_chunks",
        "driveby_config",
        "driveby_figure",
        "driveby_store",
    },
    "driveby_store": {"driveby_chunks", "driveby_config", "store"},
    "driveby_figure": set(),
    "driveby_chunks": {"driveby_config", "values"},
    "driveby_config": {"presets", "values"},
    "driveby_analysis": set(),
}


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("vbi_env", cache_dir=None)


def _study_imports(graph, name: str) -> set[str]:
    imported = graph.find_modules_directly_imported_by(f"vbi_env.study.{name}")
    return {m.rsplit(".", 1)[1] for m in imported if m.startswith("vbi_env.study.")}


def test_every_module_is_declared():
    on_disk = {p.stem for p in STUDY.glob("*.py") if p.stem != "__init__"}
    assert on_disk == set(ALLOWED)


@pytest.mark.parametrize("name", sorted(ALLOWED))
def test_imports_go_one_way(graph, name):
    """No module imports above itself (so no cycles, not even through function imports)."""
    extra = _study_imports(graph, name) - ALLOWED[name]
    assert not extra, f"vbi_env.study.{name} imports {sorted(extra)}"
    assert "vbi_env.study" not in graph.find_modules_directly_imported_by(
        f"vbi_env.study.{name}"
    ), "a module imports the package (its __init__ imports the modules)"


def test_allowed_imports_form_a_dag():
    done: set[str] = set()
    order = []
    while len(done) < len(ALLOWED):
        ready = [m for m, deps in ALLOWED.items() if m not in done and deps <= done]
        assert ready, f"cycle among {sorted(set(ALLOWED) - done)}"
        done.update(ready)
        order += sorted(ready)
    assert order[-1] == "cli"


def test_no_import_cycle_in_the_package(graph):
    for name in ALLOWED:
        module = f"vbi_env.study.{name}"
        for other in graph.find_modules_that_directly_import(module):
            if other.startswith("vbi_env.study.") and other != module:
                assert not graph.chain_exists(importer=module, imported=other), (module, other)


def test_report_is_a_leaf(graph):
    """The report renders results: it never runs, stores or computes anything."""
    upstream = graph.find_upstream_modules("vbi_env.study.report")
    forbidden = {"runner", "result", "store", "chunks", "distributed", "cli"}
    study = {m.rsplit(".", 1)[1] for m in upstream if m.startswith("vbi_env.study.")}
    assert not study & forbidden, sorted(study & forbidden)


@pytest.mark.parametrize("path", sorted(STUDY.glob("*.py")), ids=lambda p: p.name)
def test_modules_stay_small(path):
    """Modules under ~600 lines."""
    assert len(path.read_text(encoding="utf-8").splitlines()) <= 600, path.name
