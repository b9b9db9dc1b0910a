"""The realistic-suspension study: its runner, its CLI, wheel hop, anti-windup (issue 13).

All closed-loop runs here use the limited car with the CW cost (passive runs are scored
with it too), so the module compiles one loop.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from nlqr import (
    InputError,
    PassiveController,
    QuarterCar,
    SDREController,
    cw_cost,
    simulate,
    solve_care,
)
from nlqr.cli import main
from nlqr.experiments import Runner
from nlqr.experiments.suspension import SUSPENSION, SuspensionConfig, simulate_case, wheel_hop
from nlqr.experiments.suspension._runner import case_defaults

CONTRACT = ["controller", "road", "speed", "actuator", "feedback", "wk_rms_accel",
            "peak_abs_rattlespace", "peak_abs_force", "tyre_off_fraction",
            "dynamic_tyre_load"]  # fmt: skip


def test_runner_declares_the_tuner_inputs() -> None:
    assert isinstance(SUSPENSION, Runner)
    names = {p.name for p in SUSPENSION.parameters}
    assert {"q_t", "q_t_peak", "theta_t", "r_peak", "theta_f", "f_max", "tau"} <= names
    metrics = {m.name for m in SUSPENSION.metrics}
    assert {"wk_rms_accel", "dynamic_tyre_load", "peak_abs_force", "peak_abs_rattlespace",
            "tyre_off_fraction"} <= metrics  # fmt: skip


def test_wheel_hop_of_the_passive_car_is_the_textbook_mode() -> None:
    """Against the 2-DOF mass-spring-damper written out by hand."""
    car = QuarterCar(unilateral_tyre=True)
    zeta, freq = wheel_hop(car, cw_cost(car), active=False)
    M = np.diag([car.m1, car.m2])
    K = np.array([[car.k1, -car.k1], [-car.k1, car.k1 + car.k2]])
    C = np.array([[car.c1, -car.c1], [-car.c1, car.c1]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam = np.linalg.eigvals(A)
    hop = lam[np.argmax(lam.imag)]
    assert zeta == pytest.approx(-hop.real / abs(hop), rel=1e-9)
    assert freq == pytest.approx(abs(hop) / (2 * np.pi), rel=1e-9)


def test_road_state_leaves_the_cw_design_alone() -> None:
    """CW on the realistic car has the seed car's wheel hop (issue: -0.26 +/- 56.7j)."""
    car = QuarterCar(unilateral_tyre=True)
    zeta, _ = wheel_hop(car, cw_cost(car), active=True)
    seed = QuarterCar()
    x0 = np.zeros(4)
    a, b = seed.A(x0), seed.B(x0)
    q, nm, r = cw_cost(seed).matrices(x0, a, b)
    lam = np.linalg.eigvals(a - b @ solve_care(a, b, q, r, nm).K)
    hop = lam[np.argmax(lam.imag)]
    assert zeta == pytest.approx(-hop.real / abs(hop), rel=1e-6)
    assert abs(hop.real + 0.26) < 0.01 and abs(hop.imag - 56.7) < 0.1


def _case(**changes: object) -> dict:
    case = case_defaults()
    case.update(road="bump", a=0.055, duration=2.0, control_rate=1000.0, substeps=10,
                actuator="limited", controller="cw")  # fmt: skip
    case.update(changes)
    return case


def _overshoot(y: np.ndarray) -> float:
    """Largest excursion of the opposite sign after the first crossing of zero."""
    first = np.flatnonzero(np.sign(y) != np.sign(y[0]))
    return float(np.max(-np.sign(y[0]) * y[first[0] :])) if first.size else 0.0


def test_recovers_from_saturation_without_extra_overshoot() -> None:
    """Anti-windup: a large initial body offset saturates a 600 N actuator. The body comes
    back with no more overshoot than under a design whose force stays within the limit
    (r ten times larger, never saturated), and no more than the passive car's.

    Against the unlimited actuator the overshoot is larger (about 14 against 7 mm): less
    force is less damping, a matter of authority and not of windup, since the lag state
    is the true bounded force and the SDRE law has no integrator to wind up.
    """

    x0 = np.array([0.08, 0.0, 0.0, 0.0, 0.0, 0.0])
    car = QuarterCar(f_max=600.0, actuator_tau=1 / 30, unilateral_tyre=True)
    r = float(case_defaults()["r_limited"])
    sat = simulate(
        car,
        SDREController(car, cw_cost(car, r=r)),
        t_final=3.0,
        x0=x0,
        on_fallback="raise",
        engine="compiled",
    )
    soft = simulate(
        car, SDREController(car, cw_cost(car, r=10 * r)), t_final=3.0, x0=x0, engine="compiled"
    )
    passive = simulate(
        car,
        PassiveController(car.n_inputs),
        t_final=3.0,
        x0=x0,
        cost=cw_cost(car),
        engine="compiled",
    )
    assert np.mean(np.abs(sat.u[:, 0]) > 600.0) > 0.01  # it saturated
    assert np.max(np.abs(soft.u[:, 0])) < 650.0  # the soft design barely reaches it
    assert np.max(np.abs(sat.outputs["actuator_force"])) <= 600.0
    assert _overshoot(sat.x[:, 0]) <= _overshoot(soft.x[:, 0])
    assert _overshoot(sat.x[:, 0]) <= _overshoot(passive.x[:, 0])
    assert abs(sat.x[-1, 0]) < 1e-3  # and it settles


def test_limited_bump_run_stays_within_the_limit() -> None:
    car, _, res = simulate_case(_case())
    assert np.max(np.abs(res.outputs["actuator_force"])) <= car.f_max
    assert np.max(np.abs(res.u[:, 0])) > car.f_max  # the 11 cm bump asks for more


def test_config_rejects_unknown_overrides() -> None:
    with pytest.raises(InputError, match="unknown parameter 'q_x'"):
        SuspensionConfig(overrides={"q_x": 1.0})
    with pytest.raises(InputError, match="f_max"):
        SuspensionConfig(overrides={"f_max": -5.0})
    with pytest.raises(InputError, match="actuators"):
        SuspensionConfig(actuators=("hydraulic",))  # type: ignore[arg-type]


def test_cli_small_study(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "s"
    args = ["suspension", "--out", str(out), "--controller", "passive", "--controller", "cw",
            "--actuator", "limited", "--a", "0.055", "--road-class", "D", "--speed", "20",
            "--iso-duration", "2", "--set", "f_max=3000"]  # fmt: skip
    assert main(args) == 0
    df = pd.read_csv(out / "metrics.csv", keep_default_na=False)
    assert list(df.columns[: len(CONTRACT)]) == CONTRACT[:5] + list(df.columns[5 : len(CONTRACT)])
    assert set(CONTRACT) <= set(df.columns)
    assert len(df) == 8 and set(df["error"]) == {""}
    by = df.groupby("feedback")["controller"].apply(set).to_dict()
    assert by == {"state": {"passive", "cw"}, "observer": {"cw"}, "observer-fixed": {"cw"}}
    assert df["peak_abs_force"].max() <= 3000.0
    assert (df[df["feedback"] != "state"]["observer_fallbacks"].astype(float) == 0).all()
    report = (out / "report.md").read_text()
    assert "F_max = 3000 N" in report
    assert "### Output feedback against full state" in report
    assert (out / "observer_comfort.png").is_file()
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("(")[1].rstrip(")")).is_file()


def test_cli_bad_override(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["suspension", "--out", str(tmp_path), "--set", "nonsense"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "NAME=VALUE" in err[0]


def test_cli_study_with_the_travel_bound(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """``sdw_limit`` (SDW with the travel bound kept by the constraint layer) beside SDW:
    its violation and infeasible share are reported, and the report compares the two."""
    out = tmp_path / "s"
    args = ["suspension", "--out", str(out), "--controller", "sdw", "--controller",
            "sdw_limit", "--actuator", "limited", "--feedback", "state", "--a", "0.055",
            "--road-class", "B", "--speed", "20", "--iso-duration", "2"]  # fmt: skip
    assert main(args) == 0
    df = pd.read_csv(out / "metrics.csv").set_index(["controller", "road"])
    bump, iso = "bump_a0.055", "iso_B"
    assert (
        df.loc[("sdw_limit", bump), "peak_abs_rattlespace"]
        < df.loc[("sdw", bump), "peak_abs_rattlespace"]
    )
    assert np.isnan(df.loc[("sdw", bump), "travel_violation"])
    assert df.loc[("sdw_limit", iso), "travel_violation"] == 0.0  # class B: the bound holds
    assert df.loc[("sdw_limit", bump), "infeasible_fraction"] > 0  # the bump: counted
    report = (out / "report.md").read_text()
    assert "The hard travel bound" in report and "peak travel bound (mm)" in report
