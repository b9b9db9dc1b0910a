"""Runners for the tuning tests: the sweep tests' damped oscillator, importable by workers
(through ``sys.path``, where pytest puts this directory, or ``PYTHONPATH``)."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from sweep_runners import OSCILLATOR, oscillator_rms

__all__ = ["SLOW_OSCILLATOR", "slow_rms"]


def slow_rms(case: dict[str, Any]) -> dict[str, float]:
    """:func:`oscillator_rms` after 0.1 s, so a study lasts long enough to kill."""
    time.sleep(0.1)
    return oscillator_rms(case)


SLOW_OSCILLATOR = dataclasses.replace(OSCILLATOR, name="slow_oscillator", function=slow_rms)
