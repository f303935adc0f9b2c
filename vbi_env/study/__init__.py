"""The Monte Carlo impact-factor study (the paper's Table 3) through ``vbi/Crossing-v0``.

    from vbi_env.study import run_study, preset
    result = run_study("paper-table3", out="results/table3")   # or preset("paper-table3")
    result.summary                                             # pandas, ours beside the paper
    result.runs                                                # one row per crossing, seeds

The command line ``vbi-study`` (:mod:`vbi_env.study.cli`) is a thin layer over
:func:`run_study`. The modules, each with one job: ``config`` (the study's declaration),
``sections`` (the responses and the deck sections reported), ``codes`` (design-code impact
allowances), ``confidence`` (bootstrap and Wilson intervals, convergence),
``chunks`` (the unit of work: plan and compute a chunk of crossings, replay one),
``store`` (the output folder: journal, lock, atomic writes, resume checks), ``summary``
(statistics beside the paper and the codes), ``result`` (:class:`StudyResult`),
``report``, ``figures`` and ``figures_extra`` (rendering), ``distributed`` (Dask),
``runner`` (:func:`run_study`). The drive-by data set (:func:`run_driveby`, docs/study.md):
``driveby_config`` (:class:`DrivebyConfig`, its scenarios and cells), ``driveby_chunks``
(plan and compute a chunk of labelled crossings; the file schema), ``driveby_store`` (one NPZ
file per chunk, resume, :func:`load_driveby`), ``driveby_analysis`` (the baseline
first-frequency estimator, :func:`estimate_frequency`), ``driveby_figure``, ``driveby_runner``.
Needs ``vbi-env[study]`` (pandas, matplotlib, tqdm); ``workers``/``scheduler`` need
``vbi-env[dist]`` (dask is imported only then).
"""

from vbi_env.study.chunks import plan_chunks, replay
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
from vbi_env.study.driveby_analysis import estimate_frequency
from vbi_env.study.driveby_chunks import SCHEMA as DRIVEBY_SCHEMA
from vbi_env.study.driveby_config import DRIVEBY_PRESETS, DrivebyConfig, driveby_preset
from vbi_env.study.driveby_runner import DrivebyResult, run_driveby
from vbi_env.study.driveby_store import DrivebyData, load_chunk, load_driveby
from vbi_env.study.result import StudyResult
from vbi_env.study.runner import load_study, run_study
from vbi_env.study.sections import RESPONSES
from vbi_env.study.store import RUN_COLUMNS, StudyError
from vbi_env.study.summary import CODE_COLUMNS, SUMMARY_COLUMNS

__all__ = [
    "CODE_COLUMNS",
    "CONVENTIONS",
    "DRIVEBY_PRESETS",
    "DRIVEBY_SCHEMA",
    "FIELD_SPEEDS",
    "PAPER_LEVELS",
    "PRESETS",
    "RESPONSES",
    "RUN_COLUMNS",
    "SUMMARY_COLUMNS",
    "DrivebyConfig",
    "DrivebyData",
    "DrivebyResult",
    "StudyConfig",
    "StudyError",
    "StudyResult",
    "driveby_preset",
    "estimate_frequency",
    "load_chunk",
    "load_config",
    "load_driveby",
    "load_study",
    "parse_speed",
    "plan_chunks",
    "preset",
    "replay",
    "run_driveby",
    "run_study",
]
