"""Multi-objective tuning of a runner's parameters (the penalty functions' shape and
weights), resumable, on local processes or dask.

A TOML config (:func:`load_tune_config`) names a runner, the searched space, road sets,
objectives and constraints over the runner's declared metrics, and reference designs.
:func:`tune` runs the Optuna study (NSGA-II or constrained TPE; RDB storage, SQLite by
default), re-runs the chosen designs and the references on held-out road seeds, and
writes the figures, the chosen designs as sweep/paper configs and ``report.md``.
``docs/tuning.md`` documents the file format and the outputs.
"""

from ._config import (
    AGGREGATES,
    Constraint,
    Goal,
    ReportSettings,
    TuneConfig,
    TuneExecution,
    TuneStudy,
    load_tune_config,
    parse_tune_config,
)
from ._evaluate import Run, Score, aggregate, design_runs, dominates, front_mask, score
from ._report import export_designs, write_tune_report
from ._result import Design, TuneResult, evaluate_result
from ._store import read_trials
from ._study import TuneSummary, distributions, finished_trials, open_study, run_tuning
from ._tune import TuneOutputs, tune

__all__ = [
    "AGGREGATES",
    "Constraint",
    "Design",
    "Goal",
    "ReportSettings",
    "Run",
    "Score",
    "TuneConfig",
    "TuneExecution",
    "TuneOutputs",
    "TuneResult",
    "TuneStudy",
    "TuneSummary",
    "aggregate",
    "design_runs",
    "distributions",
    "dominates",
    "evaluate_result",
    "export_designs",
    "finished_trials",
    "front_mask",
    "load_tune_config",
    "open_study",
    "parse_tune_config",
    "read_trials",
    "run_tuning",
    "score",
    "tune",
    "write_tune_report",
]
