"""``nlqr suspension``: the realistic-suspension study (issue 13), end to end."""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import click

from ..exceptions import InputError
from ._paths import writable_dir
from ._progress import compile_aware

__all__ = ["suspension_command"]


def _overrides(pairs: tuple[str, ...]) -> dict[str, float | str]:
    out: dict[str, float | str] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InputError(f"--set: expected NAME=VALUE, found {pair!r}")
        try:
            out[key.strip()] = float(value) if key.strip() != "road_class" else value
        except ValueError:
            out[key.strip()] = value.strip()
    return out


@click.command("suspension")
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    default=Path("nlqr-suspension"),
    show_default=True,
    help="Output directory for figures, metrics.csv, report.md.",
)
@click.option(
    "--controller",
    "controllers",
    multiple=True,
    default=("passive", "cw", "sdw", "sdw_rh", "sdw_limit"),
    show_default=True,
    help="passive, cw, sdw, sdw_rh or sdw_limit (repeat for several).",
)
@click.option(
    "--actuator",
    "actuators",
    multiple=True,
    default=("ideal", "limited"),
    show_default=True,
    help="ideal or limited (repeat for several).",
)
@click.option(
    "--feedback",
    "feedbacks",
    multiple=True,
    default=("state", "observer", "observer-fixed"),
    show_default=True,
    help="state, observer (SDRE filter) or observer-fixed (fixed-gain filter); repeat.",
)
@click.option(
    "--observer-actuator",
    "observer_actuators",
    multiple=True,
    default=("limited",),
    show_default=True,
    help="Actuators whose SDRE controllers also run with the filters (repeat).",
)
@click.option(
    "--a",
    "bump_a",
    type=float,
    multiple=True,
    default=(0.01, 0.055),
    show_default=True,
    help="Bump half-height, m (repeat).",
)
@click.option(
    "--road-class",
    "road_classes",
    multiple=True,
    default=("A", "B", "C", "D"),
    show_default=True,
    help="ISO 8608 class (repeat).",
)
@click.option(
    "--speed",
    "speeds",
    type=float,
    multiple=True,
    default=(10.0, 20.0, 30.0),
    show_default=True,
    help="Speed on the ISO roads, m/s (repeat).",
)
@click.option(
    "--iso-duration",
    type=float,
    default=10.0,
    show_default=True,
    help="Simulated time on an ISO road, s.",
)
@click.option(
    "--bump-duration",
    type=float,
    default=2.0,
    show_default=True,
    help="Simulated time over a bump, s.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="ISO road seed.")
@click.option(
    "--set",
    "sets",
    multiple=True,
    metavar="NAME=VALUE",
    help="Override any runner parameter (f_max, tau, q_t, r_peak, ...); repeat.",
)
def suspension_command(
    *, out: Path, controllers: tuple[str, ...], actuators: tuple[str, ...],
    feedbacks: tuple[str, ...], observer_actuators: tuple[str, ...],
    bump_a: tuple[float, ...], road_classes: tuple[str, ...], speeds: tuple[float, ...],
    iso_duration: float, bump_duration: float, seed: int, sets: tuple[str, ...],
) -> None:  # fmt: skip
    """The realistic suspension: actuator limit and lag, unilateral tyre, road holding,
    output feedback."""
    from tqdm import tqdm

    from ..experiments.suspension import (
        SuspensionConfig,
        run_suspension_study,
        study_cases,
        write_report,
    )
    from ..plotting import plot_suspension_figures

    config = SuspensionConfig(
        controllers=controllers, actuators=actuators, bump_a=bump_a,  # type: ignore[arg-type]
        feedbacks=feedbacks, observer_actuators=observer_actuators,  # type: ignore[arg-type]
        road_classes=road_classes, speeds=speeds, iso_duration=iso_duration,
        bump_duration=bump_duration, seed=seed, overrides=_overrides(sets),
        figure_class=road_classes[-1] if road_classes else "D",
        figure_speed=20.0 if 20.0 in speeds else (speeds[0] if speeds else 20.0),
    )  # fmt: skip
    out = writable_dir(out)
    start = time.perf_counter()
    total = len(study_cases(config))
    with (
        tqdm(total=total, desc="simulating", unit="run", leave=False) as bar,
        compile_aware(bar),
    ):

        def step(case: Mapping[str, Any]) -> None:
            bar.set_postfix_str(
                f"{case['actuator']} {case['controller']} {case['feedback']} {case['road']}"
            )
            bar.update()

        study = run_suspension_study(config, on_run=step)
    figures = plot_suspension_figures(study, out)
    metrics = out / "metrics.csv"
    study.metrics.to_csv(metrics, index=False)
    report = write_report(study, figures, out / "report.md")
    failed = int((study.metrics["error"] != "").sum())
    click.echo(f"wrote {len(figures)} figures, {metrics.name} and {report.name} to {out.resolve()}")
    click.echo(f"{len(study.metrics)} runs, {failed} failed; done in "
               f"{time.perf_counter() - start:.1f} s")  # fmt: skip
