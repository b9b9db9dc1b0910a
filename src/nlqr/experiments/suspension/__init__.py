"""The realistic suspension (issue 13): actuator limit and lag, unilateral tyre, road
holding, and output feedback through the SDRE observer.

:data:`SUSPENSION` is its :class:`~nlqr.experiments.Runner` (one run, declared
parameters and metrics); :func:`run_suspension_study` runs the study of
``nlqr suspension`` and :func:`write_report` writes its report.md.
"""

from ._report import observer_rows, write_report
from ._runner import (
    CONTROLLERS,
    FEEDBACKS,
    SUSPENSION,
    OutputFeedbackDesign,
    build_case,
    case_defaults,
    case_metrics,
    case_observer,
    output_feedback_design,
    run_case,
    simulate_case,
    wheel_hop,
)
from ._sensors import relative_coordinates, road_intensity, sensor_rows, suspension_observer
from ._study import SuspensionConfig, SuspensionStudy, run_suspension_study, study_cases

__all__ = [
    "CONTROLLERS",
    "FEEDBACKS",
    "SUSPENSION",
    "OutputFeedbackDesign",
    "SuspensionConfig",
    "SuspensionStudy",
    "build_case",
    "case_defaults",
    "case_metrics",
    "case_observer",
    "observer_rows",
    "output_feedback_design",
    "relative_coordinates",
    "road_intensity",
    "run_case",
    "run_suspension_study",
    "sensor_rows",
    "simulate_case",
    "study_cases",
    "suspension_observer",
    "wheel_hop",
    "write_report",
]
