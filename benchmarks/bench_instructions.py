"""Instructions per call of the generated C SDRE step, counted by valgrind's callgrind.

Scenario: the seed's SDW quarter car (``nlqr codegen quarter-car``: ``generate_c`` of
``nlqr.sdw_cost(nlqr.QuarterCar())``) at 1 kHz over the 5.5 cm bump
(``Bump(a=0.055)``), 2 s. The library's compiled loop (``nlqr.simulate``, warm
start) runs the scenario once; its 2,000 sample states are the C step's inputs. A small
C harness calls ``nlqr_quarter_car_step`` at each state in order, warm (the default of
``_init``) and cold (``state.warm = 0``: a sign solve at every sample), under

    valgrind --tool=callgrind --toggle-collect=nlqr_quarter_car_step
             --dump-after=nlqr_quarter_car_step

so that only the step's own instructions are counted, one dump per call: the mean,
median and largest count per step over the 2,000 states. The count is deterministic,
the same on every host and under any load (unlike a clock), and close to what an
in-order microcontroller core executes. ``-mavx2 -mfma`` stands in for
``-march=native``: valgrind 3.19 cannot run AVX-512.

``--worst-case`` also builds the step with ``-DNLQR_WORST_CASE``, which makes every
iteration of the step run to its compile-time cap (the sign iterations to MAX_ITER, the
Newton-Kleinman and refinement steps to theirs, the warm start rejected after its
certificate, so that the cold solve follows): the bounded worst case of one call. At the
caps every call runs the same iterations, so they are counted over the first
``--caps-samples`` (200) states.

The harness's controls are compared with the library's (warm, the loop's own states).

``--models`` adds the other benchmark models, each over 2,000 of its own library samples
(warm), to show how the count grows with the number of states n: the realistic car with
its filter (``nlqr codegen suspension``, n = 6, m = 1, p = 3; each count is one sample's
step and filter, the readings recorded from a loop of the same C code; ``suspension_held``
with the readings held over the sample, one row a sample, as an ECU reads them), the
cart-pole of
``examples/cart_pole.py`` (n = 4, m = 1; 200 Hz, 10 s from 0.5 rad) and a chain of six
masses with cubic springs, forced at both ends (n = 12, m = 2; 200 Hz, 10 s from a
displaced chain; above KRONECKER_MAX_N = 7, so Newton-Kleinman steps with sign-function
Lyapunov solves instead of chord steps, and a 24 x 24 sign iteration).

Run:  python benchmarks/bench_instructions.py [--worst-case] [--models all] [--json FILE]
      (all models, with the caps: about 30 minutes on one core)
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import importlib.util
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import sympy as sp

import nlqr
from nlqr.codegen import CStep, compile_shared, find_compiler, generate_c, rk4_readings, write_c
from nlqr.codegen._build import STRICT_FLAGS
from nlqr.experiments.suspension import output_feedback_design
from nlqr.simulation import observer_records
from nlqr.simulation._simulate import _grid

HERE = Path(__file__).resolve().parent

FLAG_SETS = {"O2": ("-O2",), "O3-avx2-fma": ("-O3", "-mavx2", "-mfma")}
"""Compiler flags compared (each with the strict warning flags, -std=c99)."""

CERTIFICATES = ("failed", "y_kept", "p", "y_factored", "sign_iteration")
"""The closed-loop certificates of the step, by kind (``state.cert_counts``)."""

HARNESS = r"""/* callgrind harness: STATES SAMPLES WARM U_OUT */
#include <stdio.h>
#include <stdlib.h>

#include "@PREFIX@.h"

int main(int argc, char **argv)
{
    static @PREFIX@_state state;
    @PREFIX@_diag diag;
    long samples, s;
    double *xs, *us;
    FILE *f;
    int fallbacks = 0;
    if (argc != 5) {
        fprintf(stderr, "usage: %s STATES SAMPLES WARM U_OUT\n", argv[0]);
        return 2;
    }
    samples = atol(argv[2]);
    xs = malloc(sizeof(double) * (size_t)(samples * @UPPER@_N));
    us = malloc(sizeof(double) * (size_t)(samples * @UPPER@_M));
    f = fopen(argv[1], "rb");
    if (xs == NULL || us == NULL || f == NULL
        || fread(xs, sizeof(double), (size_t)(samples * @UPPER@_N), f)
               != (size_t)(samples * @UPPER@_N)) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    fclose(f);
    @PREFIX@_init(&state);
    state.warm = atoi(argv[3]);
    for (s = 0; s < samples; ++s) {
        @PREFIX@_step(&state, xs + s * @UPPER@_N, us + s * @UPPER@_M, &diag);
        fallbacks += diag.fallback;
    }
    f = fopen(argv[4], "wb");
    if (f == NULL) {
        return 1;
    }
    fwrite(us, sizeof(double), (size_t)(samples * @UPPER@_M), f);
    fclose(f);
    printf("%d %d %d %d %d %d\n", fallbacks, state.cert_counts[0], state.cert_counts[1],
           state.cert_counts[2], state.cert_counts[3], state.cert_counts[4]);
    return 0;
}
"""


FILTER_HARNESS = r"""/* callgrind harness with the filter: READINGS SAMPLES WARM U_OUT */
#include <stdio.h>
#include <stdlib.h>

#include "@PREFIX@.h"

#define Y_ (@UPPER@_READINGS * @UPPER@_P)

int main(int argc, char **argv)
{
    static @PREFIX@_state state;
    @PREFIX@_diag diag;
    long samples, s;
    double *ys, *us;
    FILE *f;
    int fallbacks = 0;
    if (argc != 5) {
        fprintf(stderr, "usage: %s READINGS SAMPLES WARM U_OUT\n", argv[0]);
        return 2;
    }
    samples = atol(argv[2]);
    ys = malloc(sizeof(double) * (size_t)(samples * Y_));
    us = malloc(sizeof(double) * (size_t)(samples * @UPPER@_M));
    f = fopen(argv[1], "rb");
    if (ys == NULL || us == NULL || f == NULL
        || fread(ys, sizeof(double), (size_t)(samples * Y_), f) != (size_t)(samples * Y_)) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    fclose(f);
    @PREFIX@_init(&state);
    state.warm = atoi(argv[3]);
    for (s = 0; s < samples; ++s) { /* the step at the estimate, then the filter */
        @PREFIX@_step(&state, state.xhat, us + s * @UPPER@_M, &diag);
        fallbacks += diag.fallback;
        @PREFIX@_observe(&state, us + s * @UPPER@_M, ys + s * Y_, &diag);
        fallbacks += diag.fallback;
    }
    f = fopen(argv[4], "wb");
    if (f == NULL) {
        return 1;
    }
    fwrite(us, sizeof(double), (size_t)(samples * @UPPER@_M), f);
    fclose(f);
    printf("%d %d %d %d %d %d\n", fallbacks, state.cert_counts[0], state.cert_counts[1],
           state.cert_counts[2], state.cert_counts[3], state.cert_counts[4]);
    return 0;
}
"""
"""The harness of a step with its filter: the readings at the plant's RK4 stages, recorded
from a loop of the same C code (``nlqr.codegen.rk4_readings``), replayed in order; one
count per sample is the step's and the filter's instructions together."""


def _build(code, tmp: Path, cc: str, flags: tuple[str, ...], defines: tuple[str, ...]) -> Path:
    write_c(code, tmp)
    harness = FILTER_HARNESS if code.n_sensors else HARNESS
    src = harness.replace("@PREFIX@", code.prefix).replace("@UPPER@", code.prefix.upper())
    (tmp / "harness.c").write_text(src)
    tag = "_".join(f.strip("-") for f in (*flags, *defines)).replace("=", "")
    exe = tmp / f"harness_{tag}"
    cmd = [cc, *STRICT_FLAGS, *flags, *defines, "-I", str(tmp), str(tmp / "harness.c"),
           str(tmp / f"{code.prefix}.c"), "-o", str(exe), "-lm"]  # fmt: skip
    subprocess.run(cmd, check=True)
    return exe


def _count(exe: Path, tmp: Path, prefix: str, samples: int, warm: int, *, filt: bool = False):
    """Instructions of each call of the step (samples,), the controls, the fallbacks.

    With ``filt``, of each sample's step and filter (one dump after the filter)."""
    out_dir = tmp / f"cg_{exe.name}_{warm}"
    out_dir.mkdir()
    ufile = tmp / "u.bin"
    last = f"{prefix}_observe" if filt else f"{prefix}_step"
    collect = [f"--toggle-collect={prefix}_step"]
    collect += [f"--toggle-collect={prefix}_observe"] if filt else []
    proc = subprocess.run(
        ["valgrind", "--tool=callgrind", *collect,
         f"--dump-after={last}", "--dump-line=no", "--compress-strings=no",
         f"--callgrind-out-file={out_dir}/cg.out", str(exe), str(tmp / "states.bin"),
         str(samples), str(warm), str(ufile)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    counts = []
    for path in out_dir.iterdir():
        match = re.fullmatch(r"cg\.out\.(\d+)", path.name)
        if match is None:
            continue  # the final dump at exit (nothing collected after the last call)
        text = path.read_text()
        total = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.M)
        counts.append((int(match.group(1)), int(total.group(1)) if total else 0))
    counts.sort()
    ir = np.array([c for _, c in counts], dtype=np.int64)
    if ir.size != samples:
        raise RuntimeError(f"expected {samples} dumps, found {ir.size}")
    fallbacks, *certificates = (int(v) for v in proc.stdout.split())
    return ir, np.fromfile(ufile), fallbacks, certificates


def _samples(plant, cost, name, road=None, **run):  # type: ignore[no-untyped-def]
    """The model's code, its library loop's 2,000 sample states and controls (warm)."""
    ref = nlqr.simulate(plant, nlqr.SDREController(plant, cost), road, engine="compiled", **run)
    xs = np.ascontiguousarray(ref.x[::10][:2000])
    return generate_c(cost, name=name), xs, np.ascontiguousarray(ref.u[::10][: xs.shape[0]])


def scenario() -> tuple[object, np.ndarray, np.ndarray]:
    """The quarter car's code, the library's 2,000 sample states and its controls."""
    car = nlqr.QuarterCar()
    code, xs, u = _samples(car, nlqr.sdw_cost(car), "quarter_car", nlqr.Bump(a=0.055),
                           t_final=2.0)  # fmt: skip
    return code, xs, u[:, 0]


def cart_pole_scenario() -> tuple[object, np.ndarray, np.ndarray]:
    """The cart-pole of examples/cart_pole.py balanced from 0.5 rad (200 Hz, 10 s)."""
    spec = importlib.util.spec_from_file_location(
        "cart_pole", HERE.parent / "examples/cart_pole.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["cart_pole"] = mod
    spec.loader.exec_module(mod)
    code, xs, u = _samples(mod.make_plant(), mod.make_cost(), "cart_pole", t_final=10.0,
                           control_rate=200.0, x0=[0.0, 0.0, 0.5, 0.0])  # fmt: skip
    return code, xs, u[:, 0]


CHAIN_MASSES = 6
"""Masses of the chain model (n = 12 states)."""


@functools.cache
def chain_plant() -> nlqr.SymbolicPlant:
    """Six 1 kg masses in a row, neighbours (and the ends to walls) joined by springs
    k (x + x^3) N/m and dampers c N s/m; forces on the first and the last mass."""
    pos = sp.symbols(f"x0:{CHAIN_MASSES}")
    vel = sp.symbols(f"v0:{CHAIN_MASSES}")
    f_in = sp.symbols("F0 F1")
    k, c = sp.symbols("k c", positive=True)
    ext = [0, *pos, 0]
    vext = [0, *vel, 0]
    acc = []
    for i in range(CHAIN_MASSES):
        left, right = ext[i + 1] - ext[i], ext[i + 2] - ext[i + 1]
        dv_left, dv_right = vext[i + 1] - vext[i], vext[i + 2] - vext[i + 1]
        force = k * (right + right**3 - left - left**3) + c * (dv_right - dv_left)
        force += f_in[0] if i == 0 else 0
        force += f_in[1] if i == CHAIN_MASSES - 1 else 0
        acc.append(force)
    states = [s_ for pair in zip(pos, vel, strict=True) for s_ in pair]
    f = [e for pair in zip(vel, acc, strict=True) for e in pair]
    return nlqr.SymbolicPlant(
        states=states, inputs=list(f_in), f=f, params={k: 4.0, c: 0.2}, name="chain12"
    )


def chain_scenario() -> tuple[object, np.ndarray, np.ndarray]:
    """The chain from a displaced start (masses at 0.3, -0.2, ... m), 200 Hz, 10 s."""
    plant = chain_plant()
    pos = [plant.states[2 * i] for i in range(CHAIN_MASSES)]
    cost = nlqr.SymbolicCost(plant, outputs={"pos": pos, "force": list(plant.inputs)},
                             weights={"pos": 10.0, "force": 0.1}, name="chain12_cost")  # fmt: skip
    x0 = np.zeros(2 * CHAIN_MASSES)
    x0[0::2] = [0.3, -0.2, 0.25, -0.15, 0.2, -0.1]
    return _samples(plant, cost, "chain12", t_final=10.0, control_rate=200.0, x0=x0)


def suspension_scenario(readings: str = "stages") -> tuple[object, np.ndarray, np.ndarray]:
    """The realistic car with its filter (``nlqr codegen suspension``: SDW with road
    holding, the limited actuator, the SDRE filter on a body and a wheel accelerometer
    and a deflection sensor) over the 5.5 cm bump, 1 kHz, 2 s. The readings come from a
    loop of the C code itself (the plant integrated as the compiled loop does, the noise
    the library's run draws); the controls are compared with the library's run. With
    ``readings="held"`` the filter reads the sensors once a sample, at its start, as an
    ECU does (``Observer(readings="held")``), and takes that one row."""
    design = output_feedback_design(feedback="observer", seed=3)
    car, cost = design.car, design.cost
    observer = dataclasses.replace(design.observer, readings=readings)
    rate, substeps, t_final = design.control_rate, design.substeps, 2.0
    road = car.road_input(nlqr.Bump(a=0.055))
    code = generate_c(cost, name="suspension", observer=observer, control_rate=rate,
                      substeps=substeps)  # fmt: skip
    ref = nlqr.simulate(car, nlqr.SDREController(car, cost, observer=observer), road,
                        t_final=t_final, control_rate=rate, substeps=substeps,
                        on_fallback="ignore", engine="compiled")  # fmt: skip
    kp = car.kernel_plant()
    x, samples, _, h, wh = _grid(kp, road, t_final, rate, substeps, None)
    noise = observer_records(observer, kp, samples, rate, substeps)[0].noise
    with tempfile.TemporaryDirectory() as tmp_name:
        step = CStep(code, compile_shared(code, Path(tmp_name)))
        ys = np.zeros((samples, 4 * substeps, observer.p))
        for s in range(samples):
            u, _ = step(step.xhat)
            for jj in range(substeps):
                j = s * substeps + jj
                x, ys[s, 4 * jj : 4 * jj + 4] = rk4_readings(
                    kp, observer, x, u, j * h, h, wh[2 * j : 2 * j + 3], noise[s]
                )
            step.observe(u, ys[s, :1] if readings == "held" else ys[s])
    if readings == "held":  # the sample instant's reading: stage 0 of the first step
        ys = ys[:, :1]
    return code, ys.reshape(samples, -1), np.ascontiguousarray(ref.u[::substeps][:samples])


SCENARIOS = {
    "quarter_car": scenario,
    "suspension": suspension_scenario,
    "suspension_held": functools.partial(suspension_scenario, readings="held"),
    "cart_pole": cart_pole_scenario,
    "chain12": chain_scenario,
}
"""The models of ``--models``, by name."""


def _model_rows(name, code, xs, u_lib, cc, variants, tmp, caps_samples):  # type: ignore[no-untyped-def]
    """Count one model at every flag set, case and mode; print and return the rows.

    At the caps every call runs the same iterations, so the first ``caps_samples``
    states stand for all (callgrind runs some 50 times slower than the step)."""
    rows = {}
    (tmp / "states.bin").write_bytes(np.ascontiguousarray(xs).tobytes())
    n = code.n_states
    for key, flags in FLAG_SETS.items():
        for defines, case in variants:
            exe = _build(code, tmp, cc, flags, defines)
            samples = xs.shape[0] if case == "typical" else min(caps_samples, xs.shape[0])
            for warm, mode in ((1, "warm"), (0, "cold")):
                ir, u_c, fallbacks, certs = _count(
                    exe, tmp, code.prefix, samples, warm, filt=bool(code.n_sensors)
                )
                u_ref = u_lib[:samples].ravel()
                diff = float(np.max(np.abs(u_c - u_ref))) if warm else float("nan")
                row = {
                    "n": n,
                    "samples": samples,
                    "mean": float(ir.mean()),
                    "p50": float(np.median(ir)),
                    "max": int(ir.max()),
                    "argmax": int(ir.argmax()),
                    "fallbacks": fallbacks,
                    "certificates": dict(zip(CERTIFICATES, certs, strict=True)),
                    "u_max_abs_diff_vs_library": diff,
                }
                rows[f"{name}/{key}/{mode}/{case}"] = row
                print(f"{name:<12}{n:>3} {key:<14}{mode:<6}{case:<9}{row['mean']:>9.0f}"
                      f"{row['p50']:>9.0f}{row['max']:>9d}{fallbacks:>11d}{diff:>11.1e}  {certs}",
                      flush=True)  # fmt: skip
    return rows


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worst-case", action="store_true", help="also at the iteration caps")
    ap.add_argument("--samples", type=int, default=2000, help="states replayed (<= 2000)")
    ap.add_argument(
        "--caps-samples", type=int, default=200, help="states replayed at the caps"
    )  # fmt: skip
    ap.add_argument("--json", type=Path, default=None, help="write the table here")
    ap.add_argument(
        "--states", type=Path, default=None,
        help="an .npz of the library's quarter-car states and controls: read when it "
             "exists, else written",
    )  # fmt: skip
    ap.add_argument(
        "--models", default="quarter_car",
        help=f"comma-separated models, or all: {', '.join(SCENARIOS)}",
    )  # fmt: skip
    args = ap.parse_args(argv)
    names = list(SCENARIOS) if args.models == "all" else args.models.split(",")
    unknown = sorted(set(names) - set(SCENARIOS))
    if unknown:
        sys.exit(f"bench_instructions: --models: expected names from {list(SCENARIOS)}, "
                 f"found {unknown}")  # fmt: skip
    cc = find_compiler()
    if cc is None:
        sys.exit("bench_instructions: no C compiler (set CC or install gcc)")
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    out: dict = {"compiler": version.splitlines()[0], "rows": {}}
    variants = [((), "typical")] + ([(("-DNLQR_WORST_CASE",), "caps")] if args.worst_case else [])
    print(f"{'model':<12}{'n':>3} {'flags':<14}{'mode':<6}{'case':<9}{'mean':>9}{'p50':>9}"
          f"{'max':>9}{'fallbacks':>11}{'|u - lib|':>11}  certificates {CERTIFICATES}")  # fmt: skip
    for name in names:
        if name == "quarter_car" and args.states is not None and args.states.exists():
            code = generate_c(nlqr.sdw_cost(nlqr.QuarterCar()), name="quarter_car")
            with np.load(args.states) as data:
                xs, u_lib = data["x"], data["u"]
        else:
            code, xs, u_lib = SCENARIOS[name]()
            if name == "quarter_car" and args.states is not None:
                np.savez(args.states, x=xs, u=u_lib)
        xs, u_lib = xs[: args.samples], u_lib[: args.samples]
        with tempfile.TemporaryDirectory() as tmp_name:
            out["rows"].update(
                _model_rows(name, code, xs, u_lib, cc, variants, Path(tmp_name), args.caps_samples)
            )
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
        print(f"wrote {args.json}")
    return out


if __name__ == "__main__":
    main()
