"""The Monte Carlo impact-factor study (the paper's Table 3) through ``vbi/Crossing-v0``.

    from vbi_env.study import run_study, preset
    result = run_study("paper-table3", out="results/table3")   # or preset("paper-table3")
    result.summary                                             # pandas, ours beside the paper
    result.runs                                                # one row per crossing, seeds

The command line ``vbi-study`` (:mod:`vbi_env.study.cli`) is a thin layer over
:func:`run_study`. Needs ``vbi-env[study]`` (pandas, matplotlib, tqdm); ``workers``/
``scheduler`` need ``vbi-env[dist]`` (dask is imported only then).
"""

from vbi_env.study.config import (
    CONVENTIONS,
    FIELD_SPEEDS,
    PAPER_LEVELS,
    PRESETS,
    StudyConfig,
    load_config,
    parse_speed,
    preset,
)
from vbi_env.study.runner import (
    RUN_COLUMNS,
    SUMMARY_COLUMNS,
    StudyError,
    StudyResult,
    load_study,
    plan_chunks,
    replay,
    run_study,
)

__all__ = [
    "CONVENTIONS",
    "FIELD_SPEEDS",
    "PAPER_LEVELS",
    "PRESETS",
    "RUN_COLUMNS",
    "SUMMARY_COLUMNS",
    "StudyConfig",
    "StudyError",
    "StudyResult",
    "load_config",
    "load_study",
    "parse_speed",
    "plan_chunks",
    "preset",
    "replay",
    "run_study",
]
