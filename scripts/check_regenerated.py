"""Regenerate the published files and compare them with the committed ones, as numbers.

    python scripts/check_regenerated.py                  # results, v1-quick, paper, validation
    python scripts/check_regenerated.py v1-full          # the v1 table with the learned models
    python scripts/check_regenerated.py --all --keep /tmp/regen

Each target runs the command its document names into a scratch folder and compares each file
with the committed one by ``vbi_env.core.reproducibility.compare_printed_text``: the same lines
and words, numbers within one unit of their last printed digit plus the target's tolerance
(``REPRODUCIBILITY_RTOL``; ``LEARNED_POLICY_RTOL`` on the rows of a learned policy; the
per-episode scores and the oracle's search at their own stated tolerance). Byte for byte holds
only on the machine that wrote a file; this is the check that holds on any. Timings and commit
hashes are left out. Prints one line per file and every differing line; exits 1 if any file
differs beyond its tolerance.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from vbi_env.core.reproducibility import (
    LEARNED_POLICY_RTOL,
    REPRODUCIBILITY_RTOL,
    compare_printed_text,
)

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable

#: A commit hash (provenance, not a result).
_COMMIT = re.compile(r"\b[0-9a-f]{40}\b")
#: A duration as the documents print one (a timing, not a result): masked in both texts.
_DURATION = re.compile(r"\b\d+(?:\.\d+)?\s?(?:s|ms|µs|min|h)\b(?!/)")
#: Lines that report the machine or its speed, not a result.
_MACHINE = re.compile(
    r"(^machine: |load average|per second|steps/s|\"seconds\"|\d+x\b)", re.IGNORECASE
)

#: A learned policy's row (the v0 table's and the v1 table's PPO and SAC rows).
_LEARNED = re.compile(r"\b(ppo|sac)\b", re.IGNORECASE)


def _learned_rows(line: str) -> float:
    return LEARNED_POLICY_RTOL if _LEARNED.search(line) else REPRODUCIBILITY_RTOL


@dataclass(frozen=True)
class Target:
    """A command that writes published files, and the committed copies to compare with."""

    name: str
    command: Callable[[Path], list[list[str]]]
    files: dict[str, str]  # regenerated name (in the scratch folder) -> committed path
    line_rtol: Callable[[str], float] = _learned_rows
    ignore: re.Pattern[str] = field(default=_MACHINE)
    timing_sections: tuple[str, ...] = ()  # headings of sections that report timings only


def _bench(out: Path) -> list[list[str]]:
    return [
        [
            PY,
            "-m",
            "agents.evaluate",
            "--out",
            str(out / "results.csv"),
            "--sweep-out",
            str(out / "constant_speed_sweep.csv"),
        ]
    ]


def _bench_v1(quick: bool) -> Callable[[Path], list[list[str]]]:
    def command(out: Path) -> list[list[str]]:
        args = [PY, "-m", "agents.evaluate", "--suite", "v1"]
        args += ["--quick"] if quick else ["--models", str(ROOT / "benchmarks/v1/models")]
        args += ["--out", str(out / "results.csv"), "--episodes-out", str(out / "episodes.csv")]
        args += ["--record", str(out / "record.json")]
        return [args]

    return command


def _paper(out: Path) -> list[list[str]]:
    doc = out / "paper_reproduction.md"
    return [
        [
            PY,
            str(ROOT / "scripts/make_paper_reproduction.py"),
            "--doc",
            str(doc),
            "--img",
            str(out / "img"),
            "--no-progress",
        ]
    ]


def _validation(out: Path) -> list[list[str]]:
    return [[PY, str(ROOT / "scripts/make_validation_docs.py"), "--out", str(out)]]


TARGETS: dict[str, Target] = {
    t.name: t
    for t in (
        Target(
            "results",
            _bench,
            {
                "results.csv": "benchmarks/results.csv",
                "constant_speed_sweep.csv": "benchmarks/constant_speed_sweep.csv",
            },
        ),
        Target(
            "v1-quick",
            _bench_v1(quick=True),
            {
                "results.csv": "benchmarks/v1/quick/results.csv",
                "episodes.csv": "benchmarks/v1/quick/episodes.csv",
                "record.json": "benchmarks/v1/quick/record.json",
            },
        ),
        Target(
            "v1-full",
            _bench_v1(quick=False),
            {
                "results.csv": "benchmarks/v1/full/results.csv",
                "episodes.csv": "benchmarks/v1/full/episodes.csv",
                "record.json": "benchmarks/v1/full/record.json",
                "table.md": "benchmarks/v1/full/table.md",
            },
        ),
        Target(
            "paper",
            _paper,
            {"paper_reproduction.md": "docs/paper_reproduction.md"},
            timing_sections=("## 6. Cost",),
        ),
        Target(
            "validation",
            _validation,
            {"validation.md": "docs/validation.md"},
            timing_sections=("## 9. Speed",),
        ),
    )
}
DEFAULT = ("results", "v1-quick", "paper", "validation")


def comparable(text: str, target: Target) -> str:
    """``text`` without what is not a result: commit hashes, durations, timing sections."""
    kept: list[str] = []
    skipping = False
    for line in text.splitlines():
        if line.startswith("## "):
            skipping = line.startswith(target.timing_sections) if target.timing_sections else False
            if skipping:
                kept.append(line)
        if not skipping:
            kept.append(line)
    return _DURATION.sub("<time>", _COMMIT.sub("<commit>", "\n".join(kept) + "\n"))


def check(target: Target, scratch: Path) -> bool:
    """Run one target into ``scratch`` and compare its files; True when all agree."""
    scratch.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    for command in target.command(scratch):
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
        if done.returncode != 0:
            print(f"{target.name}: {' '.join(command)} failed ({done.returncode})")
            print(done.stdout[-2000:] + done.stderr[-4000:])
            return False
        if target.name == "v1-full":  # vbi-bench prints the table on stdout
            (scratch / "table.md").write_text(done.stdout, encoding="utf-8")
    elapsed = time.perf_counter() - start
    ok = True
    for produced, committed in target.files.items():
        raw_new = (scratch / produced).read_text(encoding="utf-8")
        raw_old = (ROOT / committed).read_text(encoding="utf-8")
        new, old = comparable(raw_new, target), comparable(raw_old, target)
        found = compare_printed_text(
            new, old, ignore_lines=target.ignore, line_rtol=target.line_rtol
        )
        same = "byte for byte" if raw_new == raw_old else "within tolerance"
        print(f"{target.name}: {committed}: {'differs' if found else same} ({elapsed:.0f} s)")
        for mismatch in found:
            print(f"    {mismatch}")
        ok &= not found
    return ok


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="*", metavar="TARGET", help=", ".join(TARGETS))
    parser.add_argument("--all", action="store_true", help="every target, v1-full included")
    parser.add_argument("--keep", type=Path, default=None, help="keep the regenerated files here")
    args = parser.parse_args(argv)
    names = list(TARGETS) if args.all else (args.targets or list(DEFAULT))
    unknown = sorted(set(names) - set(TARGETS))
    if unknown:
        parser.error(f"unknown target(s) {', '.join(unknown)}: choose from {', '.join(TARGETS)}")
    scratch = args.keep or Path(tempfile.mkdtemp(prefix="vbi-regen-"))
    try:
        results = [check(TARGETS[name], scratch / name) for name in names]
    finally:
        if args.keep is None:
            shutil.rmtree(scratch, ignore_errors=True)
    return 0 if all(results) else 1


if __name__ == "__main__":
    sys.exit(main())
