"""Figures of a tuning study: the Pareto front per objective pair, with the references and
the chosen designs marked, and the chosen designs' in-sample against held-out scores."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from ..experiments.tune import Design, TuneResult

__all__ = ["plot_tune_figures"]

_REF_MARKERS = ("s", "D", "^", "v", "P", "X", "<", ">")


def _labels(result: TuneResult) -> list[str]:
    units = {m.name: m.unit for m in result.config.declaration.metrics}
    out = []
    for g in result.config.objectives:
        unit = units.get(g.metric, "")
        out.append(f"{g.label}" + (f", {unit}" if unit else ""))
    return out


def _point(design: Design, held_out: bool) -> tuple[float, ...] | None:
    s = design.held_out if held_out else design.in_sample
    return None if s is None else s.objectives


def _front_figure(result: TuneResult, path: Path) -> Path:
    k = len(result.config.objectives)
    pairs = list(itertools.combinations(range(k), 2)) or [(0, 0)]
    labels = _labels(result)
    fig = Figure(figsize=(5.2 * len(pairs), 4.6), layout="constrained")
    axes = fig.subplots(1, len(pairs), squeeze=False)[0]
    df = result.trials
    ok = df[df["state"] == "COMPLETE"]
    for ax, (i, j) in zip(axes, pairs, strict=True):
        xi, yj = f"objective_{i}", f"objective_{j}"
        bad = ok[~ok["feasible"]]
        good = ok[ok["feasible"]]
        ax.scatter(bad[xi], bad[yj], s=10, marker="x", color="0.75", label="infeasible trials")
        ax.scatter(good[xi], good[yj], s=12, color="tab:blue", alpha=0.35, label="feasible trials")
        front = good[good["front"]]
        ax.scatter(front[xi], front[yj], s=22, color="tab:blue", edgecolor="k", linewidth=0.5,
                   label="Pareto front (all objectives)")  # fmt: skip
        for n, ref in enumerate(result.references):
            p = _point(ref, False)
            if p is not None:
                ax.scatter(p[i], p[j], s=80, marker=_REF_MARKERS[n % len(_REF_MARKERS)],
                           color=f"C{n + 1}", edgecolor="k", zorder=5, label=ref.name)  # fmt: skip
        for n, d in enumerate(result.chosen):
            p = _point(d, False)
            if p is not None:
                ax.scatter(p[i], p[j], s=150, marker="*", color="gold", edgecolor="k", zorder=6,
                           label="chosen designs" if n == 0 else None)  # fmt: skip
                ax.annotate(str(d.trial), (p[i], p[j]), fontsize=7, xytext=(4, 4),
                            textcoords="offset points")  # fmt: skip
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{result.config.study.name}: in-sample objectives (all minimized)")
    fig.savefig(path, dpi=130)
    return path


def _robustness_figure(result: TuneResult, path: Path) -> Path:
    k = len(result.config.objectives)
    labels = _labels(result)
    fig = Figure(figsize=(4.6 * k, 4.4), layout="constrained")
    axes = fig.subplots(1, k, squeeze=False)[0]
    designs = [*result.references, *result.chosen]
    for i, ax in enumerate(axes):
        xs, ys = [], []
        for n, d in enumerate(designs):
            a, b = _point(d, False), _point(d, True)
            if a is None or b is None:
                continue
            xs.append(a[i])
            ys.append(b[i])
            is_ref = d.trial is None
            ax.scatter(a[i], b[i], s=70 if is_ref else 110,
                       marker=_REF_MARKERS[n % len(_REF_MARKERS)] if is_ref else "*",
                       color=f"C{n + 1}" if is_ref else "gold", edgecolor="k", zorder=5,
                       label=d.name if is_ref else "chosen designs"
                       if n == len(result.references) else None)  # fmt: skip
            if not is_ref:
                ax.annotate(str(d.trial), (a[i], b[i]), fontsize=7, xytext=(4, 4),
                            textcoords="offset points")  # fmt: skip
        if xs:
            lo, hi = min(xs + ys), max(xs + ys)
            pad = 0.05 * (hi - lo or abs(hi) or 1.0)
            line = np.array([lo - pad, hi + pad])
            ax.plot(line, line, "k--", linewidth=0.8, label="held-out = in-sample")
        ax.set_xlabel(f"in sample: {labels[i]}")
        ax.set_ylabel("held-out seeds")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Robustness: the same designs on road seeds the search never saw")
    fig.savefig(path, dpi=130)
    return path


def plot_tune_figures(result: TuneResult, out_dir: Path) -> list[Path]:
    """Write ``pareto_front.png`` and (with held-out seeds) ``held_out.png``.

    Parameters
    ----------
    result : TuneResult
        The scored study (:func:`nlqr.experiments.tune.tune`).
    out_dir : Path
        Where the PNGs go.

    Returns
    -------
    list of Path
        The files written.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [_front_figure(result, out_dir / "pareto_front.png")]
    if result.config.has_held_out:
        paths.append(_robustness_figure(result, out_dir / "held_out.png"))
    return paths
