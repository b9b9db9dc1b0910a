"""The trials table: one Parquet file per finished trial, written before Optuna is told.

Layout of an output directory ``OUT``::

    OUT/study.db                        the Optuna study (SQLite; unless [study] storage)
    OUT/trials/trial-<number>.parquet   one row per run of a finished trial
    OUT/evaluations.parquet             references and chosen designs, in and out of sample
    OUT/_tune.lock                      held (flock) while a tuner writes to OUT

A trial's file is written atomically *before* the trial is told to the study, so every
finished trial has its file; a file whose trial did not finish (the tuner was killed in
between) is removed when the study resumes (:func:`prune_trial_files`). Read the table
with :func:`read_trials` or ``pandas.read_parquet(OUT / "trials")``.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from nlqr.exceptions import InputError

from ..runner import Runner
from ..sweep._store import _atomic_write
from ._evaluate import Run

try:  # POSIX only
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "DESIGN_COLUMN",
    "HELD_OUT_COLUMN",
    "ROADS_COLUMN",
    "TRIAL_COLUMN",
    "lock_dir",
    "prune_trial_files",
    "read_trials",
    "runs_table",
    "trial_path",
    "write_table",
]

TRIAL_COLUMN, DESIGN_COLUMN, ROADS_COLUMN, HELD_OUT_COLUMN = "trial", "design", "roads", "held_out"
TRIALS_DIR, LOCK = "trials", "_tune.lock"
_TYPES = {"float": pa.float64(), "int": pa.int64(), "str": pa.string()}


def runs_table(
    runner: Runner,
    runs: Sequence[Run],
    results: Sequence[tuple[tuple[float, ...] | None, str | None, float]],
    *,
    label: dict[str, object],
    held_out: bool,
) -> pa.Table:
    """One row per run: ``label`` columns, road set, every parameter and setting, every
    metric (null for a failed run), ``error`` and ``wall_time`` (s)."""
    params = [*runner.parameters, *runner.settings]
    columns: dict[str, list[object]] = {k: [v] * len(runs) for k, v in label.items()}
    columns[ROADS_COLUMN] = [r.roads for r in runs]
    columns[HELD_OUT_COLUMN] = [held_out] * len(runs)
    for p in params:
        columns[p.name] = [r.case.get(p.name) for r in runs]
    for i, m in enumerate(runner.metrics):
        columns[m.name] = [None if res[0] is None else res[0][i] for res in results]
    columns["error"] = [res[1] for res in results]
    columns["wall_time"] = [res[2] for res in results]
    fields = [
        *((k, pa.int64() if isinstance(v, int) else pa.string()) for k, v in label.items()),
        (ROADS_COLUMN, pa.string()),
        (HELD_OUT_COLUMN, pa.bool_()),
        *((p.name, _TYPES[p.kind]) for p in params),
        *((m.name, pa.float64()) for m in runner.metrics),
        ("error", pa.string()),
        ("wall_time", pa.float64()),
    ]
    schema = pa.schema(fields)
    return pa.table({f.name: pa.array(columns[f.name], f.type) for f in schema}, schema=schema)


def write_table(path: Path, table: pa.Table) -> None:
    """Write ``table`` to ``path`` atomically (complete or absent, also after SIGKILL)."""
    buffer = io.BytesIO()
    pq.write_table(table, buffer, write_page_checksum=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    _atomic_write(path, buffer.getvalue())


def trial_path(out: Path, number: int) -> Path:
    """The Parquet file of trial ``number``."""
    return out / TRIALS_DIR / f"trial-{number:06d}.parquet"


def prune_trial_files(out: Path, finished: Iterable[int]) -> list[Path]:
    """Remove the trial files (and temporary files) of trials that did not finish."""
    keep = {trial_path(out, n).name for n in finished}
    removed = []
    folder = out / TRIALS_DIR
    for path in sorted(folder.iterdir()) if folder.is_dir() else []:
        if path.name not in keep:
            path.unlink()
            removed.append(path)
    return removed


def read_trials(out: str | os.PathLike[str]) -> pd.DataFrame:
    """Every finished trial's runs, one row per run, ordered by trial and run.

    Raises
    ------
    InputError
        If ``out`` holds no trials.
    """
    folder = Path(out) / TRIALS_DIR
    files = sorted(folder.glob("trial-*.parquet")) if folder.is_dir() else []
    if not files:
        raise InputError(f"out: expected a tuning directory with trials, found none in {out}")
    return pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)


@contextmanager
def lock_dir(out: Path) -> Iterator[None]:
    """Hold ``OUT/_tune.lock`` so two tuners never write one directory."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / LOCK, "a+") as handle:
        if fcntl is not None:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                raise InputError(
                    f"out: expected a directory no other tuner is writing, found {out} locked"
                ) from None
        yield
