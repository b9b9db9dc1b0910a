"""The nlqr command line: the paper job end to end, and one-line errors."""

from __future__ import annotations

import os
import subprocess
import sys

import pandas as pd
import pytest

from nlqr.cli import main

COLUMNS = [
    "a",
    "controller",
    "peak_abs_accel",
    "rms_accel",
    "peak_abs_rattlespace",
    "exceeds_limit",
    "peak_abs_sprung",
    "peak_abs_unsprung",
    "peak_abs_force",
    "cost_J",
    "cost_J_inf",
    "sdre_fallbacks",
]


def test_paper_smoke(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--duration", "0.5"]) == 0
    captured = capsys.readouterr()
    printed = captured.out
    assert str(out.resolve()) in printed
    # issue 11: a cold numba cache sat at "0/6" with no word of the compile
    assert "compiling (first run only)..." in captured.err and "simulating" in captured.err
    df = pd.read_csv(out / "metrics.csv")
    assert list(df.columns) == COLUMNS
    assert len(df) == 6
    assert sorted(p.name for p in out.glob("fig*.png"))[0] == "fig2_acceleration_a0.01.png"
    assert len(list(out.glob("fig*.png"))) == 8
    report = (out / "report.md").read_text()
    assert "![fig7_rattlespace_a0.055](fig7_rattlespace_a0.055.png)" in report
    assert report.count("*Seed:*") == 4


def _run(args, tmp_path):
    env = dict(os.environ)
    return subprocess.run(
        [sys.executable, "-c", "import sys; from nlqr.cli import main; sys.exit(main())", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        timeout=300,
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (
            ["paper", "--controller", "skyhook"],
            "controller: expected one of passive, cw, sdw, found 'skyhook'",
        ),
        (["paper", "--m1", "-290"], "m1: expected a finite number > 0, found -290"),
        (["paper", "--a", "0"], "bump_a: expected half-heights > 0 m, found 0.0"),
        (
            ["paper", "--out", "/proc/nlqr-cannot-write"],
            "--out: cannot write to '/proc/nlqr-cannot-write'",
        ),
        (["paper", "--duration", "abc"], "'abc' is not a valid float"),
        (["bogus"], "No such command 'bogus'"),
    ],
)
def test_bad_input_is_one_line_no_traceback(tmp_path, args, needle):
    proc = _run(args, tmp_path)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("nlqr: error: ")
    assert needle in lines[0]
    assert "Traceback" not in proc.stderr


def test_bench_json_keys(tmp_path, capsys):
    import json

    path = tmp_path / "bench.json"
    args = ["bench", "--json", str(path), "--duration", "0.05", "--no-python-loops", "--no-paper"]
    assert main(args) == 0
    data = json.loads(path.read_text())
    for key in (
        "sdre_step_us_p50",
        "sdre_step_us_p99",
        "sdre_step_us_max",
        "sim_wall_s",
        "sim_wall_cold_s",
        "speedup_vs_scipy",
        "compile_s",
        "iterations_p50",
        "deadline_misses_1ms",
        "deadline_misses_100us",
        "sampled_step_us_p50",
        "preview_step_us_p50",
        "midpoint_step_us_p50",
        "midpoint_preview_step_us_p50",
        "trapezoid_step_us_p50",
        "nmpc_step_ms_p50",
        "nmpc_over_sdre_preview_step",
        "observer_control_step_us_p50",
        "observer_step_us_p50",
        "observer_step_ratio",
        "constrained_step_us_p50",
        "constrained_step_ratio",
    ):
        assert key in data
    assert data["constrained_step_ratio"] == (
        data["constrained_step_us_p50"] / data["unconstrained_real_step_us_p50"]
    )
    total = data["observer_total_step_us_p50"]  # issue 13: control + observer, same run
    assert data["observer_step_ratio"] == total / data["observer_control_step_us_p50"]
    assert data["observer_step_us_p50"] > 0 and data["observer_dual_fallbacks"] == 0
    assert data["samples"] == data["nmpc_samples"] == 50
    assert data["nmpc_failures"] == 0 and data["nmpc_step_ms_p50"] > 0
    assert data["sampled_fallbacks"] == data["preview_fallbacks"] == 0
    assert data["midpoint_fallbacks"] == data["midpoint_preview_fallbacks"] == 0
    assert 0 < data["sdre_step_us_p50"] <= data["sdre_step_us_p99"] <= data["sdre_step_us_max"]
    captured = capsys.readouterr()
    assert "p50" in captured.out and "the control step (same run" in captured.out
    assert "bench:" in captured.err and "stage" in captured.err  # issue 11: 2 min of silence


def test_bench_checks_its_output_path_before_the_work(tmp_path, monkeypatch, capsys):
    """Issue 11: ``--json nodir/b.json`` ran the whole benchmark, then lost the results."""
    import nlqr.experiments._bench as bench

    def never(*args, **kwargs):
        raise AssertionError("the benchmark ran")

    monkeypatch.setattr(bench, "run_bench", never)
    assert main(["bench", "--json", str(tmp_path / "nodir" / "b.json")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("nlqr: error: --json: cannot write") and "nodir" in err
    assert main(["bench", "--json", str(tmp_path)]) == 1
    assert "expected a file path" in capsys.readouterr().err


def test_cli_imports_without_resource():
    """Issue 11: the POSIX-only ``resource`` at the top level broke the CLI on Windows."""
    code = "import sys; sys.modules['resource'] = None; import nlqr.cli; print('ok')"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


@pytest.mark.parametrize(("platform", "raw"), [("linux", 2048), ("darwin", 2 * 2**20)])
def test_peak_rss_units(monkeypatch, platform, raw):
    """ru_maxrss is KiB on Linux and bytes on macOS."""
    import resource
    import types

    from nlqr.cli._bench import peak_rss_mib

    monkeypatch.setattr(sys, "platform", platform)
    monkeypatch.setattr(resource, "getrusage", lambda who: types.SimpleNamespace(ru_maxrss=raw))
    assert peak_rss_mib() == 2.0


def test_audit_quick_writes_its_table_report_and_figures(tmp_path, capsys):
    out = tmp_path / "audit"
    assert main(["audit", "--quick", "--out", str(out)]) == 0
    df = pd.read_csv(out / "optimality.csv")
    assert list(df.columns)[:6] == ["a", "cost", "controller", "J", "J_opt", "ratio"]
    assert (df["ratio"] >= 1.0 - 1e-9).all()  # no controller beats the optimum
    assert (out / "report.md").exists() and list(out.glob("optimal_*.png"))
    assert (out / "preview.csv").exists() and list(out.glob("preview_*.png"))
    assert "J/J_opt" in capsys.readouterr().out
