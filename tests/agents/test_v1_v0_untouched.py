"""``vbi-bench`` without ``--suite`` (or with ``--suite v0``) is the v0 benchmark, unchanged;
``--suite`` is an option of the one argparse CLI, shown by ``--help`` of either suite."""

from __future__ import annotations

import csv

import pytest

from agents.evaluate import SUITES, main, parse_args


def test_the_default_suite_is_v0():
    assert SUITES == ("v0", "v1", "v2")
    assert parse_args([]).suite == "v0"
    assert parse_args(["--quick"]).suite == "v0"
    assert parse_args(["--suite", "v0", "--out", "x.csv"]).out.name == "x.csv"
    v1 = parse_args(["--suite", "v1", "--quick"])
    assert v1.suite == "v1" and v1.quick and v1.out.name == "results_v1.csv"
    assert parse_args(["--quick", "--suite=v1", "--observations", "full"]).observations == ["full"]
    v2 = parse_args(["--suite", "v2", "--test-seed", "5"])
    assert v2.suite == "v2" and v2.test_seed == 5 and v2.out.name == "results_v2.csv"


@pytest.mark.parametrize(
    "argv", [["--help"], ["--suite", "v1", "--help"], ["--suite", "v2", "--help"]]
)
def test_help_shows_the_suite_option(argv, capsys):
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "--suite {v0,v1,v2}" in out
    assert ("--observations" in out) == (argv[0] == "--suite")  # the chosen suite's own options
    assert ("--test-seed" in out) == ("v2" in argv)


def test_a_bad_suite_or_an_option_of_the_other_suite_is_refused(capsys):
    assert main(["--suite", "v3"]) == 2
    assert "invalid choice: 'v3'" in capsys.readouterr().err
    assert main(["--observations", "full"]) == 2  # a v1 option without --suite v1
    assert "unrecognized arguments: --observations" in capsys.readouterr().err
    assert main(["--suite", "v1", "--test-seed", "5"]) == 2  # a v2 option on v1
    assert "unrecognized arguments: --test-seed" in capsys.readouterr().err


def test_suite_v0_gives_the_same_table(tmp_path):
    args = ["--tasks", "braking", "--policies", "constant-speed-8", "--episodes", "2"]
    assert main([*args, "--out", str(tmp_path / "a.csv")]) == 0
    assert main([*args, "--suite", "v0", "--out", str(tmp_path / "b.csv")]) == 0
    a, b = ((tmp_path / n).read_text() for n in ("a.csv", "b.csv"))
    assert a == b
    assert next(csv.DictReader((tmp_path / "a.csv").open()))["policy"] == "constant-speed-8"
