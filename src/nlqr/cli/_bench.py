"""``nlqr bench``: real-time figures of the compiled SDRE loop against scipy and python-control."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import click

from ..exceptions import InputError

__all__ = ["RATIO_NOTE", "bench_command", "peak_rss_mib"]

RATIO_NOTE = (
    "note: a Python loop / compiled loop ratio depends on the machine's state as much as on "
    "the code: each of the Python loop's 2,000 samples runs the interpreter and a dozen small "
    "numpy and scipy calls (scipy's CARE alone, a Schur decomposition of the 8 x 8 "
    "Hamiltonian, takes about 0.5 ms idle), and that slows far more than the compiled loop's "
    "few kilobytes of machine code when other processes share the cores and their caches. "
    "The same code measured 111x idle and 859x loaded: compare the wall times, measured "
    "side by side in the same minute."
)


def peak_rss_mib(who: str = "children") -> float:
    """Peak resident memory of this process or of its waited-for children, MiB.

    ``resource`` is POSIX only, so it is imported here; ``ru_maxrss`` is in KiB on Linux
    and in bytes on macOS. Returns NaN where it is not available (Windows).
    """
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return float("nan")
    which = resource.RUSAGE_CHILDREN if who == "children" else resource.RUSAGE_SELF
    peak = resource.getrusage(which).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024.0


def _check_writable(path: Path) -> None:
    """Fail before the work if ``path`` cannot be written (naming it)."""
    if path.is_dir():
        raise InputError(f"--json: expected a file path, found the directory {str(path)!r}")
    parent = path.parent
    if not parent.is_dir():
        raise InputError(f"--json: cannot write {str(path)!r}: {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise InputError(f"--json: cannot write {str(path)!r}: permission denied")


def _paper_run() -> tuple[float, float]:
    """Wall time (s) and peak RSS (MiB) of ``nlqr paper`` in a child process."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-c",
                "import sys; from nlqr.cli import main; sys.exit(main())",
                "paper",
                "--out",
                tmp,
            ],
            check=True,
            capture_output=True,
        )
        wall = time.perf_counter() - t0
    return wall, peak_rss_mib("children")


@click.command("bench")
@click.option(
    "--json",
    "json_path",
    type=click.Path(path_type=Path),
    default=None,
    help="Also write the figures to this JSON file.",
)
@click.option("--duration", type=float, default=2.0, show_default=True, help="Simulated time, s.")
@click.option("--no-python-loops", is_flag=True, help="Skip the Python loops (scipy, control).")
@click.option("--no-paper", is_flag=True, help="Skip timing `nlqr paper` in a child process.")
@click.option("--no-nmpc", is_flag=True, help="Skip timing the NMPC baseline (CasADi + IPOPT).")
def bench_command(
    json_path: Path | None, duration: float, no_python_loops: bool, no_paper: bool, no_nmpc: bool
) -> None:
    """Time the SDW quarter car's SDRE loop at 1 kHz over the 11 cm bump."""
    from tqdm import tqdm

    from ..experiments import BenchSettings, bench_stages, run_bench

    if not duration > 0:
        raise InputError(f"--duration: expected > 0 s, found {duration!r}")
    if json_path is not None:
        _check_writable(json_path)  # before minutes of work, not after
    settings = BenchSettings(duration=duration, python_loops=not no_python_loops, nmpc=not no_nmpc)
    total = bench_stages(settings) + (0 if no_paper else 1)
    with tqdm(total=total, desc="bench", unit="stage", file=sys.stderr, leave=False) as bar:

        def step(stage: str) -> None:
            bar.set_postfix_str(stage)
            bar.update()

        bar.set_postfix_str("compiling or loading the loop")
        out = run_bench(settings, progress=step)
        if not no_paper:
            bar.set_postfix_str("nlqr paper in a child process")
            out["paper_wall_s"], out["paper_peak_rss_mib"] = _paper_run()
            bar.update()
    echo = click.echo
    echo(f"machine: {out['machine']}")
    echo(f"scenario: {out['scenario']}")
    echo(
        f"compiled SDRE step (matrices + CARE + gain), {out['samples']} samples: "
        f"p50 {out['sdre_step_us_p50']:.1f} us, p99 {out['sdre_step_us_p99']:.1f} us, "
        f"max {out['sdre_step_us_max']:.1f} us (p50 of the best of {out['timed_runs']} "
        "runs, whose medians were "
        + ", ".join(f"{v:.1f}" for v in out["sdre_step_us_p50_all_runs"])
        + " us; p99 and max over all of them)"
    )
    echo(
        f"iterations: p50 {out['iterations_p50']:.0f}, max {out['iterations_max']}; "
        f"fallbacks {out['fallbacks']}"
    )
    echo(
        f"CW step p50 with the sampled-data design: {out['sampled_step_us_p50']:.1f} us; "
        f"with it and {out['preview_s'] * 1e3:.0f} ms of road preview: "
        f"{out['preview_step_us_p50']:.1f} us; re-frozen at the midpoint "
        f"(design='sampled-midpoint'): {out['midpoint_step_us_p50']:.1f} us, with the "
        f"preview {out['midpoint_preview_step_us_p50']:.1f} us; averaged over the hold "
        f"(design='sampled-trapezoid'): {out['trapezoid_step_us_p50']:.1f} us"
    )
    echo(
        f"output feedback ({out['observer_scenario']}): control step p50 "
        f"{out['observer_control_step_us_p50']:.1f} us, observer step (dual CARE + filter) "
        f"{out['observer_step_us_p50']:.1f} us, together {out['observer_total_step_us_p50']:.1f}"
        f" us: {out['observer_step_ratio']:.2f}x the control step (same run; target <= 2x)"
    )
    echo(
        f"constraint layer (realistic car, SDW, travel bound, {out['preview_s'] * 1e3:.0f} ms "
        f"preview): step p50 {out['constrained_step_us_p50']:.1f} us against "
        f"{out['unconstrained_real_step_us_p50']:.1f} us without it, "
        f"{out['constrained_step_ratio']:.2f}x (same run, alternating)"
    )
    if "nmpc_step_ms_p50" in out:
        echo(
            f"NMPC baseline (CasADi + IPOPT, {out['nmpc_horizon_s'] * 1e3:.0f} ms horizon, road "
            f"preview), {out['nmpc_samples']} samples: p50 {out['nmpc_step_ms_p50']:.2f} ms, "
            f"max {out['nmpc_step_ms_max']:.2f} ms a step, "
            f"{out['nmpc_over_sdre_preview_step']:.0f}x SDRE's step with preview"
        )
    echo(
        f"deadline misses in the worst run: {out['deadline_misses_1ms']} over 1 ms, "
        f"{out['deadline_misses_100us']} over 100 us"
    )
    echo(
        f"whole simulation, compiled loop: {out['sim_wall_s'] * 1e3:.1f} ms wall "
        f"(cold sign solve at every sample: {out['sim_wall_cold_s'] * 1e3:.1f} ms)"
    )
    python_loops = 0
    for key, label in (
        ("nlqr_python", "Python loop, nlqr sign"),
        ("scipy", "Python loop, scipy"),
        ("control", "Python loop, python-control care"),
    ):
        if f"{key}_loop_wall_s" in out:
            python_loops += 1
            wall = out[f"{key}_loop_wall_s"]
            echo(
                f"{label}: {wall:.2f} s wall, {wall / out['sim_wall_s']:.0f}x the compiled "
                f"loop ({wall / out['sim_wall_cold_s']:.0f}x the cold one)"
            )
    if python_loops:
        echo(RATIO_NOTE)
    echo(
        f"first call in this process: {out['compile_s']:.2f} s "
        f"({'loaded from cache' if out['compile_cache_hit'] else 'compiled'}); timed variant "
        f"{out['compile_timed_s']:.2f} s"
    )
    if "paper_wall_s" in out:
        echo(
            f"nlqr paper: {out['paper_wall_s']:.1f} s wall, "
            f"peak RSS {out['paper_peak_rss_mib']:.0f} MiB"
        )
    if json_path is not None:
        json_path.write_text(json.dumps(out, indent=2))
        echo(f"wrote {json_path.resolve()}")
