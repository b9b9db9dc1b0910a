"""Tuning configs: validated against the runner's declaration, every fault named."""

from __future__ import annotations

import pytest

from nlqr.exceptions import ConfigError, InputError
from nlqr.experiments.paper import PaperConfig, read_weights
from nlqr.experiments.tune import distributions, parse_tune_config

GOOD = """\
[study]
name = "t"
n_trials = 4

[run]
duration = 1.0

[fixed]
controller = "sdw"

[space]
q_a = { low = 1e3, high = 1e5, log = true }
theta = { low = 0.0, high = 0.05 }
road_class = ["C", "D"]

[roads.random]
speed = [10.0, 20.0]
seeds = [0, 1]
held_out_seeds = [5]

[roads.bumps]
road = ["bump"]
bump_a = [0.01, 0.055]

[[objectives]]
metric = "wk_rms_accel"
roads = "random"

[[constraints]]
metric = "peak_travel"
roads = "bumps"
aggregate = "max"
max = 0.055

[references]
cw = { controller = "cw" }

[report]
dominate = ["cw"]
"""


def test_good_config_derives_space_and_roads():
    config = parse_tune_config(GOOD)
    space = distributions(config)
    assert list(space) == ["q_a", "theta", "road_class"]  # the runner's declaration order
    assert space["q_a"].log and space["q_a"].low == 1e3
    assert space["road_class"].choices == ("C", "D")
    assert config.road_cases("random") == [
        {"speed": s, "seed": k} for s in (10.0, 20.0) for k in (0, 1)
    ]
    assert config.road_cases("random", held_out=True) == [
        {"speed": 10.0, "seed": 5},
        {"speed": 20.0, "seed": 5},
    ]
    assert config.road_cases("bumps", held_out=True) == config.road_cases("bumps")
    assert config.run["dt"] == pytest.approx(1e-4)  # the runner's derived setting
    assert parse_tune_config(config.to_toml()) == config


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "n_trials = 4",
            "n_trials = 0",
            "study.n_trials: Input should be greater than or equal to 1",
        ),
        ("q_a = { low = 1e3", "q_x = { low = 1e3", "space.q_x: unknown parameter"),
        ("low = 0.0, high = 0.05", "low = 0.05, high = 0.01", "space.theta: expected low < high"),
        (
            "low = 0.0, high = 0.05",
            "low = -1.0, high = 0.01",
            "space.theta.low: expected float >= 0",
        ),
        (
            'road_class = ["C", "D"]',
            'road_class = ["C", "Z"]',
            "space.road_class[1]: expected one of",
        ),
        (
            "held_out_seeds = [5]",
            "held_out_seeds = [1]",
            "roads.random.held_out_seeds: expected seeds never searched, found [1]",
        ),
        ("held_out_seeds = [5]\n", "", "roads.random: expected both seeds and held_out_seeds"),
        (
            'metric = "wk_rms_accel"',
            'metric = "comfort"',
            "objectives[0].metric: expected one of: rms_accel",
        ),
        (
            'roads = "random"',
            'roads = "smooth"',
            "objectives[0].roads: expected one of: random, bumps",
        ),
        ('aggregate = "max"', 'aggregate = "median"', "constraints[0].aggregate: Input should be"),
        ("max = 0.055", "maximum = 0.055", "constraints[0].max: missing required key"),
        (
            'dominate = ["cw"]',
            'dominate = ["sdw"]',
            "report.dominate: expected names in [references], found 'sdw'",
        ),
        (
            'cw = { controller = "cw" }',
            'cw = { controller = "lqr" }',
            "references.cw.controller: expected one of",
        ),
        ("duration = 1.0", "duration = -1.0", "run.duration: expected float > 0"),
        (
            '[fixed]\ncontroller = "sdw"',
            '[fixed]\ncontroller = "sdw"\nq_a = 1.0',
            "space.q_a: also given in [fixed]",
        ),
        (
            "speed = [10.0, 20.0]",
            "speed = [10.0, 20.0]\nseed = [1]",
            "roads.random.seed: use seeds",
        ),
        ("[study]", 'runner = "nowhere:RUNNER"\n[study]', "runner: cannot import 'nowhere'"),
    ],
)
def test_each_fault_is_named(old, new, message):
    assert old in GOOD
    with pytest.raises(ConfigError, match="invalid tune config") as info:
        parse_tune_config(GOOD.replace(old, new, 1))
    assert message in str(info.value)
    assert "\n" not in str(info.value)


def test_missing_tables_and_bad_toml():
    with pytest.raises(ConfigError, match="objectives: missing required key"):
        parse_tune_config(GOOD.split("[[objectives]]")[0])
    with pytest.raises(ConfigError, match="not valid TOML"):
        parse_tune_config("[study\n")
    with pytest.raises(ConfigError, match="extra: unknown key"):
        parse_tune_config(GOOD + "\n[extra]\nx = 1\n")


def test_paper_weights_are_checked(tmp_path):
    path = tmp_path / "w.toml"
    path.write_text("[sdw]\nq_a = 2e4\ntheta = 0.03\n[cw]\nq_r = 10.0\n")
    weights = read_weights(path)
    assert weights == {"sdw": {"q_a": 2e4, "theta": 0.03}, "cw": {"q_r": 10.0}}
    config = PaperConfig(cw_weights=weights["cw"], sdw_weights=weights["sdw"])
    assert config.sdw_weights["theta"] == 0.03
    with pytest.raises(InputError, match="sdw_weights.q_x: expected one of q_a, q_r_peak"):
        PaperConfig(sdw_weights={"q_x": 1.0})
    with pytest.raises(InputError, match="theta: expected >= 0"):
        PaperConfig(sdw_weights={"theta": -1.0})
    path.write_text("[sdw\n")
    with pytest.raises(ConfigError, match="cannot read the weights"):
        read_weights(path)
