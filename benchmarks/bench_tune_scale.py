"""Speed-up of ``nlqr tune`` on a dask LocalCluster: the same study on 1 and on N workers.

    python benchmarks/bench_tune_scale.py examples/tune.toml --trials 24 --workers 2

Each measurement starts a fresh study (same config and seed, so the same designs are
asked in the same order up to the parallel asks) in a temporary directory, opens the
LocalCluster first and times the search alone (cluster start-up excluded; every worker
has loaded the compiled model before the clock starts). The load average is printed
with each run: on a shared machine compare runs of the same invocation only.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from nlqr.experiments.sweep._sweep import LOCAL_CLUSTER
from nlqr.experiments.tune import load_tune_config, parse_tune_config, run_tuning
from nlqr.experiments.tune._study import _session


def _measure(config_text: str, base_dir: Path, workers: int) -> tuple[float, float]:
    config = parse_tune_config(config_text, base_dir=base_dir)
    with (
        tempfile.TemporaryDirectory() as tmp,
        _session(config, Path(tmp), LOCAL_CLUSTER, workers) as pool,
    ):
        # warm every worker: one tiny study of 1 trial per worker loads the compiled model
        warm = parse_tune_config(
            config_text.replace(f'name = "{config.study.name}"', 'name = "warm"').replace(
                f"n_trials = {config.study.n_trials}", f"n_trials = {workers}"
            ),
            base_dir=base_dir,
        )
        run_tuning(warm, Path(tmp) / "warm", pool=pool, progress=False)
        start = time.perf_counter()
        summary = run_tuning(config, Path(tmp) / "study", pool=pool, progress=False)
        wall = time.perf_counter() - start
    assert summary.ran == config.study.n_trials
    return wall, summary.run_time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    base = load_tune_config(args.config)
    text = args.config.read_text().replace(
        f"n_trials = {base.study.n_trials}", f"n_trials = {args.trials}"
    )
    walls = {}
    for n in (1, args.workers):
        load = os.getloadavg()
        wall, runs = _measure(text, args.config.resolve().parent, n)
        walls[n] = wall
        print(
            f"workers={n}: {args.trials} trials in {wall:.1f} s wall ({runs:.1f} s of runs); "
            f"load average before {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, after "
            f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}"
        )
    print(f"speed-up of {args.workers} workers over 1: {walls[1] / walls[args.workers]:.2f}x")


if __name__ == "__main__":
    main()
