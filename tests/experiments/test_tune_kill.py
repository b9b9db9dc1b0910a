"""A tuner killed with SIGKILL twice resumes to every finished trial exactly once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
from optuna.trial import TrialState

from nlqr.experiments.tune import load_tune_config, read_trials

pytestmark = pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")

_SRC = Path(__file__).resolve().parents[2] / "src"
_HERE = Path(__file__).resolve().parent
N_TRIALS = 14

# 14 trials of 2 runs of 0.1 s on 1 worker, 2 trials in flight: about 3 s of work.
_CONFIG = f"""\
runner = "tune_runners:SLOW_OSCILLATOR"
[study]
name = "killed"
n_trials = {N_TRIALS}
population_size = 4
seed = 3

[run]
duration = 0.5

[space]
theta = {{ low = 0.0, high = 0.5 }}
q_a = {{ low = 1e3, high = 1e5, log = true }}

[roads.speeds]
speed = [10.0, 20.0]

[[objectives]]
metric = "rms"
roads = "speeds"

[[objectives]]
metric = "peak_speed"
roads = "speeds"
aggregate = "max"

[[constraints]]
metric = "final"
roads = "speeds"
aggregate = "max"
max = 0.5

[execution]
workers = 1
"""

_CHILD = """\
import sys
from nlqr.experiments.tune import load_tune_config, run_tuning
run_tuning(load_tune_config(sys.argv[1]), sys.argv[2], progress=False)
"""


def _start(config: Path, out: Path, log: Path) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(_SRC), str(_HERE)])}
    with open(log, "wb") as stderr:
        return subprocess.Popen(
            [sys.executable, "-c", _CHILD, str(config), str(out)],
            env=env,
            start_new_session=True,  # its own process group: the kill reaches the workers too
            stderr=stderr,
        )


def _files(out: Path) -> int:
    return len(list((out / "trials").glob("trial-*.parquet")))


def _kill_after(proc: subprocess.Popen[bytes], out: Path, n_files: int, log: Path) -> None:
    deadline = time.monotonic() + 240
    while _files(out) < n_files:
        assert proc.poll() is None, log.read_text()
        assert time.monotonic() < deadline, "the tuner made no progress"
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _trials(out: Path) -> list[optuna.trial.FrozenTrial]:
    study = optuna.load_study(study_name="killed", storage=f"sqlite:///{out / 'study.db'}")
    return study.get_trials()


def _finished(trials: list[optuna.trial.FrozenTrial]) -> dict[int, tuple[dict, tuple]]:
    return {t.number: (t.params, tuple(t.values)) for t in trials if t.state == TrialState.COMPLETE}


def test_sigkill_twice_every_finished_trial_once(tmp_path):
    config = tmp_path / "tune.toml"
    config.write_text(_CONFIG)
    out = tmp_path / "out"
    seen: dict[int, tuple[dict, tuple]] = {}
    interrupted = 0
    log = tmp_path / "stderr.txt"
    for n_files in (3, 8):
        _kill_after(_start(config, out, log), out, n_files, log)
        trials = _trials(out)
        running = [t for t in trials if t.state == TrialState.RUNNING]
        assert running, "the kill should leave a trial running"
        interrupted += len(running)
        finished = _finished(trials)
        assert finished.items() >= seen.items()  # nothing finished before is lost or altered
        seen = finished
    child = _start(config, out, log)
    assert child.wait(timeout=240) == 0, log.read_text()

    trials = _trials(out)
    finished = _finished(trials)
    assert len(finished) == N_TRIALS
    assert finished.items() >= seen.items()
    assert not [t for t in trials if t.state == TrialState.RUNNING]
    failed = [t for t in trials if t.state == TrialState.FAIL]
    stale = [t for t in failed if t.user_attrs.get("interrupted")]
    # the other failed trials are NSGA-II's copies of a parent, asked again
    assert all(t.user_attrs.get("duplicate") for t in failed if t not in stale)
    assert len(stale) == interrupted
    # no design evaluated twice, and every interrupted design evaluated once afterwards
    designs = [tuple(sorted(p.items())) for p, _ in finished.values()]
    assert len(set(designs)) == N_TRIALS
    for t in stale:
        assert designs.count(tuple(sorted(t.params.items()))) == 1
    # the Parquet table holds exactly the finished trials, each run once
    table = read_trials(out)
    assert sorted(set(table["trial"])) == sorted(finished)
    assert len(table) == 2 * N_TRIALS
    assert not table.duplicated(["trial", "roads", "speed"]).any()
    # a finished trial's stored objectives are those of its stored runs
    runs = load_tune_config(config)
    for number, (params, values) in finished.items():
        rows = table[table["trial"] == number]
        assert rows["theta"].iloc[0] == params["theta"]
        assert values[0] == pytest.approx(rows["rms"].mean(), rel=1e-12)
        assert values[1] == pytest.approx(rows["peak_speed"].max(), rel=1e-12)
    assert runs.study.n_trials == N_TRIALS
