"""``nlqr codegen`` (the minimal contract) and the Cortex-M7 cross-compile."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from nlqr.cli import main
from nlqr.codegen import find_compiler, generate_c
from nlqr.codegen._build import STRICT_FLAGS
from nlqr.codegen._target import cortex_m7_report, find_arm_compiler
from nlqr.plants import QuarterCar, sdw_cost

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _compiles(directory: Path, stem: str) -> None:
    cc = find_compiler()
    if cc is None:
        pytest.skip("no C compiler (cc/gcc)")
    proc = subprocess.run(
        [cc, *STRICT_FLAGS, "-O2", "-c", f"{stem}.c"],
        cwd=directory, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


@pytest.mark.parametrize(
    ("model", "stem"),
    [("quarter-car", "nlqr_quarter_car"), (f"{EXAMPLES}/cart_pole.py:make_cost", "nlqr_cart_pole"),
     ("suspension", "nlqr_suspension")],
)  # fmt: skip
def test_codegen_writes_a_c_and_an_h_that_compile(tmp_path, capsys, model, stem):
    out = tmp_path / "gen"
    assert main(["codegen", model, "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [f"{stem}.c", f"{stem}.h"]
    printed = capsys.readouterr().out
    assert str(out / f"{stem}.c") in printed
    header = (out / f"{stem}.h").read_text()
    assert f"int {stem}_step({stem}_state *state" in header
    assert f"void {stem}_init(" in header and f"void {stem}_reset(" in header
    # the realistic suspension comes with its filter, the others without one
    assert (f"int {stem}_observe(" in header) == (model == "suspension")
    assert ("p = 3 sensors" in printed) == (model == "suspension")
    _compiles(out, stem)


def test_codegen_bad_model_is_one_line(tmp_path, capsys):
    assert main(["codegen", "no_such_module:thing", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("nlqr: error: MODEL:") and err.count("\n") == 1
    assert main(["codegen", f"{EXAMPLES}/cart_pole.py:SETTLE_BAND", "--out", str(tmp_path)]) == 1
    assert "expected a SymbolicCost" in capsys.readouterr().err


def _arm_compiler() -> str:
    """arm-none-eabi-gcc, installed with apt-get when missing and permitted."""
    found = find_arm_compiler()
    if found is not None:
        return found
    apt = shutil.which("apt-get")
    if apt is None or os.geteuid() != 0 or os.environ.get("NLQR_NO_APT"):
        why = "no apt-get" if apt is None else "not root" if os.geteuid() != 0 else "NLQR_NO_APT"
        pytest.skip(
            f"Cortex-M7 check skipped: arm-none-eabi-gcc missing and cannot install ({why})"
        )
    proc = subprocess.run(
        [apt, "install", "-y", "--no-install-recommends", "gcc-arm-none-eabi",
         "libnewlib-arm-none-eabi"],
        capture_output=True, text=True, check=False, timeout=900,
        env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"},
    )  # fmt: skip
    found = find_arm_compiler()
    if found is None:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["?"]
        pytest.skip(f"Cortex-M7 check skipped: apt-get install failed: {tail[0]}")
    return found


def _suspension_code():
    from nlqr.experiments.suspension import output_feedback_design

    design = output_feedback_design()
    return generate_c(design.cost, name="suspension", observer=design.observer,
                      control_rate=design.control_rate, substeps=design.substeps)  # fmt: skip


@pytest.mark.parametrize("which", ["quarter_car", "suspension"])
def test_cortex_m7_build(tmp_path, capsys, which):
    """Warning-free for the M7 (strict flags); no static memory; a bounded, static stack;
    for the realistic suspension, with its filter's step too."""
    cc = _arm_compiler()
    if which == "quarter_car":
        code = generate_c(sdw_cost(QuarterCar()), name="quarter_car")
    else:
        code = _suspension_code()
    report = cortex_m7_report(code, tmp_path, compiler=cc)
    with capsys.disabled():
        print(f"\nCortex-M7, {which} ({report['flags']}): text {report['text']} B, data "
              f"{report['data']} B, bss {report['bss']} B, stack {report['stack']} B "
              f"({' > '.join(report['stack_path'])}), observe stack "
              f"{report.get('observe_stack', '-')} B, state {report['state_bytes']} B")  # fmt: skip
    assert report["data"] == 0 and report["bss"] == 0  # all memory is the caller's state
    assert report["stack_bounded"]
    assert report["stack_path"][0] == f"nlqr_{which}_step" and len(report["stack_path"]) > 1
    assert 0 < report["stack"] < 4096 and 0 < report["text"] < 64 * 1024
    if which == "suspension":
        assert report["observe_stack_path"][0] == "nlqr_suspension_observe"
        assert 0 < report["observe_stack"] < 4096
