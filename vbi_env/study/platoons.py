"""Platoons in a study: the ``study.platoons`` tables, checked and labelled.

A study with ``platoons`` runs once per platoon (each a vehicle table ``{vehicles = [...],
headway = [...]}``, docs/model.md §10, set as the study's ``env.vehicle``), each in a folder of
its own named by :func:`platoon_label`, and reports them side by side
(:mod:`vbi_env.study.platoon_report`).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from vbi_env.config.platoon import PlatoonConfig, coerce_platoon, is_platoon
from vbi_env.errors import check_sequence, fail

__all__ = ["check_platoons", "platoon_label"]


def check_platoons(path: str, value: Any) -> tuple[dict[str, Any], ...]:
    """Check ``study.platoons``: distinct platoon tables, each checked by coerce_platoon.

    Parameters
    ----------
    path : str
        Name of the key, for the messages.
    value : Any
        A list of platoon tables (a table of one vehicle is that vehicle alone).

    Returns
    -------
    tuple of dict
        The tables, plain (as TOML holds them).
    """
    out = []
    for i, table in enumerate(check_sequence(path, value)):
        if not (isinstance(table, Mapping) and is_platoon(table)):
            fail(f"{path}[{i}]", table, "a platoon table {vehicles = [...], headway = [...] (m)}")
        coerce_platoon(table, f"{path}[{i}]")
        out.append(copy.deepcopy(dict(table)))
    labels = [platoon_label(t) for t in out]
    for i, label in enumerate(labels):
        if labels.index(label) != i:
            fail(f"{path}[{i}]", out[i], f"repeats the platoon {label!r}")
    return tuple(out)


def platoon_label(table: Mapping[str, Any]) -> str:
    """Return a folder-safe label of a platoon table: ``2x-foton-dumper-10m``, ``foton-dumper``.

    The vehicles (``<n>x-<name>`` when they are all the same), then the headways (m).
    """
    cfg = coerce_platoon(table, "platoon")
    members = cfg.vehicles if isinstance(cfg, PlatoonConfig) else (cfg,)
    names = [v.name for v in members]
    who = (
        f"{len(names)}x-{names[0]}" if len(set(names)) == 1 and len(names) > 1 else "+".join(names)
    )
    gaps = cfg.headway if isinstance(cfg, PlatoonConfig) else ()
    if not gaps:
        return who
    if len(set(gaps)) == 1:
        return f"{who}-{gaps[0]:g}m"
    return f"{who}-{'-'.join(f'{g:g}' for g in gaps)}m"
