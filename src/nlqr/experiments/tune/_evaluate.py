"""One design over the road sets: its runs, and the objectives and constraints they give.

A design (the fixed and searched parameters of a trial, or a reference) is run on every
road of every set (:func:`design_runs`); the runs' metrics are reduced per objective and
constraint (:func:`score`). Nothing here touches the study or the executor.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

from ..runner import ParamValue
from ._config import Goal, TuneConfig

__all__ = ["Run", "Score", "aggregate", "design_runs", "dominates", "front_mask", "score"]


@dataclass(frozen=True, slots=True, kw_only=True)
class Run:
    """One run of a design: which road set, and the full case the runner gets.

    Parameters
    ----------
    roads
        The road set's name.
    index
        Position in the set (0-based).
    case
        Every parameter (declared defaults, then the design, then the road) and setting.
    """

    roads: str
    index: int
    case: dict[str, ParamValue]


def design_runs(
    config: TuneConfig, design: Mapping[str, ParamValue], *, held_out: bool = False
) -> list[Run]:
    """Every run of ``design`` over the road sets (held-out seeds with ``held_out``).

    Examples
    --------
    >>> from nlqr.experiments.tune import parse_tune_config
    >>> config = parse_tune_config('''
    ... [study]
    ... name = "demo"
    ... n_trials = 4
    ... [run]
    ... duration = 1.0
    ... [space]
    ... theta = { low = 0.005, high = 0.05 }
    ... [roads.random]
    ... speed = [10.0, 20.0]
    ... seeds = [0]
    ... held_out_seeds = [7]
    ... [[objectives]]
    ... metric = "wk_rms_accel"
    ... roads = "random"
    ... ''')
    >>> [(r.case["speed"], r.case["seed"], r.case["theta"]) for r in
    ...  design_runs(config, {"theta": 0.01}, held_out=True)]
    [(10.0, 7, 0.01), (20.0, 7, 0.01)]
    """
    runner = config.declaration
    base = {p.name: cast(ParamValue, p.default) for p in runner.parameters}  # never REQUIRED
    full = {**base, **config.design(design)}
    out = []
    for name in config.roads:
        for i, road in enumerate(config.road_cases(name, held_out=held_out)):
            out.append(Run(roads=name, index=i, case={**full, **road, **config.run}))
    return out


def aggregate(values: Sequence[float], how: str) -> float:
    """Reduce a road set's values of one metric: ``mean``, ``max``, ``min`` or ``rms``.

    Examples
    --------
    >>> aggregate([3.0, 4.0], "rms"), aggregate([3.0, 4.0], "max")
    (3.5355339059327378, 4.0)
    """
    x = np.asarray(values, dtype=float)
    if how == "rms":
        return float(np.sqrt(np.mean(x * x)))
    if how == "max":
        return float(np.max(x))
    return float(np.min(x)) if how == "min" else float(np.mean(x))


@dataclass(frozen=True, slots=True, kw_only=True)
class Score:
    """What a design's runs give: objective values, constraint values, feasibility.

    Parameters
    ----------
    objectives
        One aggregate per ``[[objectives]]`` entry, in order (minimized).
    constraints
        One aggregate per ``[[constraints]]`` entry, in order.
    violations
        ``aggregate / max - 1`` per constraint (Optuna's convention: <= 0 is feasible);
        ``aggregate - max`` where ``max`` is 0.
    """

    objectives: tuple[float, ...]
    constraints: tuple[float, ...]
    violations: tuple[float, ...]

    @property
    def feasible(self) -> bool:
        """Whether every constraint holds."""
        return all(v <= 0.0 for v in self.violations)


def _reduce(goal: Goal, metrics: Mapping[str, Sequence[Mapping[str, float]]]) -> float:
    return aggregate([row[goal.metric] for row in metrics[goal.roads]], goal.aggregate)


def score(config: TuneConfig, metrics: Mapping[str, Sequence[Mapping[str, float]]]) -> Score:
    """The objectives and constraints of one design from its runs' metrics.

    Parameters
    ----------
    config
        The tuning config.
    metrics
        Road set name to the metric dicts of its runs, in the set's order.
    """
    objectives = tuple(_reduce(g, metrics) for g in config.objectives)
    constraints = tuple(_reduce(c, metrics) for c in config.constraints)
    violations = tuple(
        (value / c.max - 1.0) if c.max != 0 else value - c.max
        for value, c in zip(constraints, config.constraints, strict=True)
    )
    if not all(math.isfinite(v) for v in (*objectives, *violations)):
        violations = tuple(math.inf if not math.isfinite(v) else v for v in violations)
    return Score(objectives=objectives, constraints=constraints, violations=violations)


def dominates(a: Sequence[float], b: Sequence[float], *, strict_first: bool = True) -> bool:
    """Whether ``a`` is at least as good as ``b`` on every objective (all minimized) and
    better on the first (``strict_first``) or on some objective.

    Examples
    --------
    >>> dominates([1.0, 2.0], [1.5, 2.0]), dominates([1.0, 2.0], [1.0, 1.0])
    (True, False)
    """
    if any(x > y for x, y in zip(a, b, strict=True)):
        return False
    return a[0] < b[0] if strict_first else any(x < y for x, y in zip(a, b, strict=True))


def front_mask(values: np.ndarray) -> np.ndarray:
    """Rows of ``values`` (n, k) not dominated by any other row (all minimized).

    Examples
    --------
    >>> front_mask(np.array([[1.0, 3.0], [2.0, 2.0], [2.0, 4.0]])).tolist()
    [True, True, False]
    """
    n = values.shape[0]
    mask = np.ones(n, dtype=bool)
    for i in range(n):
        worse_or_equal = np.all(values <= values[i], axis=1)
        better = np.any(values < values[i], axis=1)
        if np.any(worse_or_equal & better):
            mask[i] = False
    return mask
