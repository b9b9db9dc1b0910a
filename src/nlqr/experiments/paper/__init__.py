"""The seed's section 4 study: run, score and report."""

from ._report import claim_checks, write_report
from ._study import CONTROLLERS, PaperConfig, PaperStudy, metrics_row, read_weights, run_paper_study

__all__ = [
    "CONTROLLERS",
    "PaperConfig",
    "PaperStudy",
    "claim_checks",
    "metrics_row",
    "read_weights",
    "run_paper_study",
    "write_report",
]
