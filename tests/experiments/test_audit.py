"""The optimality audit: J_opt against the controllers, reproducibility, the J cross-check,
and the sampled-data LQ closed form as an independent reference for the NLP."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.linalg
import sympy as sp
from click.testing import CliRunner

from nlqr.cli._audit import audit_command
from nlqr.exceptions import InputError
from nlqr.experiments.audit import (
    AuditConfig,
    AuditStudy,
    HoldGrid,
    count_tasks,
    interval_function,
    quick_config,
    rollout,
    run_audit,
    solve_min_cost,
    solve_min_peak,
    stage_samples,
    write_audit,
)
from nlqr.experiments.audit._config import make_cost
from nlqr.experiments.audit._hjb import hjb_table, scalar_pointwise_error
from nlqr.experiments.audit._nmpc import NMPC_VARIANTS, _predicted_road, run_nmpc
from nlqr.model import SymbolicCost, SymbolicPlant
from nlqr.model._casadi import casadi_model
from nlqr.roads import Bump

REPRODUCIBLE = 5e-3  # issue 12: J_opt reproducible to 0.5 % across starting guesses


@pytest.fixture(scope="module")
def study() -> AuditStudy:
    ticks: list[str] = []
    config = quick_config()
    result = run_audit(config, on_task=ticks.append)
    assert len(ticks) == count_tasks(config)
    return result


COLUMNS = ["a", "cost", "controller", "J", "J_opt", "ratio", "J_inf", "J_opt_inf", "ratio_inf"]


def test_optimum_is_below_every_controller(study: AuditStudy) -> None:
    opt = study.optimality
    assert list(opt.columns) == COLUMNS
    # passive, cw and sdw under both costs; each cost's sampled and preview variants
    assert len(opt) == len(study.config.bump_a) * 2 * (3 + 2)
    assert (opt["J_opt"] <= opt["J"] * (1 + 1e-9)).all(), opt
    assert (opt["J_opt_inf"] <= opt["J_inf"] * (1 + 1e-9)).all(), opt
    assert (opt["J_inf"] > opt["J"]).all()  # the tail x'Px of a moving car is positive
    np.testing.assert_allclose(opt["ratio"], opt["J"] / opt["J_opt"], rtol=1e-15)


def test_preview_rows(study: AuditStudy) -> None:
    """Every (cost, design, preview) run, none below the optimum with or without the tail."""
    pv = study.preview
    cfg = study.config
    designs = ("continuous", "sampled", "sampled-midpoint", "sampled-trapezoid")
    assert pv is not None and set(pv["design"]) == set(designs)
    assert len(pv) == len(cfg.costs) * len(designs) * len(cfg.preview_times)
    assert (pv["ratio"] >= 1.0 - 1e-9).all() and (pv["ratio_inf"] >= 1.0 - 1e-9).all(), pv
    # the -preview controller of the optimality table is the table's sampled run at
    # config.preview when that length is in the table
    opt = study.optimality.set_index(["cost", "controller"])
    for cost in cfg.costs:
        row = pv[(pv["cost"] == cost) & (pv["design"] == "sampled")
                 & np.isclose(pv["preview_s"], cfg.preview)]  # fmt: skip
        if len(row):
            assert float(row["J"].iloc[0]) == pytest.approx(opt.loc[(cost, f"{cost}-preview"), "J"])


def test_optimum_is_reproducible_across_starting_guesses(study: AuditStudy) -> None:
    gs = study.guesses
    assert set(gs["guess"]) == set(study.config.guesses) and len(study.config.guesses) >= 2
    assert gs["status"].eq("Solve_Succeeded").all(), gs
    spread = gs.groupby(["a", "cost"])["J"].agg(lambda j: j.max() / j.min() - 1.0)
    assert (spread <= REPRODUCIBLE).all(), spread


def test_casadi_objective_of_a_controllers_forces_is_its_J(study: AuditStudy) -> None:
    """nlqr's J is exactly the NLP's objective on the same discretization."""
    assert (study.checks["rel_diff"] <= 1e-8).all(), study.checks


def test_objective_cross_check_is_not_vacuous(study: AuditStudy) -> None:
    """A force sequence one sample late gives a different objective (the check can fail)."""
    cfg = study.config
    a = cfg.bump_a[0]
    grid = HoldGrid(cfg.control_rate, cfg.substeps, cfg.intervals)
    step = interval_function(casadi_model(make_cost("cw", cfg)), grid)
    res = study.runs[(a, "cw")]
    u = res.u[:: cfg.substeps][: grid.intervals]
    w = stage_samples(Bump(a=a).height, grid, 1)
    J_late = rollout(step, np.zeros(4), np.roll(u, 1, axis=0), w).J
    assert abs(J_late / res.J - 1.0) > 1e-4


def test_regulation_rows(study: AuditStudy) -> None:
    reg = study.regulation
    assert reg is not None and len(reg) == len(study.config.costs)
    assert (reg["ratio"] >= 1.0 - 1e-9).all(), reg
    assert (reg["ratio_sampled"] >= 1.0 - 1e-9).all(), reg  # no controller beats the optimum
    assert (reg["ratio_midpoint"] >= 1.0 - 1e-9).all(), reg
    assert (reg["ratio_trapezoid"] >= 1.0 - 1e-9).all(), reg
    assert (reg["check_rel_diff"] <= 1e-8).all(), reg
    # issue 12's target for the sampled-data design, CW at a 1 kHz hold: within 1.06x
    cw = reg[(reg["cost"] == "cw") & (reg["rate_hz"] == 1000)]
    assert len(cw) and (cw["ratio_trapezoid"] <= 1.06).all(), cw


def test_write_audit(study: AuditStudy, tmp_path: Path) -> None:
    from nlqr.plotting import plot_audit_figures, plot_preview_figure

    figures = plot_audit_figures(study, tmp_path)
    preview = plot_preview_figure(study, tmp_path)
    assert preview is not None
    paths = write_audit(study, tmp_path, [*figures, preview])
    names = {p.name for p in paths}
    assert {"optimality.csv", "report.md", "cost_cross_check.csv", "preview.csv"} <= names
    assert sum(n.endswith(".png") for n in names) == len(study.optimal) + 1
    back = pd.read_csv(tmp_path / "optimality.csv")
    assert list(back.columns) == COLUMNS
    text = (tmp_path / "report.md").read_text()
    assert "pointwise" in text and "J_opt" in text and "FAIL" not in text


# -- an independent reference: the sampled-data LQ problem in closed form -------------------


def _van_loan(A, B, Q, N, R, T):  # type: ignore[no-untyped-def]
    """Exact zero-order-hold discretization of x' = Ax + Bu and of its cost over T."""
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    W = np.block([[Q, N], [N.T, R]])
    M = np.block([[-F.T, W], [np.zeros_like(F), F]])
    E = scipy.linalg.expm(M * T)
    G22 = E[n + m :, n + m :]
    Wd = G22.T @ E[: n + m, n + m :]
    return G22[:n, :n], G22[:n, n:], Wd[:n, :n], Wd[:n, n:], Wd[n:, n:]


@pytest.mark.parametrize(("a", "q", "r", "rate"), [(1.0, 1.0, 1.0, 20.0), (-0.5, 4.0, 0.1, 10.0)])
def test_nlp_equals_sampled_lq_optimum(a: float, q: float, r: float, rate: float) -> None:
    """x' = a x + u, L = q x^2 + r u^2 held at ``rate``: the optimum is x0 P x0 (DARE)."""
    x, u = sp.symbols("x u", real=True)
    plant = SymbolicPlant(states=[x], inputs=[u], f=[a * x + u], name="scalar_lq")
    cost = SymbolicCost(
        plant, outputs={"state": x, "force": u}, weights={"state": q, "force": r}, name="slq"
    )
    Ad, Bd, Qd, Nd, Rd = _van_loan(
        np.array([[a]]), np.array([[1.0]]), np.array([[q]]), np.zeros((1, 1)),
        np.array([[r]]), 1.0 / rate,
    )  # fmt: skip
    P = scipy.linalg.solve_discrete_are(Ad, Bd, Qd, Rd, s=Nd)
    x0 = np.array([0.7])
    V = float(x0 @ P @ x0)
    grid = HoldGrid(rate, 10, int(12 * rate))  # 12 s: the tail is below 1e-12 of V
    step = interval_function(casadi_model(cost), grid)
    w = stage_samples(None, grid, 0)
    sol = solve_min_cost(step, x0, w, np.zeros((grid.intervals, 1)), J_scale=V)
    assert sol.success, sol.status
    assert sol.J == pytest.approx(V, rel=1e-7)
    K = np.linalg.solve(Rd + Bd.T @ P @ Bd, Bd.T @ P @ Ad + Nd.T)
    np.testing.assert_allclose(sol.u[0], -K @ x0, rtol=1e-5)


# -- the config and the command --------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("bump_a", (), "bump_a"),
        ("bump_a", (-0.01,), "bump_a"),
        ("costs", ("lqr",), "costs"),
        ("guesses", ("zero", "zero"), "distinct"),
        ("duration", 0.0, "duration"),
        ("substeps", 0, "substeps"),
        ("regulation_rates", (3000.0,), "divide"),
        ("regulation_times", (5.0,), "inside"),
        ("constrained", 1, "True or False"),
    ],
)
def test_config_rejects(field: str, value: object, match: str) -> None:
    with pytest.raises(InputError, match=match):
        dataclasses.replace(AuditConfig(), **{field: value})


def test_cli_help_and_bad_out(tmp_path: Path) -> None:
    runner = CliRunner()
    assert "--quick" in runner.invoke(audit_command, ["--help"]).output
    blocker = tmp_path / "file"
    blocker.write_text("")
    result = runner.invoke(audit_command, ["--out", str(blocker / "sub")])
    assert result.exit_code != 0 and isinstance(result.exception, InputError)


def test_nmpc_is_no_better_than_the_optimum() -> None:
    """A short closed-loop NMPC run (each variant) costs at least J_opt of the window."""

    config = quick_config()
    cost = make_cost("cw", config)
    model = casadi_model(cost)
    road = Bump(a=0.055)
    grid = HoldGrid(config.control_rate, config.substeps, 40)
    step = interval_function(model, grid)
    w = stage_samples(road.height, grid, 1)
    scales = (np.array([0.05, 0.5, 0.05, 1.0]), np.array([1e4]))
    opt = solve_min_cost(step, np.zeros(4), w, np.zeros((40, 1)), J_scale=1.0, scales=scales)
    Js = {}
    for variant in NMPC_VARIANTS:
        run = run_nmpc(model, grid, road.height, variant=variant, horizon=10, terminal_P=None,
                       scales=scales, J_scale=1.0)  # fmt: skip
        assert run.failures == 0 and run.u.shape == (40, 1)
        assert run.J == pytest.approx(rollout(step, np.zeros(4), run.u, w).J, rel=1e-12)
        assert run.J >= opt.J * (1 - 1e-9)
        Js[variant] = run.J
    assert Js["preview"] < Js["state"]


def test_held_nmpc_holds_every_disturbance() -> None:
    """Without preview the NMPC's horizon sees each disturbance's current value at every
    stage: the layout of a constant two-signal road (height and rate) sampled by
    stage_samples itself, not the first signal copied into every row."""
    horizon, w_now = 7, np.array([0.03, -0.4])
    grid = HoldGrid(1000.0, 1, 50)
    preview = stage_samples(lambda t: np.tile(w_now, (len(t), 1)) * 0.0, grid, 2)
    held = _predicted_road("held", 5, preview, w_now, horizon)
    constant = stage_samples(lambda t: np.tile(w_now, (len(t), 1)), HoldGrid(1000.0, 1, horizon), 2)
    np.testing.assert_array_equal(held, constant)


def test_min_peak_respects_its_bounds() -> None:
    """The epigraph NLP keeps the rattlespace bound, and a force bound can only cost more."""
    config = quick_config()
    model = casadi_model(make_cost("sdw", config))
    grid = HoldGrid(config.control_rate, config.substeps, 60)
    step = interval_function(model, grid)
    w = stage_samples(Bump(a=0.055).height, grid, 1)
    i_acc = model.output_names.index("body_acceleration")
    i_rat = model.output_names.index("rattlespace")
    guess = np.zeros((grid.intervals, 1))
    passive = rollout(step, np.zeros(4), guess, w)
    bound = 0.75 * float(np.max(np.abs(passive.z[:, i_rat])))  # an active bound
    free = solve_min_peak(
        step, np.zeros(4), w, guess, peak_output=i_acc, bounded_output=i_rat, bound=bound
    )
    u_max = 0.95 * float(np.max(np.abs(free.u)))  # the free optimum violates it
    bounded = solve_min_peak(
        step, np.zeros(4), w, guess, peak_output=i_acc, bounded_output=i_rat, bound=bound,
        u_max=u_max,
    )  # fmt: skip
    for sol in (free, bounded):
        assert sol.success, sol.status
        assert sol.constrained_peak <= bound * (1 + 1e-6)
        assert sol.peak < float(np.max(np.abs(passive.z[:, i_acc])))
    assert float(np.max(np.abs(bounded.u))) <= u_max * (1 + 1e-6)
    assert bounded.peak >= free.peak * (1 - 1e-6)


# -- cases with a known value function ---------------------------------------------------------


def test_scalar_sdre_is_the_hjb_control_pointwise() -> None:
    xs = np.concatenate([np.linspace(-2.0, -0.05, 9), np.linspace(0.05, 2.0, 9)])
    assert scalar_pointwise_error(xs) < 1e-12


def test_known_value_function_table() -> None:
    """Scalar: J/V - 1 in [0, 2e-4] at 1 kHz (issue 12); two states: only the natural SDC."""
    config = dataclasses.replace(
        quick_config(), hjb=True, hjb_states_1d=(1.5,), hjb_states_2d=((1.0, -1.0),)
    )
    table = hjb_table(config, lambda _: None)
    scalar = table[table["case"] == "scalar"]["excess"]
    assert ((scalar >= 0.0) & (scalar <= 2e-4)).all(), table
    two = table[table["case"] != "scalar"].set_index("alpha")["excess"]
    assert 0.0 <= two[0.0] <= 2e-4, table
    for alpha in (0.25, 0.5, -0.5):
        assert two[alpha] > 10 * max(two[0.0], 1e-6), table
