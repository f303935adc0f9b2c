"""``vbi-study``: the Monte Carlo impact-factor study from the command line.

    vbi-study --preset paper-table3 --quick --out results/quick
    vbi-study --preset paper-table3 --convention all --out results/table3
    vbi-study --config examples/paper_table3.toml --speed 10 --speed 36kmh --out results/v
    vbi-study --out results/table3 --resume          # continue (config from study.json)
    vbi-study --preset driveby --quick --out results/driveby   # a drive-by data set

Settings apply in this order: the preset (default ``paper-table3``), the ``--config`` file,
``--quick``, then the other flags. A drive-by preset (``driveby``, ``driveby-span`` and their
``-quick`` twins; :mod:`vbi_env.study.driveby_runner`) takes ``--quick``, ``--speed``,
``--level``, ``--profiles``, ``--seed``, ``--chunk-size``, ``--sensor-noise`` and
``--record-interval``, and refuses the impact-factor study's other flags. Exit status: 0 on
success, 2 on bad input (unknown preset, convention or config key, non-positive counts or
speeds, an ``--out`` that holds another study), 130 when interrupted (finished crossings are
kept; rerun with ``--resume``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["build_parser", "config_from_args", "driveby_config_from_args", "main"]

EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``vbi-study``."""
    p = argparse.ArgumentParser(
        prog="vbi-study",
        description=(
            "Monte Carlo impact-factor study (the paper's Table 3) through vector rollouts of "
            "vbi/Crossing-v0."
        ),
        epilog=(
            "Speeds: m/s by default; '36kmh', '10 km/h' or '10m/s' are accepted, and "
            "--field-speeds adds the paper's field-test speeds 10, 20, 30, 40 km/h. "
            "Levels: G_d(n0) = the paper's S_r in m^3 (e.g. 512e-6), 'smooth' or an ISO class "
            "letter A..H (geometric mean). Outputs in --out: study.json, runs.csv, summary.csv, "
            "codes.csv, fig*.png, report.md. Running the same study into the same --out again "
            "recomputes it (the same numbers under the same BLAS thread setting, else to 1e-7 "
            "relative); --resume keeps its finished crossings and computes the "
            "rest; an --out holding a different study is refused (exit 2). "
            "Drive-by presets (driveby, driveby-quick, driveby-span, driveby-span-quick) write "
            "a labelled data set: driveby.json, chunks/chunk-*.npz (one file per chunk; "
            "--resume keeps the chunks written), labels.csv, scenarios.csv, baseline.csv, "
            "fig_driveby_f1.png (docs/study.md, Drive-by data set)."
        ),
    )
    g = p.add_argument_group("study")
    g.add_argument("--preset", help="study preset (default paper-table3; --list-presets)")
    g.add_argument("--config", metavar="FILE.toml", help="study TOML ([study] and [env] tables)")
    g.add_argument("--quick", action="store_true", help="small version: 10 profiles per cell")
    g.add_argument(
        "--convention",
        action="append",
        metavar="NAME",
        help="road convention: iso, paper-literal, paper-angular or all (repeatable)",
    )
    g.add_argument("--profiles", metavar="N", help="road profiles per level (seeds seed..seed+N-1)")
    g.add_argument("--speed", action="append", metavar="V", help="speed, m/s (repeatable)")
    g.add_argument(
        "--field-speeds", action="store_true", help="add the field-test speeds 10/20/30/40 km/h"
    )
    g.add_argument("--level", action="append", metavar="GD", help="roughness level (repeatable)")
    g.add_argument("--seed", metavar="S", help="seed of profile 0 (default 0)")
    g.add_argument(
        "--response",
        action="append",
        metavar="NAME",
        help="response whose 1+IM is reported: deflection (default), moment or all (repeatable)",
    )
    g.add_argument(
        "--points",
        metavar="SET",
        help="sections: auto (default), primary or standard (midspans, link slabs, beside "
        "interior supports)",
    )
    g.add_argument(
        "--point",
        action="append",
        metavar="X",
        help="a section: a deck position in m or a standard section name (repeatable; "
        "instead of --points)",
    )
    g.add_argument("--chunk-size", metavar="N", help="crossings per vector-env rollout")
    d = p.add_argument_group("drive-by data set (a drive-by preset only)")
    d.add_argument(
        "--sensor-noise",
        metavar="SIGMA",
        help="Gaussian noise on the vehicle accelerations, m/s^2 (rad/s^2 on a pitch DOF)",
    )
    d.add_argument(
        "--record-interval",
        metavar="K",
        help="keep every K-th integrator step (sampling rate 1/(K dt); default 10: 100 Hz)",
    )
    r = p.add_argument_group("running")
    r.add_argument("--out", metavar="DIR", help="output folder (default: print only)")
    r.add_argument("--resume", action="store_true", help="continue the study in --out")
    r.add_argument("--workers", metavar="N", help="run on a local Dask cluster of N workers")
    r.add_argument("--scheduler", metavar="ADDRESS", help="run on an existing Dask cluster")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument(
        "--no-figures", action="store_true", help="no PNG figures (report.md is still written)"
    )
    r.add_argument(
        "--threads",
        metavar="N",
        default="1",
        help="BLAS threads per process (default 1; 0: the library's default)",
    )
    p.add_argument("--list-presets", action="store_true", help="list the presets and exit")
    return p


_CONFIG_FLAGS = (
    "preset",
    "config",
    "convention",
    "profiles",
    "speed",
    "level",
    "seed",
    "chunk_size",
    "response",
    "points",
    "point",
)


def _int(name: str, text: str, low: int) -> int:
    from vbi_env.config import check_int, fail

    try:
        value = int(text)
    except ValueError:
        fail(f"--{name.replace('_', '-')}", text, f"must be an integer >= {low}")
    return check_int(f"--{name.replace('_', '-')}", value, low=low)


def config_from_args(args: argparse.Namespace):
    """Build the StudyConfig the arguments describe.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by :func:`build_parser`.

    Returns
    -------
    StudyConfig or None
        None when ``--resume`` is given without any config option (the study in ``--out``
        is continued).

    Raises
    ------
    ConfigError
        Bad input.
    """
    from vbi_env.study.config import FIELD_SPEEDS, StudyConfig
    from vbi_env.study.values import check_level, parse_speed

    given = any(getattr(args, k) is not None for k in _CONFIG_FLAGS)
    if args.resume and not given and not args.quick and not args.field_speeds:
        return None
    data: dict[str, Any] = {"study": {}, "env": {}}
    if args.config is not None:
        from vbi_env.study.config import load_config

        base = load_config(args.config)  # validates the file on its own
        data = base.to_dict()
        if args.preset is not None:  # the preset is the base, the file's tables override it
            data = {"study": {"preset": args.preset, **data["study"]}, "env": data["env"]}
            data = StudyConfig.from_dict(data, path=Path(args.config).name).to_dict()
    elif args.preset is not None:
        data["study"]["preset"] = args.preset
    else:
        data["study"]["preset"] = "paper-table3"
    cfg = StudyConfig.from_dict(data, path="config")
    if args.quick:
        cfg = cfg.quick()
    changes: dict[str, Any] = {}
    if args.convention:
        changes["conventions"] = list(args.convention)
    if args.profiles is not None:
        changes["profiles"] = _int("profiles", args.profiles, 1)
    speeds = [parse_speed(v, "--speed") for v in args.speed or []]
    if args.field_speeds:
        speeds += [v for v in FIELD_SPEEDS if v not in speeds]
    if speeds:
        changes["speeds"] = speeds
    if args.level:
        levels = []
        for text in args.level:
            try:
                value: Any = float(text)
            except ValueError:
                value = text
            levels.append(check_level("--level", value))
        changes["levels"] = levels
    if args.seed is not None:
        changes["seed"] = _int("seed", args.seed, 0)
    if args.chunk_size is not None:
        changes["chunk_size"] = _int("chunk_size", args.chunk_size, 1)
    if args.response:
        changes["responses"] = list(args.response)
    if args.points is not None and args.point:
        from vbi_env.config import fail

        fail("--point", args.point, "cannot be given with --points (give one of them)")
    if args.points is not None:
        changes["points"] = args.points
    if args.point:
        points: list[Any] = []
        for text in args.point:
            try:
                points.append(float(text))
            except ValueError:
                points.append(text)
        changes["points"] = points
    return cfg.replace(**changes) if changes else cfg


#: The impact-factor study's flags a drive-by data set refuses (it has no such key).
_STUDY_ONLY = ("config", "convention", "response", "points", "point")
#: The drive-by data set's flags an impact-factor study refuses.
_DRIVEBY_ONLY = ("sensor_noise", "record_interval")


def _flag(name: str) -> str:
    return f"--{name.replace('_', '-')}"


def _driveby_run(args: argparse.Namespace) -> bool:
    """Tell whether the arguments ask for a drive-by data set."""
    from vbi_env.study.driveby_config import is_driveby_preset
    from vbi_env.study.driveby_store import MANIFEST

    if args.preset is not None:
        return is_driveby_preset(args.preset)
    given = any(getattr(args, k) is not None for k in _CONFIG_FLAGS)
    return bool(
        args.resume and not given and args.out is not None and (Path(args.out) / MANIFEST).exists()
    )


def driveby_config_from_args(args: argparse.Namespace) -> Any:
    """Build the DrivebyConfig the arguments describe (None: resume the one in ``--out``).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by :func:`build_parser`, with a drive-by ``--preset``.

    Returns
    -------
    DrivebyConfig or None
        None when ``--resume`` is given without a preset.

    Raises
    ------
    ConfigError
        Bad input: a flag of the impact-factor study, a bad value.
    """
    from vbi_env.config import fail
    from vbi_env.study.driveby_config import driveby_preset

    for name in _STUDY_ONLY:
        value = getattr(args, name)
        if value is not None:
            fail(
                _flag(name),
                value,
                "a drive-by preset has no such setting (it takes --quick, --speed, --level, "
                "--profiles, --seed, --chunk-size, --sensor-noise, --record-interval)",
            )
    if args.field_speeds:
        fail("--field-speeds", True, "a drive-by preset has no such setting; give --speed")
    if args.preset is None:
        return None
    cfg = driveby_preset(args.preset)
    if args.quick:
        cfg = cfg.quick()
    changes: dict[str, Any] = {}
    if args.speed:
        changes["speeds"] = list(args.speed)
    if args.level:
        levels: list[Any] = []
        for text in args.level:
            try:
                levels.append(float(text))
            except ValueError:
                levels.append(text)
        changes["levels"] = levels
    for name, low in (("profiles", 1), ("seed", 0), ("chunk_size", 1), ("record_interval", 1)):
        if getattr(args, name) is not None:
            changes[name] = _int(name, getattr(args, name), low)
    if args.sensor_noise is not None:
        try:
            sigma = float(args.sensor_noise)
        except ValueError:
            fail("--sensor-noise", args.sensor_noise, "must be a number >= 0 (m/s^2)")
        changes["sensor_noise"] = {"vehicle_acceleration": sigma}
    return cfg.replace(**changes) if changes else cfg


def _list_presets() -> str:
    from vbi_env.study.config import PRESETS
    from vbi_env.study.driveby_config import DRIVEBY_PRESETS

    lines = [f"{name:<26}{p['study']['description']}" for name, p in PRESETS.items()]
    lines += [f"{name:<26}{p['description']}" for name, p in DRIVEBY_PRESETS.items()]
    return "\n".join(lines)


def _main_driveby(args: argparse.Namespace, usage_error: Callable[[str], int]) -> int:
    """``vbi-study`` with a drive-by preset (or resuming a drive-by folder)."""
    from vbi_env.config import ConfigError
    from vbi_env.study.driveby_runner import run_driveby

    try:
        config = driveby_config_from_args(args)
        threads = _int("threads", args.threads, 0)
        workers = None if args.workers is None else _int("workers", args.workers, 1)
        if args.resume and args.out is None:
            return usage_error("--resume needs --out DIR (the folder of the data set to continue)")
        return _run_and_report(
            run_driveby,
            config,
            args,
            threads,
            workers,
            kept="chunk files",
            written="data set",
            counts=lambda r: (
                r.n_crossings,
                f"{len(r.computed)} chunk(s)",
                len(r.reused) if r.reused else 0,
            ),
        )
    except ConfigError as err:
        return usage_error(str(err))


def _run_and_report(
    run: Callable[..., Any],
    config: Any,
    args: argparse.Namespace,
    threads: int,
    workers: int | None,
    *,
    kept: str,
    written: str,
    counts: Callable[[Any], tuple[int, str, int]],
) -> int:
    """Run a study or a data set with the CLI's options; print its table and a summary line.

    ``counts(result)`` gives the crossings, what was computed (as text) and how much was
    reused; ``kept`` names what an interrupt leaves behind, ``written`` what the folder holds.
    """
    try:
        result = run(
            config,
            out=args.out,
            resume=args.resume,
            workers=workers,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            figures=not args.no_figures,
            threads=threads or None,
        )
    except KeyboardInterrupt:
        where = f" in {args.out}; continue with --resume" if args.out else ""
        print(f"\nvbi-study: interrupted; finished {kept} are kept{where}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(result.table())
    crossings, computed, reused = counts(result)
    done = f"{computed} computed"
    if reused:
        done += f", {reused} reused from {args.out}"
    print(f"{crossings} crossings ({done}) in {result.elapsed:.2f} s", end="")
    print(f"; {written} in {args.out}/" if args.out else " (no --out: nothing written)")
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Run ``vbi-study``; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code or 0)
    if args.list_presets:
        print(_list_presets())
        return EXIT_OK

    from vbi_env.config import ConfigError, fail

    def usage_error(msg: str) -> int:
        print(f"vbi-study: error: {msg}", file=sys.stderr)
        return EXIT_USAGE

    if _driveby_run(args):
        return _main_driveby(args, usage_error)
    try:
        for name in _DRIVEBY_ONLY:
            if getattr(args, name) is not None:
                fail(
                    _flag(name),
                    getattr(args, name),
                    "only a drive-by preset (driveby, ...) has this setting",
                )
        config = config_from_args(args)
        threads = _int("threads", args.threads, 0)
        workers = None if args.workers is None else _int("workers", args.workers, 1)
        if args.resume and args.out is None:
            return usage_error("--resume needs --out DIR (the folder of the study to continue)")
        if config is None and not (Path(args.out) / "study.json").exists():
            return usage_error(
                f"--resume without a config needs an existing study in --out {args.out!r} "
                "(no study.json there); give --preset/--config to start one"
            )
        from vbi_env.study.runner import run_study

        return _run_and_report(
            run_study,
            config,
            args,
            threads,
            workers,
            kept="crossings",
            written="results",
            counts=lambda r: (len(r.runs), str(r.computed), r.reused),
        )
    except ConfigError as err:
        return usage_error(str(err))


if __name__ == "__main__":
    sys.exit(main())
