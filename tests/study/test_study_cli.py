"""vbi-study end to end: the README command, bad input (exit 2), kill and resume."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest
from study_support import PYTHON, REPO, SMALL_TOML, cli_env

from vbi_env.study.cli import main

FILES = ("study.json", "runs.csv", "summary.csv", "report.md")


def _read(out, names=FILES) -> dict[str, bytes]:
    return {n: (out / n).read_bytes() for n in names}


@pytest.fixture
def toml(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL_TOML)
    return path


def test_readme_command_runs_the_quick_study(tmp_path):
    """`vbi-study --preset paper-table3 --quick --out results/quick` in a fresh process."""
    out = tmp_path / "results" / "quick"
    proc = subprocess.run(
        [
            PYTHON,
            "-m",
            "vbi_env.study.cli",
            "--preset",
            "paper-table3",
            "--quick",
            "--out",
            str(out),
        ],
        cwd=tmp_path,
        env=cli_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    table = [ln for ln in lines if ln.startswith("iso ")]
    assert len(table) == 6, proc.stdout  # one line per level
    assert "paper-table3-quick" in lines[0]
    assert "60 crossings" in proc.stdout
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 60 and set(runs.profile) == set(range(10))
    for name in (
        *FILES,
        "fig05_road_profiles.png",
        "fig07_deflections.png",
        "fig10_impact_factor.png",
        "fig11_mean_impact_factor.png",
    ):
        assert (out / name).exists(), name


def test_cli_small_study_end_to_end(tmp_path, toml, capsys):
    out = tmp_path / "o"
    argv = [
        "--config",
        str(toml),
        "--convention",
        "all",
        "--speed",
        "10",
        "--speed",
        "36kmh",
        "--out",
        str(out),
        "--no-progress",
        "--no-figures",
    ]
    assert main(argv) == 2  # 36 km/h is 10 m/s: a repeated speed
    assert "must not repeat a speed" in capsys.readouterr().err
    assert not out.exists()
    argv[argv.index("36kmh")] = "54kmh"
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert (
        sum(ln.startswith(("iso ", "paper-literal ", "paper-angular ")) for ln in text.splitlines())
        == 3 * 3 * 2
    )
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 3 * 3 * 2 * 4
    assert set(runs.speed) == {10.0, 15.0}
    assert list(runs.convention.unique()) == ["iso", "paper-literal", "paper-angular"]
    # --resume of a finished study: nothing computed, files unchanged
    before = _read(out)
    assert main(["--out", str(out), "--resume", "--no-progress", "--no-figures"]) == 0
    assert "0 computed, 72 reused" in capsys.readouterr().out
    assert _read(out) == before


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--preset", "paper-tabel3"], "did you mean 'paper-table3'"),
        (["--convention", "isoo"], "did you mean 'iso'"),
        (["--profiles", "0"], "--profiles = 0 is not allowed: must be an integer >= 1"),
        (["--profiles", "-3"], "--profiles = -3"),
        (["--profiles", "many"], "--profiles = 'many'"),
        (["--speed", "0"], "--speed = 0.0 is not allowed: must be > 0"),
        (["--speed", "-10"], "--speed = -10.0 is not allowed: must be > 0"),
        (["--speed=-10kmh"], "--speed = -2.7777777777777777 is not allowed: must be > 0"),
        (["--level", "Z"], "--level = 'Z' is not allowed"),
        (["--workers", "0"], "--workers = 0"),
        (["--workers", "2", "--scheduler", "tcp://x:1"], "not allowed together"),
        (["--resume"], "--resume needs --out"),
        (["--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_input_exits_2(args, message, capsys, tmp_path):
    assert main([*args, "--no-progress"]) == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_bad_config_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL_TOML.replace("[env]\n", "[env]\napproach_lenght = 3.0\n"))
    out = tmp_path / "o"
    assert main(["--config", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'approach_lenght'" in err and "did you mean 'approach_length'" in err
    assert not out.exists()


def test_other_study_in_out_exits_2_and_keeps_the_results(tmp_path, toml, capsys):
    out = tmp_path / "o"
    assert main(["--config", str(toml), "--out", str(out), "--no-figures"]) == 0
    before = _read(out, ("study.json", "runs.csv", "summary.csv"))
    capsys.readouterr()
    for extra in ([], ["--resume"]):
        argv = ["--config", str(toml), "--profiles", "5", "--out", str(out), *extra]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "holds the results of a different study" in err and "profiles" in err
        assert _read(out, ("study.json", "runs.csv", "summary.csv")) == before


def test_sigkill_mid_study_then_resume_equals_uninterrupted(tmp_path, toml):
    """A study killed with SIGKILL while it appends chunks, resumed with --resume, ends with
    the same files as an uninterrupted run."""
    args = [
        "--config",
        str(toml),
        "--profiles",
        "4",
        "--chunk-size",
        "1",
        "--no-figures",
        "--no-progress",
    ]
    killed = tmp_path / "killed"
    # the CLI in a subprocess whose chunk 3 stalls (after writing its pid to ``stalled``):
    # the kill lands at a known point, after exactly chunks 0-2 (one row each) were appended,
    # however fast or slow the machine
    stall = (
        "import sys; import vbi_env.study.runner as runner; "
        "from study_support import compute_or_stall; "
        f"runner.compute_chunk = lambda spec: compute_or_stall({str(tmp_path)!r}, 3, spec); "
        "from vbi_env.study.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    env = cli_env()
    env["PYTHONPATH"] = str(Path(__file__).parent) + os.pathsep + env["PYTHONPATH"]
    proc = subprocess.Popen(
        [PYTHON, "-c", stall, *args, "--out", str(killed)],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    marker = tmp_path / "stalled"
    try:
        # a condition, not a time: the stall has begun once its pid line is written whole
        while not (marker.exists() and marker.read_text().endswith("\n")):
            if proc.poll() is not None:
                pytest.fail(f"the study ended before chunk 3: {proc.stderr.read().decode()}")
            time.sleep(0.01)
        assert int(marker.read_text()) == proc.pid
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    total = 3 * 4  # levels x profiles, one convention
    runs = killed / "runs.csv"
    done = runs.read_bytes().count(b"\n") - 1
    assert done == 3, done  # killed mid-study: chunks 0-2 durably on disk, nothing torn

    assert main([*args, "--out", str(killed), "--resume"]) == 0
    fresh = tmp_path / "fresh"
    assert main([*args, "--out", str(fresh)]) == 0
    assert _read(killed) == _read(fresh)
    assert len(pd.read_csv(killed / "runs.csv")) == total


def test_list_presets(capsys):
    assert main(["--list-presets"]) == 0
    out = capsys.readouterr().out
    assert "paper-table3 " in out and "paper-table3-calibrated" in out


def test_console_script_is_declared():
    text = (REPO / "pyproject.toml").read_text()
    assert 'vbi-study = "vbi_env.study.cli:main"' in text


def test_flags_compose_over_preset_and_file(toml):
    from vbi_env.study import FIELD_SPEEDS
    from vbi_env.study.cli import build_parser, config_from_args

    def cfg(*argv):
        return config_from_args(build_parser().parse_args(list(argv)))

    c = cfg(
        "--preset", "paper-table3", "--quick", "--profiles", "3", "--field-speeds", "--speed", "10"
    )
    assert c.profiles == 3 and c.name == "paper-table3-quick"
    assert c.speeds == (10.0, *FIELD_SPEEDS)
    c = cfg(
        "--config",
        str(toml),
        "--level",
        "smooth",
        "--level",
        "C",
        "--level",
        "1e-3",
        "--seed",
        "7",
        "--convention",
        "paper-literal",
        "--convention",
        "iso",
    )
    assert c.levels == (0.0, 256e-6, 1e-3) and c.seed == 7
    assert c.conventions == ("paper-literal", "iso")
    assert c.resolved_env()["bridge"]["name"] == "simply-supported"  # from the file
    # --preset with --config: the preset is the base, the file overrides it
    c = cfg("--preset", "paper-table3-calibrated", "--config", str(toml))
    assert c.profiles == 4 and c.resolved_env()["vehicle"]["engine"]["frequency"] > 0
    assert cfg("--out", "x", "--resume") is None  # continue the study stored in --out


def test_imports_stay_light():
    code = (
        "import sys, vbi_env, vbi_env.study, vbi_env.study.cli; "
        "print(sorted(m for m in ('dask', 'distributed', 'pandas', 'matplotlib', 'tqdm') "
        "if m in sys.modules))"
    )
    out = subprocess.run([PYTHON, "-c", code], env=cli_env(), capture_output=True, text=True)
    assert out.stdout.strip() == "[]", out.stderr
