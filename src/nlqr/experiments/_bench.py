"""``nlqr bench``: real-time figures of the SDRE loop, side by side with scipy and python-control.

The scenario is the seed's SDW quarter car at 1 kHz over the 11 cm bump (a = 0.055 m),
2 s, RK4 at 0.1 ms. Measured in one run:

* the compiled loop with per-sample timing over several timed runs: the SDRE step
  (matrices + CARE + gain) p50 in us of the best run (lowest median; every run's
  median is reported too, as this shared machine's speed varies from run to run), p99
  and max over the samples of all runs, deadline misses against 1 ms and 100 us in the
  worst run, and the iterations;
* the compiled loop's whole-simulation wall time (untimed, best of several), with its
  default warm start and with cold sign solves at every sample;
* the same loop in Python with ``scipy.linalg.solve_continuous_are`` and with
  python-control's ``care`` (slycot) as the CARE solver, and with nlqr's sign method,
  each the best of several runs too;
* the first-call time of the compiled loop in this process (compile, or load from
  numba's on-disk cache) on its own;
* the CW step p50 (best of the timed runs) with the sampled-data design, with it and
  :data:`PREVIEW_S` of road preview, the same two re-frozen half a hold ahead
  (``design="sampled-midpoint"``), and the design of the model averaged over the hold
  (``design="sampled-trapezoid"``);
* output feedback: the realistic car (3.5 kN, 1/30 s lag, unilateral tyre) with the
  study's SDW + road holding and the SDRE Kalman-Bucy filter on its three noisy sensors
  (``nlqr suspension``'s ``feedback = observer``), over the same bump: in the same
  timed run, the control step alone (matrices + CARE + gain) and the observer step
  (the dual CARE at the estimate and the filter's integration over the sample, all
  its RK4 stages), and their ratio (control + observer) / control at the median.
"""

from __future__ import annotations

import platform
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy
import scipy.linalg

from ..controllers import ConstraintLayer, PassiveController, SDREController
from ..exceptions import InputError
from ..plants import QuarterCar, car_bounds, cw_cost, sdw_cost
from ..roads import Bump
from ..simulation import closed_loop, simulate

__all__ = ["BenchSettings", "bench_stages", "machine_description", "run_bench"]

PREVIEW_S = 0.2
"""Road preview of the timed preview run (sampled-data design), s (issue 12 asks 100-200 ms)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class BenchSettings:
    """Settings of :func:`run_bench`.

    Parameters
    ----------
    duration : float
        Simulated time, s (default 2, the seed's figures).
    a : float
        Bump half-height, m (default 0.055).
    repeats : int
        Repeats of the timed and of the untimed compiled run (>= 1).
    python_loops : bool
        Also time the Python loop with scipy, python-control and nlqr as CARE solver.
    python_repeats : int
        Repeats of each Python loop (>= 1); the best is reported.
    nmpc : bool
        Also time the NMPC baseline of ``nlqr audit`` (CasADi + IPOPT at every sample,
        100 ms horizon, the true road ahead, CW cost) over the first
        min(``duration``, 0.2) s, beside SDRE with the same preview.
    """

    duration: float = 2.0
    a: float = 0.055
    repeats: int = 5
    python_loops: bool = True
    python_repeats: int = 3
    nmpc: bool = True

    def __post_init__(self) -> None:
        if not (self.duration > 0):
            raise InputError(f"duration: expected > 0 s, found {self.duration!r}")
        for name in ("repeats", "python_repeats"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(f"{name}: expected a positive integer, found {value!r}")


def machine_description() -> str:
    """CPU model, core count and library versions of this machine."""
    import os

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import numba

    return (
        f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}, numba {numba.__version__}"
    )


class _CareController(SDREController):
    """SDREController with an arbitrary CARE function ``care(A, B, Q, R, N) -> P``.

    A solver that raises at a sample falls back to the last good gain, as
    :class:`SDREController` does, and the sample is counted as a fallback.
    """

    __slots__ = ("_care",)

    def __init__(self, plant: Any, cost: Any, care: Callable[..., np.ndarray]) -> None:
        super().__init__(plant, cost)
        self._care = care

    def gain(self, x: np.ndarray) -> tuple[np.ndarray, int, float, bool]:
        A = self.plant.A(x)
        B = self.plant.B(x)
        Q, N, R = self.cost.matrices(x, A, B)
        try:
            P = self._care(A, B, Q, R, N)
        except Exception:  # noqa: BLE001 - any solver failure is a fallback here
            last = self._last_k if self._last_k is not None else np.zeros((B.shape[1], A.shape[0]))
            return last, 0, np.nan, True
        self._last_k = np.linalg.solve(R, B.T @ P + N.T)
        return self._last_k, 0, np.nan, False


def _nmpc_figures(car: QuarterCar, road: Bump, duration: float) -> dict[str, Any]:
    """Per-sample solve time of the audit's NMPC with road preview over ``duration`` s."""
    from ..model.casadi import casadi_model
    from ..studies.audit import HoldGrid, origin_P
    from .audit import AuditConfig, make_cost, run_nmpc

    config = AuditConfig(car=car)
    cost = make_cost("cw", config)
    horizon = 100  # samples: 100 ms at 1 kHz, the audit's horizon
    grid = HoldGrid(1000.0, 10, max(1, int(round(duration * 1000.0))))
    sdre = simulate(car, SDREController(car, cost), road, t_final=duration)
    passive = simulate(car, PassiveController(car.n_inputs), road, t_final=duration, cost=cost)
    scales = (
        np.maximum(np.max(np.abs(passive.x), axis=0), 1e-9),
        np.array([max(float(np.max(np.abs(sdre.u))), 1.0)]),
    )
    run = run_nmpc(
        casadi_model(cost), grid, road.height, variant="preview", horizon=horizon,
        terminal_P=origin_P(cost), scales=scales, J_scale=sdre.J * horizon / grid.intervals,
    )  # fmt: skip
    return {
        "nmpc_samples": grid.intervals,
        "nmpc_horizon_s": horizon / 1000.0,
        "nmpc_step_ms_p50": 1e3 * float(np.median(run.solve_time)),
        "nmpc_step_ms_max": 1e3 * float(np.max(run.solve_time)),
        "nmpc_failures": run.failures,
    }


def _wall(fn: Callable[[], object], repeats: int, progress: Callable[[str], None]) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        progress("untimed runs")
    return best


def bench_stages(settings: BenchSettings) -> int:
    """How many times :func:`run_bench` calls its ``progress`` callback."""
    loops = 3 * settings.python_repeats if settings.python_loops else 0
    return 2 + 9 * settings.repeats + loops + int(settings.nmpc)


def _observer_figures(
    duration: float, a: float, repeats: int, progress: Callable[[str], None]
) -> dict[str, Any]:
    """Control step and observer step of the same timed runs (see the module notes)."""
    from .suspension import build_case, case_defaults, suspension_observer

    case = case_defaults()
    case.update(road="bump", a=a, duration=duration, actuator="limited", controller="sdw_rh",
                feedback="observer", control_rate=1000.0, substeps=10)  # fmt: skip
    car, cost, road = build_case(case)
    observer = suspension_observer(car, case, gain="sdre", seed=0)
    w = car.road_input(road)
    simulate(car, SDREController(car, cost, observer=observer), w, t_final=0.01)  # kernels, once
    runs = []
    for _ in range(repeats):
        res = simulate(
            car,
            SDREController(car, cost, observer=observer),
            w,
            t_final=duration,
            timed=True,
            on_fallback="ignore",
        )
        control = res.diagnostics["solve_time"] * 1e6
        obs = res.diagnostics["observer_time"] * 1e6
        runs.append((float(np.median(control)), float(np.median(obs)),
                     float(np.median(control + obs)),
                     float(np.mean(res.diagnostics["observer_fallback"]))))  # fmt: skip
        progress("observer runs")
    best = min(runs, key=lambda r: r[2])
    return {
        "observer_scenario": "realistic car (3.5 kN, 1/30 s lag, unilateral tyre), SDW + road "
        "holding, SDRE filter on body and wheel accelerometers and a deflection sensor",
        "observer_control_step_us_p50": best[0],
        "observer_step_us_p50": best[1],
        "observer_total_step_us_p50": best[2],
        "observer_step_ratio": best[2] / best[0],
        "observer_step_ratio_all_runs": [r[2] / r[0] for r in runs],
        "observer_dual_fallbacks": best[3],
    }


def _constrained_figures(
    duration: float, a: float, repeats: int, progress: Callable[[str], None]
) -> dict[str, Any]:
    """The constraint layer's step against the same controller's without it, alternating
    in one run: the realistic car, SDW with the travel bound and road preview
    (docs/bounds.md)."""
    car = QuarterCar(f_max=3500.0, actuator_tau=1 / 30, unilateral_tyre=True)
    cost = sdw_cost(car, bounds=car_bounds(car))
    road = Bump(a=a)
    best = [np.inf, np.inf]
    infeasible = 0
    for _ in range(repeats):
        for i, layer in enumerate((None, ConstraintLayer())):
            ctl = SDREController(car, cost, preview=PREVIEW_S, constraints=layer)
            res = simulate(car, ctl, road, t_final=duration, timed=True)
            best[i] = min(best[i], float(np.median(res.diagnostics["solve_time"])) * 1e6)
            infeasible = res.infeasible_samples if layer is not None else infeasible
        progress("constrained runs")
    return {
        "unconstrained_real_step_us_p50": best[0],
        "constrained_step_us_p50": best[1],
        "constrained_step_ratio": best[1] / best[0],
        "constrained_infeasible_samples": infeasible,
    }


def _no_progress(stage: str) -> None:
    pass


def run_bench(
    settings: BenchSettings | None = None, *, progress: Callable[[str], None] = _no_progress
) -> dict[str, Any]:
    """Run the benchmark; returns a flat dict of figures (times in s or us as named).

    ``progress(stage)`` is called after each stage (:func:`bench_stages` times at most).
    """
    s = BenchSettings() if settings is None else settings
    car = QuarterCar()
    road = Bump(a=s.a)
    cost = sdw_cost(car)
    t0 = time.perf_counter()
    simulate(car, SDREController(car, cost), road, t_final=0.01)
    compile_s = time.perf_counter() - t0
    cache_hit = bool(closed_loop.stats.cache_hits)
    progress("compiled loop: first call")
    t0 = time.perf_counter()
    simulate(car, SDREController(car, cost), road, t_final=0.01, timed=True)
    compile_timed_s = time.perf_counter() - t0
    progress("timed loop: first call")

    def timed_run() -> Any:
        result = simulate(car, SDREController(car, cost), road, t_final=s.duration, timed=True)
        progress("timed runs")
        return result

    runs = [timed_run() for _ in range(s.repeats)]
    steps_us = [r.diagnostics["solve_time"] * 1e6 for r in runs]
    medians = [float(np.median(st)) for st in steps_us]
    timed = runs[int(np.argmin(medians))]
    pooled = np.concatenate(steps_us)
    iters = timed.diagnostics["iterations"]
    sim_wall = _wall(
        lambda: simulate(car, SDREController(car, cost), road, t_final=s.duration),
        s.repeats,
        progress,
    )
    sim_wall_cold = _wall(
        lambda: simulate(
            car, SDREController(car, cost, warm_start=False), road, t_final=s.duration
        ),
        s.repeats,
        progress,
    )
    out: dict[str, Any] = {
        "machine": machine_description(),
        "scenario": f"SDW quarter car, 1 kHz, bump a = {s.a} m, {s.duration} s, RK4 0.1 ms",
        "samples": int(steps_us[0].size),
        "timed_runs": len(runs),
        "sdre_step_us_p50": min(medians),
        "sdre_step_us_p99": float(np.percentile(pooled, 99)),
        "sdre_step_us_max": float(pooled.max()),
        "sdre_step_us_p50_all_runs": medians,
        "iterations_p50": float(np.percentile(iters, 50)),
        "iterations_max": int(iters.max()),
        "deadline_misses_1ms": max(int(np.count_nonzero(st > 1000.0)) for st in steps_us),
        "deadline_misses_100us": max(int(np.count_nonzero(st > 100.0)) for st in steps_us),
        "fallbacks": timed.fallbacks,
        "sim_wall_s": sim_wall,
        "sim_wall_cold_s": sim_wall_cold,
        "compile_s": compile_s,
        "compile_timed_s": compile_timed_s,
        "compile_cache_hit": cache_hit,
    }
    # the options of the loop: the sampled-data designs and road preview (CW, as issue 12)
    cw = cw_cost(car)
    for key, options in (
        ("sampled", {"design": "sampled"}),
        ("preview", {"design": "sampled", "preview": PREVIEW_S}),
        ("midpoint", {"design": "sampled-midpoint"}),
        ("midpoint_preview", {"design": "sampled-midpoint", "preview": PREVIEW_S}),
        ("trapezoid", {"design": "sampled-trapezoid"}),
    ):
        step_runs = []
        for _ in range(s.repeats):
            res = simulate(
                car, SDREController(car, cw, **options), road, t_final=s.duration, timed=True
            )  # type: ignore[arg-type]
            step_runs.append(float(np.median(res.diagnostics["solve_time"])) * 1e6)
            progress(f"{key} runs")
        out[f"{key}_step_us_p50"] = min(step_runs)
        out[f"{key}_fallbacks"] = res.fallbacks
    out["preview_s"] = PREVIEW_S
    out.update(_constrained_figures(s.duration, s.a, s.repeats, progress))
    out.update(_observer_figures(s.duration, s.a, s.repeats, progress))
    if s.nmpc:
        out.update(_nmpc_figures(car, road, min(s.duration, 0.2)))
        out["nmpc_over_sdre_preview_step"] = (
            1e3 * out["nmpc_step_ms_p50"] / out["preview_step_us_p50"]
        )
        progress("NMPC")
    if s.python_loops:
        cost = sdw_cost()
        solvers: dict[str, Callable[..., np.ndarray]] = {
            "scipy": lambda A, B, Q, R, N: scipy.linalg.solve_continuous_are(A, B, Q, R, s=N),
        }
        try:
            import control

            solvers["control"] = lambda A, B, Q, R, N: np.asarray(
                control.care(A, B, 0.5 * (Q + Q.T), R, N)[0]
            )
        except ImportError:  # pragma: no cover - optional
            pass
        loops: dict[str, SDREController] = {
            "nlqr_python": SDREController(car, cost, warm_start=False)
        }
        loops.update({k: _CareController(car, cost, f) for k, f in solvers.items()})
        for key, ctrl in loops.items():
            wall = np.inf
            for _ in range(s.python_repeats):
                with warnings.catch_warnings(record=True) as caught:
                    # slycot warns of inaccuracy where the SDW weight is huge; count, go on
                    warnings.simplefilter("always")
                    t0 = time.perf_counter()
                    res = simulate(
                        car, ctrl, road, t_final=s.duration, on_fallback="ignore", engine="python"
                    )
                    wall = min(wall, time.perf_counter() - t0)
                progress(f"Python loop, {key}")
            out[f"{key}_loop_wall_s"] = wall
            out[f"{key}_loop_warnings"] = len(caught)
            out[f"{key}_loop_fallbacks"] = res.fallbacks
            out[f"{key}_loop_max_state_diff"] = float(np.max(np.abs(res.x - timed.x)))
            out[f"speedup_vs_{key.replace('_python', '_python_loop')}"] = wall / sim_wall
            out[f"speedup_cold_vs_{key.replace('_python', '_python_loop')}"] = wall / sim_wall_cold
    else:
        out["speedup_vs_scipy"] = None  # not measured
    return out
