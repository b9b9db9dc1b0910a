"""Hard limits on the realistic quarter car: the constraint layer against the constrained
optimum, over the 11 cm bump (issue 27's study).

Run ``python examples/hard_limits.py [OUT_DIR]``: it writes ``hard_limits.csv``,
``hard_limits.md`` (the table) and ``hard_limits.png`` (rattlespace with its bound, body
acceleration, tyre load and force of the unconstrained SDW, the constrained SDRE with and
without preview, the constrained NMPC with and without preview and the constrained
optimum). About six minutes, most of it IPOPT (each constrained NMPC solves a 150-sample
horizon at every sample).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import nlqr
from nlqr.metrics import iso2631_weighted_rms, tyre_load_metrics
from nlqr.plants import car_bounds, cw_cost, sdw_cost
from nlqr.studies.audit import ConstrainedSettings, constrained_optimum

CAR = nlqr.QuarterCar(f_max=3500.0, actuator_tau=1 / 30, unilateral_tyre=True)
BUMP = nlqr.Bump(a=0.055)
T_FINAL = 1.0
K2 = CAR.kernel_plant().params["k2"]  # N/m, the tyre's stiffness


def _tyre(res: nlqr.SimulationResult) -> tuple[float, float]:
    """The largest loss of tyre load over the static load (> 1: the wheel is off the
    road) and the time off the road, s (nlqr.metrics.tyre_load_metrics)."""
    deflection = res.outputs["tyre_deflection"]
    static = CAR.static_tyre_load
    off = tyre_load_metrics(deflection, K2, static, res.dt)["time_off_road"]
    return float(np.max(K2 * deflection / static)), off


def _row(name: str, res: nlqr.SimulationResult, bounds: dict) -> dict[str, float | str]:
    out = res.outputs
    load, off = _tyre(res)
    times = res.diagnostics.get("solve_time", np.array([np.nan]))
    return {
        "controller": name,
        "largest abs rattlespace (mm)": 1e3 * float(np.max(np.abs(out["rattlespace"]))),
        "travel violation (mm)": 1e3 * res.bound_violations.get("rattlespace", np.nan),
        "largest tyre-load ratio": load,
        "time off the road (s)": off,
        "peak abs body acceleration (m/s^2)": float(np.max(np.abs(out["body_acceleration"]))),
        "peak abs force (N)": float(np.max(np.abs(out["actuator_force"]))),
        "infeasible samples": res.infeasible_samples,
        "samples changed": int(np.count_nonzero(res.diagnostics.get("constraint_blend", []))),
        "step p50 (us)": 1e6 * float(np.nanmedian(times)) if np.any(np.isfinite(times)) else np.nan,
        "bounds": ", ".join(bounds),
    }


def main(out_dir: Path, *, nmpc_horizon: int = 150) -> pd.DataFrame:
    out_dir.mkdir(parents=True, exist_ok=True)
    travel = car_bounds(CAR)
    cost = sdw_cost(CAR, bounds=travel)
    both = sdw_cost(CAR, bounds=car_bounds(CAR, tyre_load=1.0))
    runs: dict[str, tuple[nlqr.SimulationResult, dict]] = {}

    def run(name: str, c: nlqr.SymbolicCost, preview: float | None,
            layer: nlqr.ConstraintLayer | None) -> None:  # fmt: skip
        ctl = nlqr.SDREController(CAR, c, preview=preview, constraints=layer)
        runs[name] = (nlqr.simulate(CAR, ctl, BUMP, t_final=T_FINAL, timed=True), c.bounds)

    layer = nlqr.ConstraintLayer()
    for _ in range(2):  # the second pass is the one timed, alternating with and without
        run("SDW", cost, None, None)
        run("SDW + layer", cost, None, layer)
        run("SDW, 200 ms preview", cost, 0.2, None)
        run("SDW + layer, 200 ms preview", cost, 0.2, layer)
    run(
        "SDW + layer, extrapolated road",
        cost,
        None,
        nlqr.ConstraintLayer(disturbance="extrapolated"),
    )
    run(
        "SDW + layer, preview, travel first",
        both,
        0.2,
        nlqr.ConstraintLayer(priority=("rattlespace", "tyre_load")),
    )
    run(
        "SDW + layer, preview, wheel first",
        both,
        0.2,
        nlqr.ConstraintLayer(priority=("tyre_load", "rattlespace")),
    )
    # the constrained optimum: the least peak body acceleration with the travel bound
    settings = ConstrainedSettings(horizon=0.3)
    opt = constrained_optimum(cw_cost(CAR, bounds=travel), np.zeros(6), CAR.road_input(BUMP),
                              settings, objective="peak", output="body_acceleration")  # fmt: skip
    replay = nlqr.simulate(CAR, opt.controller(), BUMP, t_final=0.3, engine="python",
                           cost=cost)  # fmt: skip
    layered = runs["SDW + layer, 200 ms preview"][0]
    nmpc, nmpc_time = _constrained_nmpc(cost, layered, nmpc_horizon, "preview")
    held, held_time = _constrained_nmpc(cost, layered, nmpc_horizon, "held")
    rows = [_row(name, res, b) for name, (res, b) in runs.items()]
    rows.append(_row(f"constrained NMPC, {nmpc_horizon} ms preview (IPOPT)", nmpc, travel))
    rows[-1]["step p50 (us)"] = 1e6 * nmpc_time
    rows.append(_row(f"constrained NMPC, no preview, {nmpc_horizon} ms horizon (IPOPT)", held,
                     travel))  # fmt: skip
    rows[-1]["step p50 (us)"] = 1e6 * held_time
    rows.append(_row("constrained optimum (least peak, 0.3 s)", replay, travel))
    table = pd.DataFrame(rows)
    best = opt.value
    table["peak / optimum's"] = table["peak abs body acceleration (m/s^2)"] / best
    table.to_csv(out_dir / "hard_limits.csv", index=False)
    (out_dir / "hard_limits.md").write_text(table.to_markdown(index=False, floatfmt=".3g"))
    _figure(runs, {"preview": nmpc, "no preview": held}, replay, out_dir / "hard_limits.png")
    return table


def _constrained_nmpc(
    cost: nlqr.SymbolicCost, layered: nlqr.SimulationResult, horizon: int, variant: str
) -> tuple[nlqr.SimulationResult, float]:
    """The audit's NMPC with the cost's bounds as path constraints over a horizon of
    ``horizon`` samples (CasADi + IPOPT at every sample), replayed through simulate; and
    its step p50 (s). ``variant``: ``"preview"``, the road known over the horizon;
    ``"held"``, no preview: the road's current height and rate held over it."""
    from nlqr.experiments.audit import run_nmpc
    from nlqr.model.casadi import casadi_model
    from nlqr.studies.audit import HeldInputs, HoldGrid, origin_P

    grid = HoldGrid(1000.0, 10, int(round(T_FINAL * 1000.0)))
    passive = nlqr.simulate(CAR, nlqr.PassiveController(1), BUMP, t_final=T_FINAL, cost=cost)
    scales = (np.maximum(np.max(np.abs(passive.x), axis=0), 1e-9), np.array([CAR.f_max]))
    run = run_nmpc(casadi_model(cost), grid, CAR.road_input(BUMP), variant=variant,
                   horizon=horizon, terminal_P=origin_P(cost), scales=scales,
                   J_scale=layered.J * horizon / grid.intervals, bounded=True)  # fmt: skip
    replay = nlqr.simulate(CAR, HeldInputs(run.u, 1000.0), BUMP, t_final=T_FINAL,
                           engine="python", cost=cost)  # fmt: skip
    return replay, float(np.median(run.solve_time))


def iso_rows(out_dir: Path, duration: float = 6.0) -> pd.DataFrame:
    """ISO 8608 classes A-D at 10, 20 and 30 m/s, the SDW cost with the travel bound,
    no preview: SDW against SDW with the layer (``iso_roads.csv``)."""
    cost = sdw_cost(CAR, bounds=car_bounds(CAR))
    rows = []
    for road_class in "ABCD":
        for speed in (10.0, 20.0, 30.0):
            road = nlqr.ISO8608Road(road_class=road_class, speed=speed, duration=duration, seed=1)
            row: dict[str, float | str] = {"class": road_class, "speed (m/s)": speed}
            for tag, layer in (("SDW", None), ("layer", nlqr.ConstraintLayer())):
                ctl = nlqr.SDREController(CAR, cost, constraints=layer)
                res = nlqr.simulate(CAR, ctl, road, t_final=duration)
                o = res.outputs
                row[f"{tag}: largest abs rattlespace (mm)"] = 1e3 * float(
                    np.max(np.abs(o["rattlespace"]))
                )
                row[f"{tag}: Wk comfort (m/s^2)"] = iso2631_weighted_rms(
                    o["body_acceleration"], 1.0 / res.dt
                )
                load, off = _tyre(res)
                row[f"{tag}: largest tyre-load ratio"] = load
                row[f"{tag}: time off the road (s)"] = off
                row[f"{tag}: peak abs force (N)"] = float(np.max(np.abs(o["actuator_force"])))
                if layer is not None:
                    row["layer: travel violation (mm)"] = 1e3 * res.bound_violations["rattlespace"]
                    row["layer: infeasible samples"] = res.infeasible_samples
                    row["layer: samples changed (%)"] = 100.0 * float(
                        np.mean(res.diagnostics["constraint_blend"] > 0)
                    )
            row["comfort, layer / SDW"] = (
                row["layer: Wk comfort (m/s^2)"] / row["SDW: Wk comfort (m/s^2)"]
            )
            rows.append(row)
    table = pd.DataFrame(rows)
    table.to_csv(out_dir / "iso_roads.csv", index=False)
    (out_dir / "iso_roads.md").write_text(table.to_markdown(index=False, floatfmt=".3g"))
    return table


def _figure(
    runs: dict,
    nmpc: dict[str, nlqr.SimulationResult],
    optimum: nlqr.SimulationResult,
    path: Path,
) -> None:
    shown = {
        "SDW (unconstrained)": runs["SDW"][0],
        "constrained SDRE, no preview": runs["SDW + layer"][0],
        "constrained SDRE, 200 ms preview": runs["SDW + layer, 200 ms preview"][0],
        "constrained NMPC, preview": nmpc["preview"],
        "constrained NMPC, no preview": nmpc["no preview"],
        "constrained optimum": optimum,
    }
    styles = ["-", "--", "-", "-.", (0, (3, 1, 1, 1, 1, 1)), ":"]
    widths = [1.0, 1.4, 1.8, 1.4, 1.4, 2.2]
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    static = CAR.static_tyre_load
    for (label, res), ls, lw in zip(shown.items(), styles, widths, strict=True):
        keep = res.t <= 0.6
        t = res.t[keep]
        o = {k: v[keep] for k, v in res.outputs.items()}
        axes[0].plot(t, 1e3 * o["rattlespace"], ls=ls, lw=lw, label=label)
        axes[1].plot(t, o["body_acceleration"], ls=ls, lw=lw, label=label)
        axes[2].plot(t, K2 * o["tyre_deflection"] / static, ls=ls, lw=lw, label=label)
        axes[3].plot(t, o["actuator_force"], ls=ls, lw=lw, label=label)
    for y in (-55.0, 55.0):
        axes[0].axhline(
            y, color="k", lw=0.8, ls="-.", label="travel bound +-55 mm" if y > 0 else None
        )
    axes[2].axhline(1.0, color="k", lw=0.8, ls="-.", label="wheel leaves the road (ratio 1)")
    axes[0].set_ylabel("rattlespace (mm)")
    axes[1].set_ylabel("body acceleration (m/s$^2$)")
    axes[2].set_ylabel("dynamic tyre load / static")
    axes[3].set_ylabel("actuator force (N)")
    axes[3].set_xlabel("time (s)")
    axes[0].set_title("Realistic quarter car, 11 cm bump: hard travel bound")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    axes[2].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    table = main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("hard_limits"))
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("hard_limits")
    roads = iso_rows(out)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(table.to_string(index=False))
        print(roads.to_string(index=False))
