"""The realistic suspension (issue 13): actuator limit and lag, unilateral tyre, road holding.

:data:`SUSPENSION` is its :class:`~nlqr.experiments.Runner` (one run, declared
parameters and metrics); :func:`run_suspension_study` runs the study of
``nlqr suspension`` and :func:`write_report` writes its report.md.
"""

from ._report import write_report
from ._runner import (
    CONTROLLERS,
    SUSPENSION,
    build_case,
    case_metrics,
    run_case,
    simulate_case,
    wheel_hop,
)
from ._study import SuspensionConfig, SuspensionStudy, run_suspension_study, study_cases

__all__ = [
    "CONTROLLERS",
    "SUSPENSION",
    "SuspensionConfig",
    "SuspensionStudy",
    "build_case",
    "case_metrics",
    "run_case",
    "run_suspension_study",
    "simulate_case",
    "study_cases",
    "wheel_hop",
    "write_report",
]
