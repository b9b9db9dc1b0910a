"""report.md of ``nlqr suspension``: the issue's checks, the headline tables, the figures."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from ._study import SuspensionStudy

__all__ = ["observer_rows", "road_holding_rows", "write_report"]

_COLUMNS = {
    "wk_rms_accel": "Wk RMS (m/s²)",
    "peak_abs_rattlespace": "peak travel (m)",
    "time_beyond_limit": "beyond limit (s)",
    "dynamic_tyre_load": "RMS dyn. tyre load",
    "tyre_off_fraction": "off road",
    "peak_abs_force": "peak force (N)",
    "saturation_fraction": "saturated",
    "peak_power": "peak power (W)",
}


def _table(df: pd.DataFrame, columns: dict[str, str]) -> str:
    out = df[["actuator", "controller", "feedback", *columns]].rename(columns=columns)
    return out.to_markdown(index=False, floatfmt=".4g")


def road_holding_rows(study: SuspensionStudy, roads: Sequence[str], speed: float) -> pd.DataFrame:
    """SDW + road holding against CW on ``roads`` at ``speed``: one row per (road, actuator),
    full-state feedback."""
    df = study.full_state
    rows = []
    for road in roads:
        for actuator in study.config.actuators:
            sel = df[(df["road"] == road) & (df["speed"] == speed) & (df["actuator"] == actuator)]
            by = sel.set_index("controller")
            if not {"cw", "sdw_rh"} <= set(by.index):
                continue
            cw, rh = by.loc["cw"], by.loc["sdw_rh"]
            rows.append({
                "road": road, "actuator": actuator,
                "dyn. tyre load CW": cw["dynamic_tyre_load"],
                "dyn. tyre load SDW+RH": rh["dynamic_tyre_load"],
                "off road CW": cw["tyre_off_fraction"],
                "off road SDW+RH": rh["tyre_off_fraction"],
                "Wk CW": cw["wk_rms_accel"], "Wk SDW+RH": rh["wk_rms_accel"],
                "comfort cost": rh["wk_rms_accel"] / cw["wk_rms_accel"] - 1.0,
            })  # fmt: skip
    return pd.DataFrame(rows)


def limit_rows(study: SuspensionStudy) -> pd.DataFrame:
    """SDW with the travel bound kept by the constraint layer against SDW on every road:
    one row per (road, speed, actuator), full-state feedback."""
    df = study.full_state[study.full_state["error"] == ""]
    rows = []
    for (road, speed, actuator), sel in df.groupby(["road", "speed", "actuator"], sort=False,
                                                    dropna=False):  # fmt: skip
        by = sel.set_index("controller")
        if not {"sdw", "sdw_limit"} <= set(by.index):
            continue
        free, lim = by.loc["sdw"], by.loc["sdw_limit"]
        rows.append({
            "road": road, "speed": speed, "actuator": actuator,
            "peak travel SDW (mm)": 1e3 * free["peak_abs_rattlespace"],
            "peak travel bound (mm)": 1e3 * lim["peak_abs_rattlespace"],
            "violation, all stages (mm)": 1e3 * lim["travel_violation"],
            "infeasible samples": lim["infeasible_fraction"],
            "Wk SDW": free["wk_rms_accel"], "Wk bound": lim["wk_rms_accel"],
            "comfort ratio": lim["wk_rms_accel"] / free["wk_rms_accel"],
            "off road SDW": free["tyre_off_fraction"], "off road bound": lim["tyre_off_fraction"],
            "peak force bound (N)": lim["peak_abs_force"],
        })  # fmt: skip
    return pd.DataFrame(rows)


def _limit_lines(study: SuspensionStudy) -> list[str]:
    table = limit_rows(study)
    if table.empty:
        return []
    held = table["violation, all stages (mm)"] <= 0.0
    return [
        f"- **The hard travel bound (`sdw_limit`, the constraint layer, no preview): held at "
        f"every RK4 stage on {int(held.sum())} of {len(table)} runs.** Where it is not, the "
        "samples the layer could not keep it are counted (`infeasible samples`, a share); "
        "the comfort ratio is Wk(bound) / Wk(SDW) on the same car and road "
        "(docs/bounds.md).",
        "",
        table.to_markdown(index=False, floatfmt=".3g"),
        "",
    ]


def observer_rows(study: SuspensionStudy) -> pd.DataFrame:
    """Each filter run against the same controller, actuator and road with full state:
    one row per run with ``comfort ratio`` = Wk(filter) / Wk(state)."""
    df = study.metrics[study.metrics["error"] == ""]
    keys = ["controller", "road", "speed", "actuator"]
    state = df[df["feedback"] == "state"].set_index(keys)
    rows = []
    for _, r in df[df["feedback"] != "state"].iterrows():
        key = tuple(r[k] for k in keys)
        if key not in state.index:
            continue
        ref = state.loc[key]
        rows.append({
            "feedback": r["feedback"], "actuator": r["actuator"], "controller": r["controller"],
            "road": r["road"], "speed": r["speed"],
            "Wk state": ref["wk_rms_accel"], "Wk filter": r["wk_rms_accel"],
            "comfort ratio": r["wk_rms_accel"] / ref["wk_rms_accel"],
            "dyn. tyre load ratio": r["dynamic_tyre_load"] / ref["dynamic_tyre_load"],
            "RMS v1 error (m/s)": r["rms_velocity_error"],
            "dual fallbacks": r["observer_fallbacks"],
        })  # fmt: skip
    return pd.DataFrame(rows)


def _observer_lines(study: SuspensionStudy) -> list[str]:
    obs = observer_rows(study)
    failed = study.metrics[(study.metrics["feedback"] != "state") & (study.metrics["error"] != "")]
    if obs.empty and failed.empty:
        return [
            "- **The observer:** no filter runs in this study (`--feedback state` only).",
            "",
        ]
    lines = []
    for feedback, sel in obs.groupby("feedback", sort=False):
        iso = sel[sel["road"].str.startswith("iso")]
        part = iso if not iso.empty else sel
        worst = part.loc[part["comfort ratio"].idxmax()]
        within = bool((part["comfort ratio"] <= 1.2).all())
        name = "SDRE filter" if feedback == "observer" else "fixed-gain filter"
        lines.append(
            f"- **The observer ({name}, `feedback = {feedback}`): comfort within 20 % of "
            f"full state on every {'ISO ' if not iso.empty else ''}run: "
            f"{'yes' if within else 'NO'}.** Wk(filter) / Wk(state) is "
            f"{part['comfort ratio'].min():.3f}-{part['comfort ratio'].max():.3f} over "
            f"{len(part)} runs (worst: {worst['controller']}, {worst['road']} "
            f"{worst['speed']:g} m/s); dual-CARE fallbacks in "
            f"{100 * float(sel['dual fallbacks'].max()):.2f} % of the samples at most."
        )
    if not failed.empty:
        lines.append(f"- Filter runs that failed: {len(failed)} (listed at the end).")
    lines += ["", "### Output feedback against full state", "",
              obs.to_markdown(index=False, floatfmt=".4g"), ""]  # fmt: skip
    return lines


def _checks(study: SuspensionStudy) -> list[str]:
    df = study.metrics
    cfg = study.config
    f_max = float(cfg.base_case()["f_max"])
    lines = ["## The issue's checks", ""]
    failed = df[df["error"] != ""]
    lim = df[(df["actuator"] == "limited") & (df["error"] == "")]
    if not lim.empty:
        peak = float(lim["peak_abs_force"].max())
        sat = lim[lim["controller"] != "passive"]["saturation_fraction"]
        ok = peak <= f_max and failed.empty
        lines += [
            f"- **The limit and the lag hold: {'yes' if ok else 'NO'}.** Over "
            f"{len(lim)} runs with F_max = {f_max:g} N and tau = "
            f"{float(cfg.base_case()['tau']):.4g} s the largest force applied is {peak:.0f} N; "
            f"the command exceeds the limit {100 * float(sat.min()):.1f}-"
            f"{100 * float(sat.max()):.1f} % of the time (column `saturation_fraction`). "
            f"Runs that failed or diverged: {len(failed)}.",
        ]
    b20 = df[(df["road"] == "iso_B") & (df["speed"] == 20.0) & (df["controller"] == "passive")]
    for _, row in b20.iterrows():
        lines.append(
            f"- **Lift-off (passive, class B, 20 m/s, {row['actuator']} car):** the tyre is "
            f"off the road {100 * row['tyre_off_fraction']:.2f} % of the time "
            "(the physics check expects 0)."
        )
    rh = road_holding_rows(study, ["iso_C", "iso_D"], 20.0)
    if not rh.empty:
        better = bool(
            (rh["dyn. tyre load SDW+RH"] < rh["dyn. tyre load CW"]).all()
            and (rh["off road SDW+RH"] <= rh["off road CW"]).all()
        )
        lines += [
            f"- **Road holding pays against CW on class C-D at 20 m/s: "
            f"{'yes' if better else 'not everywhere'}.** The comfort cost (Wk RMS of SDW + "
            f"road holding over CW, minus 1) is in the last column:",
            "",
            rh.to_markdown(index=False, floatfmt=".3g"),
        ]
    lines += ["", *_limit_lines(study), *_observer_lines(study)]
    return lines


def _wheel_hop(study: SuspensionStudy) -> list[str]:
    df = study.full_state[study.full_state["error"] == ""]
    hop = df.groupby(["actuator", "controller"], sort=False)[
        ["wheel_hop_damping", "wheel_hop_frequency"]
    ].first()
    hop = hop.rename(columns={"wheel_hop_damping": "damping ratio", "wheel_hop_frequency": "Hz"})
    return [
        "## Wheel-hop damping at the origin",
        "",
        "Eigenvalues of A(0) - B K(0) of each design (A(0) for the passive car); the wheel "
        "hop is the complex pair of largest frequency.",
        "",
        hop.reset_index().to_markdown(index=False, floatfmt=".3g"),
        "",
    ]


def write_report(study: SuspensionStudy, figures: Sequence[Path], path: Path) -> Path:
    """Write report.md to ``path``; returns it."""
    cfg = study.config
    df = study.metrics
    case = cfg.base_case()
    lines = [
        "# The realistic suspension",
        "",
        "The seed's quarter car (Lin & Kanellakopoulos 1997 parameters, the seed's [7]) with "
        "a unilateral tyre (contact force max(F_s - k2 (y2 - d), 0)), and either the ideal "
        f"force source or an actuator limited to F_max = {case['f_max']:g} N with a "
        f"first-order lag tau = {case['tau']:.4g} s (a hydraulic spool valve, about "
        "1/30 s). Controllers: passive, the seed's CW and SDW, and SDW with the road-holding "
        "weight on the dynamic tyre load (and, with the limited actuator, the force-aware "
        "R), and SDW with the hard travel bound kept by the constraint layer. Full-state "
        "feedback (`feedback = state`), and, for the SDRE controllers, "
        "output feedback through a Kalman-Bucy filter on a body and a wheel accelerometer "
        "and a deflection sensor with noise and bias: the SDRE filter (`observer`) and the "
        "fixed-gain one (`observer-fixed`). Every parameter below can be changed "
        "(`nlqr suspension --set NAME=VALUE`).",
        "",
        "Parameters: " + ", ".join(
            f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
            for k, v in case.items()
            if k not in ("controller", "actuator", "road", "a", "road_class", "speed")
        ) + ".",
        "",
        *_checks(study),
    ]  # fmt: skip
    head = df[(df["road"] == f"iso_{cfg.figure_class}") & (df["speed"] == cfg.figure_speed)]
    if not head.empty:
        lines += [
            f"## ISO 8608 class {cfg.figure_class} at {cfg.figure_speed:g} m/s",
            "",
            _table(head, _COLUMNS),
            "",
        ]
    for a in cfg.bump_a:
        sel = df[df["road"] == f"bump_a{a:g}"]
        lines += [f"## Bump a = {a:g} m (height {2 * a:g} m)", "", _table(sel, _COLUMNS), ""]
    lines += _wheel_hop(study)
    lines += ["## Figures", ""]
    lines += [f"![{p.stem}]({p.name})" for p in figures]
    lines += ["", f"All {len(df)} runs are in metrics.csv (one row per run).", ""]
    if (df["error"] != "").any():
        lines += ["## Failed runs", ""]
        lines += [
            f"- {r.actuator} {r.controller} {r.feedback} {r.road} {r.speed:g}: {r.error}"
            for r in df[df["error"] != ""].itertuples()
        ]
    path.write_text("\n".join(lines) + "\n")
    return path
