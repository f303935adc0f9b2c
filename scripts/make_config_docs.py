"""Write the config key tables of docs/envs.md from the key declarations.

Every config key is declared once (``vbi_env.config.declare.param``: default, unit, allowed
values, doc). This script renders those declarations as Markdown tables between marker
comments in ``docs/envs.md``::

    <!-- BEGIN generated: vbi/SpeedControl-v0 -->
    ...
    <!-- END generated -->

one block per env id (the Crossing-v0 block has every shared key; a control task's block has
the keys it adds or gives another default), per config table a preset or dict can hold
(``bridge``, ``vehicle``, ``road``, ...) and for the study's ``[study]`` table. Text outside
the markers is left as it is.

Usage::

    python scripts/make_config_docs.py            # rewrite docs/envs.md
    python scripts/make_config_docs.py --check    # exit 1 if docs/envs.md is not up to date
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from vbi_env.config import (
    AxleConfig,
    BridgeConfig,
    DamageZoneConfig,
    DampingConfig,
    EngineConfig,
    LinkSlabConfig,
    RoadConfig,
    SegmentConfig,
    SupportConfig,
    VehicleConfig,
)
from vbi_env.config.declare import Row, declared, describe
from vbi_env.config.payload import PayloadConfig
from vbi_env.config.rigid_vehicle import (
    ActuatorConfig,
    BodyConfig,
    RigidAxleConfig,
    RigidVehicleConfig,
    TrailerConfig,
)
from vbi_env.envs.spec import ENV_DEFINITIONS
from vbi_env.study.config import StudyConfig

DOC = Path(__file__).resolve().parent.parent / "docs" / "envs.md"

BLOCK = re.compile(
    r"(<!-- BEGIN generated: (?P<name>[^ ]+) -->\n)(?P<body>.*?)(<!-- END generated -->)",
    re.DOTALL,
)

#: The config tables a preset name or a dict stands for, by the key that holds them.
TABLES: dict[str, type] = {
    "bridge": BridgeConfig,
    "bridge.damping": DampingConfig,
    "bridge.damage[i]": DamageZoneConfig,
    "bridge.link_slab": LinkSlabConfig,
    "bridge.segments[i]": SegmentConfig,
    "bridge.supports[i]": SupportConfig,
    "vehicle": VehicleConfig,
    "vehicle.axles[i]": AxleConfig,
    "vehicle.engine": EngineConfig,
    "rigid-vehicle": RigidVehicleConfig,
    "vehicle.body": BodyConfig,
    "vehicle.trailer": TrailerConfig,
    "rigid-vehicle.axles[i]": RigidAxleConfig,
    "vehicle.actuator": ActuatorConfig,
    "road": RoadConfig,
    "payload": PayloadConfig,
}


def _cell(text: str) -> str:
    """Text for a table cell: pipes escaped, units and code as Markdown code."""
    return text.replace("|", "\\|")


def render(rows: list[Row]) -> str:
    """A Markdown table of key rows (key, default, unit, allowed, doc)."""
    lines = ["| key | default | unit | allowed | meaning |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        unit = "–" if r.unit == "-" else r.unit
        lines.append(
            f"| `{r.key}` | `{_cell(r.default)}` | {_cell(unit)} | {_cell(r.allowed)} | "
            f"{_cell(r.doc)} |"
        )
    return "\n".join(lines) + "\n"


def env_rows(env_id: str) -> list[Row]:
    """The key rows of one env id: every key for Crossing-v0; for the other ids the keys the
    task adds or gives another default than Crossing-v0.
    """
    config_class = ENV_DEFINITIONS[env_id].config_class
    rows = describe(config_class)
    base_class = ENV_DEFINITIONS[next(iter(ENV_DEFINITIONS))].config_class
    if config_class is base_class:
        return rows
    base = {(r.key, r.default) for r in describe(base_class)}
    return [r for r in rows if (r.key, r.default) not in base]


def blocks() -> dict[str, str]:
    """Marker name -> generated Markdown."""
    out = {env_id: render(env_rows(env_id)) for env_id in ENV_DEFINITIONS}
    for name, cls in TABLES.items():
        out[name] = render(describe(cls))
    out["study"] = render(describe(StudyConfig))
    return out


def update(text: str, generated: dict[str, str]) -> str:
    """``text`` with every marked block replaced by its generated content."""
    seen = set()

    def replace(match: re.Match) -> str:
        name = match.group("name")
        if name not in generated:
            raise SystemExit(f"{DOC}: unknown generated block {name!r}")
        seen.add(name)
        return match.group(1) + generated[name] + match.group(4)

    new = BLOCK.sub(replace, text)
    missing = sorted(set(generated) - seen)
    if missing:
        raise SystemExit(f"{DOC}: no marker block for {', '.join(missing)}")
    return new


def main(argv: list[str] | None = None) -> int:
    """Rewrite (or with ``--check`` compare) docs/envs.md; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the file differs")
    args = parser.parse_args(argv)
    text = DOC.read_text(encoding="utf-8")
    new = update(text, blocks())
    if args.check:
        if new != text:
            print(f"{DOC} is out of date: run python scripts/make_config_docs.py")
            return 1
        return 0
    if new != text:
        DOC.write_text(new, encoding="utf-8")
        print(f"wrote {DOC}")
    return 0


_ = declared  # the declaration reader, for readers of this script

if __name__ == "__main__":
    sys.exit(main())
