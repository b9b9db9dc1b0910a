"""Figures of ``nlqr suspension``: time histories on the bumps and one ISO road, and the
comfort / road-holding summaries of every ISO run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from ..experiments.suspension import SuspensionStudy
from ..plants import RATTLESPACE_LIMIT

__all__ = ["plot_suspension_figures"]

_STYLE: dict[str, dict[str, Any]] = {
    "passive": {"linestyle": "--", "color": "0.35", "label": "passive"},
    "cw": {"linestyle": ":", "color": "tab:blue", "label": "CW", "linewidth": 1.8},
    "sdw": {"linestyle": "-", "color": "tab:red", "label": "SDW"},
    "sdw_rh": {"linestyle": "-", "color": "tab:green", "label": "SDW + road holding"},
    "sdw_limit": {"linestyle": "-.", "color": "tab:purple", "label": "SDW + travel bound"},
}
_HISTORY = (
    ("body_acceleration", "body accel. (m/s$^2$)"),
    ("rattlespace", "travel $y_1 - y_2$ (m)"),
    ("actuator_force", "actuator force (kN)"),
    ("contact_force", "tyre contact force (kN)"),
)


def _histories(
    study: SuspensionStudy, road: str, speed: float, title: str, path: Path,
    window: tuple[float, float] | None = None,
) -> Path:  # fmt: skip
    cfg = study.config
    fig = Figure(figsize=(13.0, 2.6 * len(cfg.actuators) + 0.6), layout="constrained")
    axes = fig.subplots(len(cfg.actuators), len(_HISTORY), squeeze=False, sharex=True)
    f_max = float(cfg.base_case()["f_max"])
    for i, actuator in enumerate(cfg.actuators):
        for j, (key, label) in enumerate(_HISTORY):
            ax = axes[i, j]
            scale = 1e-3 if key.endswith("force") else 1.0
            for name in cfg.controllers:
                res = study.results.get((road, speed, actuator, name))
                if res is not None:
                    ax.plot(res.t, scale * res.outputs[key], **_STYLE[name])
            if key == "rattlespace":
                for s in (1, -1):
                    ax.axhline(s * RATTLESPACE_LIMIT, color="k", linewidth=0.7)
            if key == "actuator_force" and actuator == "limited":
                for s in (1, -1):
                    ax.axhline(s * f_max * 1e-3, color="k", linewidth=0.7)
            if key == "contact_force":
                ax.axhline(0.0, color="k", linewidth=0.7)
            ax.set_ylabel(label)
            ax.set_title(f"{actuator} actuator", fontsize=9)
            ax.grid(True, alpha=0.3)
            if window is not None:
                ax.set_xlim(*window)
            if i == len(cfg.actuators) - 1:
                ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    return path


def _summary(study: SuspensionStudy, path: Path) -> Path | None:
    m = study.full_state
    df = m[m["road"].str.startswith("iso")]
    if df.empty:
        return None
    classes = sorted(df["road"].unique())
    rows = (
        ("wk_rms_accel", "Wk RMS accel. (m/s$^2$)"),
        ("dynamic_tyre_load", "RMS dyn. tyre load / static"),
        ("tyre_off_fraction", "tyre off-road fraction"),
    )
    fig = Figure(figsize=(4.0 * len(classes), 8.0), layout="constrained")
    axes = fig.subplots(len(rows), len(classes), squeeze=False, sharex=True)
    for j, road in enumerate(classes):
        for i, (key, label) in enumerate(rows):
            ax = axes[i, j]
            for name in study.config.controllers:
                for actuator, ls in (("ideal", "--"), ("limited", "-")):
                    sel = df[(df["road"] == road) & (df["controller"] == name)
                             & (df["actuator"] == actuator)].sort_values("speed")  # fmt: skip
                    if sel.empty:
                        continue
                    style = {**_STYLE[name], "linestyle": ls, "marker": "o", "markersize": 3}
                    style["label"] = f"{_STYLE[name]['label']}, {actuator}"
                    ax.plot(sel["speed"], sel[key], **style)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
            if i == 0:
                ax.set_title(f"ISO 8608 class {road.removeprefix('iso_')}")
            if i == len(rows) - 1:
                ax.set_xlabel("speed (m/s)")
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(
        "Comfort and road holding on ISO 8608 roads, full state (dashed: ideal, solid: limited)"
    )
    fig.savefig(path, dpi=100)
    return path


def _tradeoff(study: SuspensionStudy, path: Path) -> Path | None:
    m = study.full_state
    df = m[m["road"].str.startswith("iso")]
    if df.empty:
        return None
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    for name in study.config.controllers:
        for actuator, marker in (("ideal", "o"), ("limited", "s")):
            sel = df[(df["controller"] == name) & (df["actuator"] == actuator)]
            if not sel.empty:
                ax.scatter(sel["wk_rms_accel"], sel["dynamic_tyre_load"], marker=marker,
                           color=_STYLE[name]["color"], alpha=0.8,
                           label=f"{_STYLE[name]['label']}, {actuator}")  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("Wk-weighted RMS body acceleration (m/s$^2$)")
    ax.set_ylabel("RMS dynamic tyre load / static load")
    ax.set_title("Comfort against road holding, every ISO run (classes, speeds)")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    return path


def _observer(study: SuspensionStudy, path: Path) -> Path | None:
    """Wk(filter) / Wk(state) of every filter run, by road, with the issue's 20 % line."""
    from ..experiments.suspension import observer_rows

    obs = observer_rows(study)
    if obs.empty:
        return None

    def label(road: str, speed: float) -> str:
        return road if speed != speed else f"{road}\n{speed:g} m/s"  # NaN: a bump

    tags = [label(r, v) for r, v in zip(obs["road"], obs["speed"], strict=True)]
    order = list(dict.fromkeys(sorted(tags)))
    pos = {t: i for i, t in enumerate(order)}
    obs = obs.assign(tag=tags)
    fig = Figure(figsize=(max(7.0, 0.7 * len(order) + 3.0), 4.5), layout="constrained")
    ax = fig.add_subplot()
    shift = {"cw": -0.3, "sdw": -0.1, "sdw_rh": 0.1, "sdw_limit": 0.3}
    for (name, feedback), sel in obs.groupby(["controller", "feedback"], sort=False):
        x = [pos[t] + shift.get(str(name), 0.0) + (0.06 if feedback != "observer" else 0.0)
             for t in sel["tag"]]  # fmt: skip
        style = _STYLE[str(name)]
        if feedback == "observer":
            ax.scatter(x, sel["comfort ratio"], marker="o", color=style["color"],
                       label=f"{style['label']}, SDRE filter")  # fmt: skip
        else:
            ax.scatter(x, sel["comfort ratio"], marker="s", facecolors="none",
                       edgecolors=style["color"],
                       label=f"{style['label']}, fixed gain")  # fmt: skip
    ax.axhline(1.0, color="k", linewidth=0.7)
    ax.axhline(1.2, color="tab:red", linewidth=0.9, linestyle="--", label="+20 % (issue 13)")
    ax.set_xticks(range(len(order)))
    ax.set_xticklabels(order, fontsize=7)
    ax.set_ylabel("Wk RMS with the filter / with full state")
    ax.set_title(
        "Output feedback: comfort against full-state feedback (same controller, car, road)"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.savefig(path, dpi=100)
    return path


def plot_suspension_figures(study: SuspensionStudy, out_dir: Path) -> list[Path]:
    """Write the study's PNGs into ``out_dir``; returns their paths.

    One figure of time histories per bump and for the ISO road of
    ``config.figure_class`` at ``config.figure_speed`` (body acceleration, travel with
    its limits, applied force with F_max, contact force), the metrics against speed for
    every ISO class, comfort against dynamic tyre load for every ISO run, and the
    comfort of every filter run against full state.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = study.config
    paths = []
    for a in cfg.bump_a:
        paths.append(_histories(
            study, f"bump_a{a:g}", 0.0,
            f"Bump of the seed's eq. (13), a = {a:g} m (height {2 * a:g} m), unilateral tyre",
            out_dir / f"bump_a{a:g}.png",
        ))  # fmt: skip
    keys = {(k[0], k[1]) for k in study.results}
    iso = (f"iso_{cfg.figure_class}", float(cfg.figure_speed))
    window = (min(2.0, cfg.iso_duration / 2), min(4.0, cfg.iso_duration))
    if iso in keys:
        paths.append(_histories(
            study, iso[0], iso[1],
            f"ISO 8608 class {cfg.figure_class} at {cfg.figure_speed:g} m/s "
            f"({window[0]:g}-{window[1]:g} s shown)",
            out_dir / f"iso_{cfg.figure_class}_{cfg.figure_speed:g}.png", window=window,
        ))  # fmt: skip
    for fn, name in ((_summary, "iso_summary.png"), (_tradeoff, "comfort_road_holding.png"),
                     (_observer, "observer_comfort.png")):  # fmt: skip
        p = fn(study, out_dir / name)
        if p is not None:
            paths.append(p)
    return paths
