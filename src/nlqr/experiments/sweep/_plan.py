"""From a config to the cases it plans, streamed: a plan of 10^7 runs is never held in memory."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from nlqr.exceptions import ConfigError

from ..runner import ParamValue
from ._config import MAX_RUNS, Range, SweepConfig, Values

__all__ = ["SAMPLE_COLUMN", "Case", "Plan", "format_plan", "make_run_id", "plan"]

#: Column of the random design holding the draw number (0, 1, ...); part of the run_id.
SAMPLE_COLUMN = "sample"
_RUN_ID_SALT = "nlqr-sweep/1"
_BLOCK = 1 << 16  # random draws are made in blocks of this many cases


@dataclass(frozen=True, slots=True)
class Case:
    """One planned run: its run_id, position in the plan, and parameter and setting values."""

    run_id: str
    index: int
    params: dict[str, ParamValue]

    def as_dict(self) -> dict[str, ParamValue]:
        """A fresh copy of :attr:`params`: what the runner is called with."""
        return dict(self.params)


def make_run_id(study: str, params: Mapping[str, ParamValue]) -> str:
    """The first 16 hex digits of the SHA-256 of the canonical JSON ``[salt, study, params]``.

    Examples
    --------
    >>> make_run_id("demo", {"q_a": 1e4, "seed": 0})
    '2a09f21d507a8d45'
    >>> make_run_id("demo", {"seed": 0, "q_a": 1e4}) == make_run_id("demo", {"q_a": 1e4, "seed": 0})
    True
    """
    payload = json.dumps(
        [_RUN_ID_SALT, study, dict(params)], sort_keys=True, separators=(",", ":"), allow_nan=False
    )
    return hashlib.sha256(payload.encode("ascii")).hexdigest()[:16]


class Plan:
    """The cases of a config, in a deterministic order, generated on demand.

    Grid design: the cartesian product of the ``[grid]`` values in declaration order (the
    first parameter varies slowest). Random design: ``n_samples`` draws; each parameter has
    its own generator, spawned from ``SeedSequence(study.seed)``, and is drawn in blocks of
    65,536 cases. A list is sampled uniformly, a range uniformly or log-uniformly, an
    integer range with both ends included. Parameters not given take their defaults.

    Examples
    --------
    >>> from nlqr.experiments.sweep import parse_config
    >>> p = plan(parse_config('[study]\\nname = "d"\\ndesign = "grid"\\n[run]\\nduration = 2.0\\n'
    ...                       '[grid]\\ncontroller = ["cw", "sdw"]\\nq_a = [1e3, 1e4, 1e5]\\n'))
    >>> len(p), [(c.params["controller"], c.params["q_a"]) for c in p][:2]
    (6, [('cw', 1000.0), ('cw', 10000.0)])
    """

    def __init__(self, config: SweepConfig) -> None:
        self.config = config
        runner = config.declaration
        self.parameters = runner.parameters
        self.settings = dict(config.run)
        self.axes = config.axes
        self.random = config.study.design == "random"
        if self.random:
            self.size = int(config.study.n_samples or 0)
        else:
            self.size = math.prod(len(self._levels(p.name, p.default)) for p in self.parameters)
            if self.size > MAX_RUNS:
                raise ConfigError(f"grid: expected at most {MAX_RUNS} runs, found {self.size}")
        prefix = [SAMPLE_COLUMN] if self.random else []
        self.columns = [*prefix, *(p.name for p in self.parameters), *self.settings]

    def _levels(self, name: str, default: Any) -> tuple[ParamValue, ...]:
        axis = self.axes.get(name)
        return axis.values if isinstance(axis, Values) else (cast(ParamValue, default),)

    def __len__(self) -> int:
        return self.size

    @property
    def digest(self) -> str:
        """SHA-256 of everything that decides the plan: equal exactly when the runs are."""
        spec = {
            "runner": self.config.declaration.name,
            "study": self.config.study.model_dump(),
            "settings": self.settings,
            "axes": {
                p.name: self.axes[p.name]._asdict()
                if isinstance(self.axes.get(p.name), Range)
                else list(self._levels(p.name, p.default))
                for p in self.parameters
            },
        }
        text = json.dumps([_RUN_ID_SALT, spec], sort_keys=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def fixed(self) -> dict[str, ParamValue]:
        """The parameters and settings that are the same in every case."""
        out = {}
        for p in self.parameters:
            axis = self.axes.get(p.name)
            if axis is None or (isinstance(axis, Values) and len(axis.values) == 1):
                out[p.name] = self._levels(p.name, p.default)[0]
        return {**out, **self.settings}

    def _rows(self) -> Iterator[dict[str, ParamValue]]:
        if not self.random:
            names = [p.name for p in self.parameters]
            levels = [self._levels(p.name, p.default) for p in self.parameters]
            for combo in itertools.product(*levels):
                yield {**dict(zip(names, combo, strict=True)), **self.settings}
            return
        seeds = np.random.SeedSequence(self.config.study.seed).spawn(len(self.parameters))
        rngs = [np.random.default_rng(s) for s in seeds]
        for start in range(0, self.size, _BLOCK):
            n = min(_BLOCK, self.size - start)
            columns = [
                self._draw(p, self.axes.get(p.name), n, rng) if p.name in self.axes else None
                for p, rng in zip(self.parameters, rngs, strict=True)
            ]
            for i in range(n):
                row: dict[str, ParamValue] = {SAMPLE_COLUMN: start + i}
                for p, column in zip(self.parameters, columns, strict=True):
                    row[p.name] = p.default if column is None else p.canonical(column[i])  # type: ignore[assignment]
                yield {**row, **self.settings}

    @staticmethod
    def _draw(p: Any, axis: Values | Range | None, n: int, rng: np.random.Generator) -> list:
        if isinstance(axis, Values):
            return [axis.values[i] for i in rng.integers(len(axis.values), size=n)]
        assert axis is not None
        if p.kind == "int":
            return rng.integers(int(axis.low), int(axis.high), size=n, endpoint=True).tolist()
        if axis.log:
            return np.exp(rng.uniform(math.log(axis.low), math.log(axis.high), size=n)).tolist()
        return rng.uniform(axis.low, axis.high, size=n).tolist()

    def __iter__(self) -> Iterator[Case]:
        study = self.config.study.name
        for i, row in enumerate(self._rows()):
            yield Case(make_run_id(study, row), i, row)

    def chunks(
        self, size: int, *, skip: frozenset[str] | set[str] = frozenset()
    ) -> Iterator[list[Case]]:
        """The cases not in ``skip`` (run_ids), in lists of at most ``size``."""
        todo = (case for case in self if case.run_id not in skip)
        while chunk := list(itertools.islice(todo, size)):
            yield chunk


def plan(config: SweepConfig) -> Plan:
    """The :class:`Plan` of a validated config.

    Raises
    ------
    ConfigError
        If a grid has more than ``MAX_RUNS`` cases.
    """
    return Plan(config)


def _short(value: ParamValue) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def format_plan(cases: Plan, *, max_rows: int = 10) -> str:
    """A compact table of a plan; reads only its first ``max_rows`` cases.

    Returns
    -------
    str
        The values shared by every case, a table of the first ``max_rows`` cases with the
        columns that vary, and, as the last line, exactly ``"<N> runs"``.

    Examples
    --------
    >>> from nlqr.experiments.sweep import SweepConfig
    >>> config = SweepConfig(study={"name": "demo", "design": "grid"}, run={"duration": 2.0},
    ...                      grid={"controller": ["cw", "sdw"], "seed": [0, 1]})
    >>> print(format_plan(plan(config), max_rows=3))  # doctest: +NORMALIZE_WHITESPACE
    fixed: q_a=10000, q_r=1000, q_r_peak=500, theta=0.02, delta=0.001, r=0.0001,
      c2=1000, road=iso8608, bump_a=0.055, road_class=C, speed=20, duration=2,
      control_rate=1000, dt=0.0001
    index  run_id            controller  seed
    0      2de9088350dbd135  cw          0
    1      b7e832af3c06d8d6  cw          1
    2      ab88f4c9209f3ef7  sdw         0
    ... 1 more
    4 runs
    """
    if max_rows < 0:
        raise ConfigError(f"max_rows: expected an integer >= 0, found {max_rows!r}")
    lines: list[str] = []
    fixed = cases.fixed()
    if fixed and len(cases):
        items = [f"{k}={_short(v)}" for k, v in fixed.items()]
        lines.append("fixed: " + ", ".join(items[:6]) + ("," if items[6:] else ""))
        if items[6:]:
            lines.append("  " + ", ".join(items[6:]))
    if len(cases):
        varying = [c for c in cases.columns if c not in fixed]
        header = ["index", "run_id", *varying]
        table = [
            [str(c.index), c.run_id, *(_short(c.params[n]) for n in varying)]
            for c in itertools.islice(cases, max_rows)
        ]
        widths = [max(len(row[j]) for row in [header, *table]) for j in range(len(header))]
        for row in [header, *table]:
            lines.append("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)))
        if len(cases) > max_rows:
            lines.append(f"... {len(cases) - max_rows} more")
    lines.append(f"{len(cases)} runs")
    return "\n".join(line.rstrip() for line in lines)
