"""Config validation: every fault is a ConfigError naming the dotted key."""

from __future__ import annotations

import re
import tomllib

import numpy as np
import pydantic
import pytest
from sweep_helpers import GRID_TOML, RANDOM_TOML, write_config

from nlqr.exceptions import ConfigError
from nlqr.experiments import resolve_runner
from nlqr.experiments.sweep import (
    ExecutionSettings,
    Range,
    StudySettings,
    SweepConfig,
    Values,
    load_config,
    parse_config,
)

_BASE = """\
[study]
name = "t"
design = "grid"

[run]
duration = 1.0
"""


def test_grid_example_loads(tmp_path):
    config = load_config(write_config(tmp_path, GRID_TOML))
    assert config.study == StudySettings(name="test-grid", design="grid")
    assert dict(config.run) == {"duration": 1.0, "control_rate": 1000.0, "dt": 1e-4}
    assert config.axes["controller"] == Values(values=("cw", "sdw"))
    assert config.axes["speed"].values == (10.0, 20.0, 30.0)
    assert list(config.axes) == ["controller", "q_a", "speed"]  # declaration order


def test_random_example_loads():
    config = parse_config(RANDOM_TOML)
    assert config.axes["q_a"] == Range(low=100.0, high=1e6, log=True)
    assert config.axes["seed"] == Range(low=0, high=9)
    assert config.study.n_samples == 50 and config.study.seed == 12345


def test_integers_are_accepted_for_floats_and_normalised():
    config = parse_config(_BASE + "[grid]\nq_a = [10000, 20000]\n")
    assert config.axes["q_a"].values == (1e4, 2e4)
    assert all(type(v) is float for v in config.axes["q_a"].values)


def test_seeds_count_means_range():
    config = parse_config(_BASE + "[grid]\nseeds = 4\n")
    assert config.axes["seed"] == Values(values=(0, 1, 2, 3))


def test_defaults_come_from_the_declaration():
    from nlqr.plants import QuarterCar

    runner = resolve_runner("quarter_car")
    defaults = {p.name: p.default for p in runner.parameters}
    assert defaults == {
        "controller": "sdw",
        "q_a": 1e4,
        "q_r": 1e3,
        "q_r_peak": 500.0,
        "theta": 0.02,
        "delta": 0.001,
        "r": 1e-4,
        "c2": QuarterCar().c2,  # the plant's own default, not a None standing for it
        "road": "iso8608",
        "bump_a": 0.055,
        "road_class": "C",
        "speed": 20.0,
        "seed": 0,
    }


# (TOML text, dotted key the message must name, words of "what was expected")
_REJECTED = [
    # unknown keys
    (_BASE + "[studdy]\nname = 'x'\n", "studdy", "unknown key"),
    (
        _BASE.replace("duration = 1.0", "duration = 1.0\ndurations = 2.0"),
        "run.durations",
        "expected one of: duration, control_rate, dt",
    ),
    (_BASE.replace("[study]", 'runner = "nowhere:X"\n[study]'), "runner", "cannot import"),
    (_BASE.replace("[study]", 'runner = "no_colon"\n[study]'), "runner", "module:attribute"),
    (_BASE + "[grid]\nq_A = [1.0]\n", "grid.q_A", "unknown key; expected one of: controller"),
    (_BASE + "[execution]\nthreads = 2\n", "execution.threads", "unknown key"),
    (
        RANDOM_TOML.replace("log = true", "lg = true"),
        "space.q_a.lg",
        "expected one of: low, high, log",
    ),
    # wrong types
    (
        _BASE.replace("duration = 1.0", 'duration = "1.0"'),
        "run.duration",
        "expected float > 0, found '1.0'",
    ),
    (_BASE + "[grid]\nseed = [1.5]\n", "grid.seed[0]", "expected an integer, found 1.5"),
    (_BASE + "[grid]\nseed = [true]\n", "grid.seed[0]", "found True"),
    (_BASE + "[grid]\nq_a = 1e4\n", "grid.q_a", "expected a non-empty list"),
    (_BASE + "[grid]\ncontroller = [1]\n", "grid.controller[0]", "expected a string"),
    (RANDOM_TOML.replace("n_samples = 50", "n_samples = 50.0"), "study.n_samples", "valid integer"),
    (
        RANDOM_TOML.replace('road_class = ["B", "C", "D"]', "road_class = { low = 1, high = 2 }"),
        "space.road_class",
        "expected a list (one of 'A',",
    ),
    # impossible values
    (_BASE.replace("duration = 1.0", "duration = 0.0"), "run.duration", "expected float > 0"),
    (
        _BASE.replace("duration = 1.0", "duration = 1.0\ncontrol_rate = -5.0"),
        "run.control_rate",
        "expected float > 0",
    ),
    (
        _BASE.replace("duration = 1.0", "duration = 1.0\ndt = 0.01"),
        "run.dt",
        "<= the control period",
    ),
    (_BASE.replace("duration = 1.0", "duration = inf"), "run.duration", "finite number"),
    (_BASE + "[grid]\nq_a = [-1.0]\n", "grid.q_a[0]", "expected float > 0, found -1.0"),
    (_BASE + "[grid]\nq_r = [0.0, -0.5]\n", "grid.q_r[1]", "expected float >= 0"),
    (_BASE + "[grid]\nq_r_peak = [0.0]\n", "grid.q_r_peak[0]", "expected float > 0"),
    (_BASE + "[grid]\ntheta = [-0.01]\n", "grid.theta[0]", "expected float >= 0"),
    (_BASE + "[grid]\ndelta = [0]\n", "grid.delta[0]", "expected float > 0"),
    (_BASE + "[grid]\nc2 = [-1.0]\n", "grid.c2[0]", "expected float >= 0"),
    (_BASE + "[grid]\nspeed = [0.0]\n", "grid.speed[0]", "expected float > 0"),
    (_BASE + "[grid]\nseed = [-1]\n", "grid.seed[0]", "expected integer >= 0"),
    (_BASE + "[grid]\nroad_class = ['C', 'Z']\n", "grid.road_class[1]", "'A', 'B'"),
    (
        _BASE + "[grid]\ncontroller = ['lqr']\n",
        "grid.controller[0]",
        "one of 'passive', 'cw', 'sdw'",
    ),
    (_BASE + "[grid]\nq_a = []\n", "grid.q_a", "expected a non-empty list"),
    (_BASE + "[grid]\nq_a = [1.0, 1]\n", "grid.q_a", "expected distinct values"),
    (_BASE + "[grid]\nseeds = 0\n", "grid.seeds", "expected an integer 1 .."),
    (_BASE + "[grid]\nseed = [1]\nseeds = 3\n", "grid", "either seed (a list) or seeds"),
    (_BASE.replace('"grid"', '"latin"'), "study.design", "'grid' or 'random'"),
    (_BASE.replace('name = "t"', 'name = ""'), "study.name", "at least 1 character"),
    (_BASE + "[execution]\nchunk_size = 0\n", "execution.chunk_size", "greater than or equal"),
    (
        RANDOM_TOML.replace("high = 0.05", "high = -0.05"),
        "space.theta.high",
        "expected float >= 0",
    ),
    (
        RANDOM_TOML.replace(
            "theta = { low = 0.0, high = 0.05 }", "theta = { low = 0.05, high = 0.01 }"
        ),
        "space.theta",
        "expected low < high",
    ),
    (
        RANDOM_TOML.replace(
            "theta = { low = 0.0, high = 0.05 }", "theta = { low = 0.0, high = 0.05, log = true }"
        ),
        "space.theta",
        "expected low > 0 for log = true",
    ),
    (
        RANDOM_TOML.replace("seed = { low = 0, high = 9 }", "seed = { low = 0, high = 9.5 }"),
        "space.seed.high",
        "expected an integer",
    ),
    (
        RANDOM_TOML.replace("n_samples = 50", "n_samples = 0"),
        "study.n_samples",
        "greater than or equal to 1",
    ),
    # rules across tables
    (RANDOM_TOML.replace("n_samples = 50\n", ""), "study.n_samples", "missing required key"),
    (RANDOM_TOML.replace("seed = 12345\n", ""), "study.seed", "missing required key"),
    (
        _BASE.replace('"grid"', '"random"\nn_samples = 2\nseed = 1') + "[grid]\nq_a = [1.0]\n",
        "grid",
        "only for design = 'grid'",
    ),
    (RANDOM_TOML.replace("[space]", "[grid]"), "grid.q_a", "expected a non-empty list"),
    (_BASE + "[space]\nq_a = [1.0]\n", "space", "only for design = 'random'"),
    (
        _BASE.replace('design = "grid"', 'design = "grid"\nn_samples = 3'),
        "study.n_samples",
        "only for design = 'random'",
    ),
    ("[study]\nname = 't'\ndesign = 'grid'\n", "run", "missing required key"),
]


@pytest.mark.parametrize(("text", "key", "expected"), _REJECTED)
def test_fault_is_rejected_naming_the_key(text, key, expected):
    with pytest.raises(ConfigError) as info:
        parse_config(text, source="sweep.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("sweep.toml: invalid sweep config")
    assert re.search(rf"(: |; ){re.escape(key)}: ", message), message
    assert expected in message, message


def test_config_error_is_a_value_error():
    with pytest.raises(ValueError, match="run.duration"):
        parse_config(_BASE.replace("duration = 1.0", "duration = -1.0"))


def test_every_fault_is_reported_at_once():
    text = _BASE.replace("duration = 1.0", "duration = -1.0") + "[grid]\nq_a = [0.0]\nfoo = 1\n"
    message = str(pytest.raises(ConfigError, parse_config, text).value)
    assert "(3 problems)" in message
    for key in ("run.duration", "grid.q_a[0]", "grid.foo"):
        assert key in message


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match=r"missing\.toml: cannot read sweep config"):
        load_config(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match=r"bad\.toml: not valid TOML"):
        load_config(write_config(tmp_path, "[study\nname = 1\n", name="bad.toml"))


def test_direct_construction_is_validated():
    study = {"name": "t", "design": "grid"}
    run = {"duration": 1.0}
    with pytest.raises(ConfigError, match=r"grid\.q_a\[1\]: expected float > 0, found -2.0"):
        SweepConfig(study=study, run=run, grid={"q_a": [1.0, -2.0]})
    with pytest.raises(ConfigError, match=r"grid\.gain: unknown key"):
        SweepConfig(study=study, run=run, grid={"gain": [1.0]})
    with pytest.raises(ConfigError, match=r"run\.duration: expected float > 0"):
        SweepConfig(study=study, run={"duration": -1.0})
    with pytest.raises(ConfigError, match=r"study\.design"):
        SweepConfig(study={"name": "t", "design": "sobol"}, run=run)
    with pytest.raises(ConfigError, match=r"execution\.workers"):
        SweepConfig(study=study, run=run, execution={"workers": 0})
    with pytest.raises(ConfigError, match=r"space\.q_a: expected low < high"):
        SweepConfig(
            study={**study, "design": "random", "n_samples": 2, "seed": 1},
            run=run,
            space={"q_a": {"low": 2.0, "high": 1.0}},
        )


def test_config_is_frozen_and_replaceable():
    config = parse_config(GRID_TOML)
    with pytest.raises(pydantic.ValidationError):
        config.study = StudySettings(name="x", design="grid")  # type: ignore[misc]
    with pytest.raises(TypeError):
        config.grid["q_a"] = [1.0]  # type: ignore[index]
    with pytest.raises(TypeError):
        config.run["duration"] = 3.0  # type: ignore[index]
    changed = config.replace(run={"duration": 3.0})
    assert changed.run["duration"] == 3.0 and changed.grid == config.grid
    with pytest.raises(ConfigError, match="run.duration"):
        config.replace(run={"duration": 0.0})
    assert config.replace(execution=ExecutionSettings(workers=3)).execution.workers == 3


@pytest.mark.parametrize("text", [GRID_TOML, RANDOM_TOML, _BASE])
def test_canonical_toml_round_trips(text):
    config = parse_config(text)
    assert parse_config(config.to_toml()) == config


def test_numpy_values_are_written_as_plain_toml():
    """Defect of issue 11: repr() wrote ``duration = np.float64(2.0)``, which is not TOML."""
    config = SweepConfig(
        study={"name": "np", "design": "grid"},
        run={"duration": np.float64(2.0), "control_rate": np.float64(500.0)},
        grid={"q_a": [np.float64(1e3), np.float64(2e3)], "seed": [np.int64(3)]},
    )
    text = config.to_toml()
    assert "np." not in text
    document = tomllib.loads(text)
    assert document["run"] == {"duration": 2.0, "control_rate": 500.0, "dt": 2e-4}
    assert document["grid"] == {"q_a": [1e3, 2e3], "seed": [3]}
    assert parse_config(text) == config


@pytest.mark.parametrize(
    ("run", "expected"),
    [
        ("dt = 3e-4", "run.dt: expected a whole fraction of the control period"),
        ("control_rate = 0.5", "run.duration: expected at least 2 control samples"),
        ("duration = 1e5", "run.duration: a run of 100000 s at dt = 0.0001 s needs about"),
    ],
)
def test_settings_that_cannot_produce_a_metric_are_rejected(run, expected):
    """Issue 11: dt was silently rounded; control_rate = 0.5 and duration = 1e5 failed per row."""
    text = (
        _BASE.replace("duration = 1.0", "duration = 1.0\n" + run)
        if "duration" not in run
        else _BASE.replace("duration = 1.0", run)
    )
    with pytest.raises(ConfigError, match=re.escape(expected)):
        parse_config(text)


def test_dt_is_recorded_as_used():
    config = parse_config(_BASE.replace("duration = 1.0", "duration = 1.0\ncontrol_rate = 400.0"))
    assert config.run["dt"] == pytest.approx(1 / 4000.0, rel=0, abs=0)
    third = parse_config(_BASE.replace("duration = 1.0", "duration = 1.0\ndt = 2.5e-4"))
    assert third.run["dt"] * 4 * third.run["control_rate"] == pytest.approx(1.0, abs=1e-15)


def test_a_user_runner_next_to_the_config(tmp_path):
    (tmp_path / "my_plant_runner.py").write_text(
        "from nlqr.experiments import FunctionRunner, Metric, Parameter\n"
        "def run(case):\n    return {'y': case['k'] * 2.0}\n"
        "RUNNER = FunctionRunner(name='mine', function=run,\n"
        "    parameters=(Parameter(name='k', kind='float', default=1.0, gt=0, doc='k'),),\n"
        "    metrics=(Metric(name='y', unit='', doc='twice k'),))\n"
    )
    text = '[study]\nname = "m"\ndesign = "grid"\n[run]\n[grid]\nk = [1.0, 2.0]\n'
    path = write_config(tmp_path, 'runner = "my_plant_runner:RUNNER"\n' + text)
    config = load_config(path)
    assert config.declaration.name == "mine" and config.axes["k"] == Values(values=(1.0, 2.0))
    with pytest.raises(ConfigError, match=r"grid\.q_a: unknown key; expected one of: k"):
        load_config(
            write_config(tmp_path, text + "q_a = [1.0]\n", name="bad.toml"),
            runner="my_plant_runner:RUNNER",
        )
