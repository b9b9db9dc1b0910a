"""The tuning outputs besides figures: the chosen designs as configs, and ``report.md``.

Each chosen design is exported as

* ``designs/<name>.sweep.toml``, a grid sweep of that one design over the held-out
  roads of every road set with seeds, which ``nlqr sweep`` runs (checked by parsing it
  with the sweep's own validator before it is written);
* ``designs/<name>.paper.toml`` for the quarter-car runner: its ``[sdw]`` (or ``[cw]``)
  weight table, which ``nlqr paper --config`` reads.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import tomli_w
from tabulate import tabulate

from ...plants import cw_cost, sdw_cost
from ..runner import ParamValue
from ..sweep import parse_config
from ._result import Design, TuneResult

__all__ = ["export_designs", "write_tune_report"]


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name).strip("-").lower()


def sweep_document(result: TuneResult, design: Design) -> dict[str, object]:
    """A sweep config running ``design`` on the held-out roads (as a TOML document)."""
    config = result.config
    grid: dict[str, list[ParamValue]] = {k: [v] for k, v in design.params.items()}
    road_sets = [axes for axes in config.roads.values() if "held_out_seeds" in axes] or list(
        config.roads.values()
    )
    for key, values in road_sets[0].items():
        if key == "seeds":
            continue
        grid["seed" if key == "held_out_seeds" else key] = list(values)
    return {
        "runner": config.runner,
        "study": {"name": f"{config.study.name}-{_slug(design.name)}", "design": "grid"},
        "run": dict(config.run),
        "grid": grid,
    }


def paper_document(design: Design) -> dict[str, object] | None:
    """The ``[cw]``/``[sdw]`` weights of a quarter-car design, or ``None`` for another
    runner's design (one without a ``controller`` of ``"cw"`` or ``"sdw"``)."""
    name = design.params.get("controller")
    costs: dict[str, Callable[..., Any]] = {"sdw": sdw_cost, "cw": cw_cost}
    fn = costs.get(str(name))
    if fn is None:
        return None
    keys = [k for k in inspect.signature(fn).parameters if k != "car"]
    return {str(name): {k: float(design.params[k]) for k in keys if k in design.params}}  # type: ignore[arg-type]


def export_designs(result: TuneResult, out: Path) -> list[Path]:
    """Write the chosen designs' configs to ``out/designs``; returns the paths."""
    folder = out / "designs"
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for d in result.chosen:
        doc = sweep_document(result, d)
        text = f"# {d.name} of tuning study {result.config.study.name!r}\n" + tomli_w.dumps(doc)
        parse_config(text, source=d.name)  # nlqr sweep must accept it
        path = folder / f"{_slug(d.name)}.sweep.toml"
        path.write_text(text, encoding="utf-8")
        paths.append(path)
        paper = paper_document(d)
        if paper is not None and result.config.runner == "quarter_car":
            path = folder / f"{_slug(d.name)}.paper.toml"
            header = (
                f"# nlqr paper --config {path.name}: {d.name} of {result.config.study.name!r}\n"
            )
            path.write_text(header + tomli_w.dumps(paper), encoding="utf-8")
            paths.append(path)
    return paths


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _rows(designs: Sequence[Design], held_out: bool, n_cols: int) -> list[list[str]]:
    rows = []
    for d in designs:
        s = d.held_out if held_out else d.in_sample
        if s is None:
            rows.append([d.name, *(["failed"] * n_cols), "-"])
            continue
        vals = [_fmt(v) for v in (*s.objectives, *s.constraints)]
        rows.append([d.name, *vals, "yes" if s.feasible else "no"])
    return rows


def _params_table(result: TuneResult) -> str:
    keys = list(dict.fromkeys([*result.config.fixed, *result.config.space]))
    keys += [k for r in result.config.references.values() for k in r if k not in keys]
    rows = []
    for d in (*result.references, *result.chosen):
        full = {p.name: p.default for p in result.config.declaration.parameters}
        full.update(result.config.fixed)
        full.update(d.params)
        rows.append([d.name, *(f"{full[k]:.4g}" if isinstance(full[k], float) else str(full[k])
                               for k in keys)])  # fmt: skip
    return tabulate(rows, headers=["design", *keys], tablefmt="github")


def _ratio_table(result: TuneResult, base: Design) -> str:
    rows = []
    for d in result.chosen:
        row = [d.name]
        for held in (False, True):
            a = d.held_out if held else d.in_sample
            b = base.held_out if held else base.in_sample
            if a is None or b is None:
                row += ["-"] * len(result.config.objectives)
            else:
                row += [
                    f"{x / y:.3f}" if y else "-"
                    for x, y in zip(a.objectives, b.objectives, strict=True)
                ]
        rows.append(row)
    labels = [g.label for g in result.config.objectives]
    headers = ["design", *(f"in: {x}" for x in labels), *(f"held-out: {x}" for x in labels)]
    return tabulate(rows, headers=headers, tablefmt="github")


def write_tune_report(
    result: TuneResult,
    path: Path,
    *,
    figures: Sequence[Path],
    exports: Sequence[Path],
    summary: Mapping[str, object],
) -> Path:
    """Write ``report.md``: the designs' gains against the references, in and out of
    sample, the dominance verdict, the figures and the exported configs."""
    config = result.config
    labels = [g.label for g in config.objectives]
    n = len(labels)
    lines = [f"# Tuning study {config.study.name!r}", ""]
    lines += [f"- {k}: {v}" for k, v in summary.items()]
    lines += ["", "Objectives (all minimized): " + "; ".join(labels) + "."]
    if config.constraints:
        lines += [
            "Constraints: " + "; ".join(f"{c.label} <= {c.max:g}" for c in config.constraints) + "."
        ]
    lines += ["", "## Designs", "", _params_table(result), ""]
    limits = [f"{c.label} <= {c.max:g}" for c in config.constraints]
    headers = ["design", *labels, *limits, "feasible"]
    n = len(labels) + len(limits)
    designs = [*result.references, *result.chosen]
    lines += ["## In sample (the search's seeds)", ""]
    lines += [tabulate(_rows(designs, False, n), headers=headers, tablefmt="github"), ""]
    if config.has_held_out:
        lines += ["## Held-out seeds (never seen by the search)", ""]
        lines += [tabulate(_rows(designs, True, n), headers=headers, tablefmt="github"), ""]
    for base in result.targets:
        lines += [f"## Ratios to {base.name} (< 1 is better)", "", _ratio_table(result, base), ""]
    if result.targets:
        names = ", ".join(t.name for t in result.targets)
        lines += ["## Verdict", ""]
        for held, what in ((False, "in sample"), (True, "on the held-out seeds")):
            if held and not config.has_held_out:
                continue
            winners = [d.name for d in result.dominating(held_out=held)]
            verdict = ", ".join(winners) if winners else "none"
            lines.append(
                f"- Designs feasible and dominating {names} {what} (at least as good on every "
                f"objective, better on the first): {verdict}."
            )
        lines.append("")
    lines += ["## Files", ""]
    lines += [f"- ![{p.stem}]({p.name})" for p in figures]
    lines += [f"- `{p.relative_to(path.parent)}`" for p in exports]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
