"""The realistic-suspension study: controllers x actuators x roads, one row per run."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import pandas as pd

from ...exceptions import InputError, NLQRError
from ...simulation import SimulationResult
from ._runner import CONTROLLERS, FEEDBACKS, SUSPENSION, case_defaults, case_metrics, simulate_case

__all__ = ["SuspensionConfig", "SuspensionStudy", "run_suspension_study", "study_cases"]

Actuator = Literal["ideal", "limited"]
Feedback = Literal["state", "observer", "observer-fixed"]


@dataclass(frozen=True, slots=True, kw_only=True)
class SuspensionConfig:
    """Settings of ``nlqr suspension``; the defaults are the issue-13 study.

    The car, actuator and weight defaults are those the runner :data:`SUSPENSION`
    declares (each written once, in its ``Parameter``); change any of them with
    ``overrides``.

    Parameters
    ----------
    controllers : tuple of {"passive", "cw", "sdw", "sdw_rh", "sdw_limit"}
    actuators : tuple of {"ideal", "limited"}
        The ideal force source, and the 3.5 kN limit with the 1/30 s lag. Both cars
        have the unilateral tyre.
    feedbacks : tuple of {"state", "observer", "observer-fixed"}
        Full-state feedback, the SDRE Kalman-Bucy filter and the fixed-gain one (the
        sensors and the filter's design: :mod:`nlqr.experiments.suspension._sensors`).
        The filters run for the SDRE controllers (not the passive car) with the
        actuators of ``observer_actuators``.
    observer_actuators : tuple of {"ideal", "limited"}
        The actuators whose SDRE controllers also run with the filters (default the
        limited one, the realistic car).
    bump_a : tuple of float
        Half-heights of the seed's bumps, m (default its 2 cm and 11 cm bumps).
    road_classes : tuple of str
        ISO 8608 classes (default A, B, C, D).
    speeds : tuple of float
        Forward speeds on the ISO roads, m/s (default 10, 20, 30).
    bump_duration, iso_duration : float
        Simulated time of a bump run and of an ISO run, s.
    seed : int
        ISO road seed (the same profile for every controller).
    figure_class, figure_speed
        The ISO road whose time histories are kept for the figures.
    overrides : mapping of str to float or str
        Values for any parameter of :data:`SUSPENSION` (e.g. ``{"f_max": 2500.0}``).
    control_rate : float
        SDRE sample rate, Hz.
    substeps : int
        RK4 steps per sample.
    """

    controllers: tuple[str, ...] = CONTROLLERS
    actuators: tuple[Actuator, ...] = ("ideal", "limited")
    feedbacks: tuple[Feedback, ...] = ("state", "observer", "observer-fixed")
    observer_actuators: tuple[Actuator, ...] = ("limited",)
    bump_a: tuple[float, ...] = (0.01, 0.055)
    road_classes: tuple[str, ...] = ("A", "B", "C", "D")
    speeds: tuple[float, ...] = (10.0, 20.0, 30.0)
    bump_duration: float = 2.0
    iso_duration: float = 10.0
    seed: int = 0
    figure_class: str = "D"
    figure_speed: float = 20.0
    overrides: Mapping[str, Any] = field(default_factory=dict)
    control_rate: float = 1000.0
    substeps: int = 10

    def __post_init__(self) -> None:
        for name, allowed in (
            ("controllers", CONTROLLERS), ("actuators", ("ideal", "limited")),
            ("feedbacks", FEEDBACKS), ("road_classes", tuple("ABCDEFGH")),
            ("observer_actuators", ("ideal", "limited")),
        ):  # fmt: skip
            values = tuple(getattr(self, name))
            object.__setattr__(self, name, values)
            bad = [v for v in values if v not in allowed]
            if bad or not values and name not in ("road_classes", "observer_actuators"):
                raise InputError(
                    f"{name}: expected values among {', '.join(allowed)}, found {list(values)}"
                )
        for name in ("bump_a", "speeds"):
            values = tuple(float(v) for v in getattr(self, name))
            object.__setattr__(self, name, values)
            if any(not (math.isfinite(v) and v > 0) for v in values):
                raise InputError(f"{name}: expected values > 0, found {list(values)}")
        if not self.bump_a and not (self.road_classes and self.speeds):
            raise InputError("bump_a, road_classes, speeds: expected at least one road")
        for name in ("bump_duration", "iso_duration", "control_rate"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise InputError(f"{name}: expected a finite number > 0, found {v!r}")
        known = {p.name: p for p in SUSPENSION.parameters}
        for key, value in self.overrides.items():
            if key not in known or key in ("controller", "actuator", "road"):
                raise InputError(
                    f"overrides: unknown parameter {key!r}; known: "
                    + ", ".join(k for k in known if k not in ("controller", "actuator", "road"))
                )
            problem = known[key].check(value)
            if problem:
                raise InputError(f"overrides[{key!r}]: {problem}")
        object.__setattr__(self, "overrides", dict(self.overrides))

    def base_case(self) -> dict[str, Any]:
        """Every runner parameter: its declared default, or this config's override."""
        case = case_defaults()
        case.update(self.overrides)
        case.update(seed=self.seed, control_rate=self.control_rate, substeps=self.substeps)
        return case


def study_cases(config: SuspensionConfig) -> list[dict[str, Any]]:
    """The runs of the study, in order: actuator, controller, then the roads."""
    roads: list[dict[str, Any]] = [
        {"road": "bump", "a": a, "road_class": "", "speed": float("nan"),
         "duration": config.bump_duration}
        for a in config.bump_a
    ]  # fmt: skip
    roads += [
        {"road": "iso", "road_class": c, "speed": v, "duration": config.iso_duration}
        for c in config.road_classes
        for v in config.speeds
    ]
    cases = []
    for actuator in config.actuators:
        for feedback in config.feedbacks:
            observed = feedback != "state"
            if observed and actuator not in config.observer_actuators:
                continue
            for controller in config.controllers:
                if observed and controller == "passive":
                    continue
                for road in roads:
                    case = config.base_case()
                    case.update(road, actuator=actuator, controller=controller, feedback=feedback)
                    cases.append(case)
    return cases


def road_label(case: Mapping[str, Any]) -> str:
    """``bump_a0.055`` or ``iso_D``."""
    return f"bump_a{case['a']:g}" if case["road"] == "bump" else f"iso_{case['road_class']}"


@dataclass(frozen=True, slots=True, kw_only=True)
class SuspensionStudy:
    """Results of :func:`run_suspension_study`.

    Attributes
    ----------
    config : SuspensionConfig
    metrics : pandas.DataFrame
        One row per run: ``controller``, ``road``, ``speed``, ``actuator``, ``feedback``,
        ``error`` (empty when the run completed) and every metric of :data:`SUSPENSION`.
    results : dict of (road label, speed, actuator, controller) to SimulationResult
        (speed 0.0 for a bump)
        The time histories kept for the figures: every full-state bump run, and the
        full-state ISO runs on ``figure_class`` at ``figure_speed``.
    """

    config: SuspensionConfig
    metrics: pd.DataFrame
    results: dict[tuple[str, float, str, str], SimulationResult]

    @property
    def full_state(self) -> pd.DataFrame:
        """The rows of the full-state-feedback runs (``feedback = state``)."""
        return self.metrics[self.metrics["feedback"] == "state"]


def run_suspension_study(
    config: SuspensionConfig | None = None,
    *,
    on_run: Callable[[Mapping[str, Any]], None] | None = None,
) -> SuspensionStudy:
    """Run every case of :func:`study_cases`; a run that fails is a row with its error.

    Parameters
    ----------
    config : SuspensionConfig, optional
    on_run : callable ``(case) -> None``, optional
        Called after each run (progress display).
    """
    config = SuspensionConfig() if config is None else config
    rows: list[dict[str, Any]] = []
    kept: dict[tuple[str, float, str, str], SimulationResult] = {}
    metric_names = [m.name for m in SUSPENSION.metrics]
    for case in study_cases(config):
        label = road_label(case)
        row: dict[str, Any] = {
            "controller": case["controller"], "road": label, "speed": case["speed"],
            "actuator": case["actuator"], "feedback": case["feedback"], "error": "",
        }  # fmt: skip
        try:
            car, cost, res = simulate_case(case)
            row.update(case_metrics(car, cost, res, active=case["controller"] != "passive"))
            keep = case["feedback"] == "state" and (
                case["road"] == "bump"
                or (case["road_class"] == config.figure_class
                    and case["speed"] == config.figure_speed)
            )  # fmt: skip
            if keep:
                speed = 0.0 if case["road"] == "bump" else float(case["speed"])
                kept[(label, speed, case["actuator"], case["controller"])] = res
        except NLQRError as exc:  # a failed run is data, not a crash
            row.update(dict.fromkeys(metric_names, float("nan")), error=str(exc))
        rows.append(row)
        if on_run is not None:
            on_run(case)
    return SuspensionStudy(config=config, metrics=pd.DataFrame(rows), results=kept)
