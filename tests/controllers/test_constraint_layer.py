"""The constraint layer (nlqr.ConstraintLayer): its input against a closed form, the bound
at every RK4 stage, infeasible samples counted, the engines' agreement, the realistic
quarter car's travel bound, and its errors."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

import nlqr
from nlqr import ConstraintLayer, InputError, SymbolicCost, SymbolicPlant
from nlqr.controllers.kernels import limit_input
from nlqr.model.abi import addresses_for, for_run
from nlqr.plants import car_bounds, sdw_cost

RATE = 100.0  # Hz


@functools.cache
def _cart() -> tuple[SymbolicPlant, SymbolicCost]:
    """A damped cart, x1' = x2, x2' = -c x2 + u: its position bounded to (-1, 1)."""
    x1, x2, u = sp.symbols("x1 x2 u", real=True)
    plant = SymbolicPlant(states=[x1, x2], inputs=[u], f=[x2, -0.2 * x2 + u],
                          name="layer_cart")  # fmt: skip
    cost = SymbolicCost(
        plant,
        outputs={"position": x1, "speed": x2, "push": u},
        weights={"position": 0.01, "speed": 0.0, "push": 1.0},  # a sluggish regulator
        name="layer_cart_cost",
    )
    return plant, cost


def _linear_rollout(A, B, x, u0, K, h0, h, steps):  # type: ignore[no-untyped-def]
    """Every RK4 stage state of the layer's rollout on x' = Ax + Bu, written out here
    independently: u0 held for one step of h0 (the sample), then u = -K x held over
    each of ``steps`` steps of h."""
    stages = []
    u = np.atleast_1d(u0).astype(float)
    for k in range(steps + 1):
        if k > 0:
            u = -K @ x
        hk = h0 if k == 0 else h

        def f(z, u=u):  # type: ignore[no-untyped-def]
            return A @ z + B @ u

        k1 = f(x)
        s2 = x + 0.5 * hk * k1
        k2 = f(s2)
        s3 = x + 0.5 * hk * k2
        k3 = f(s3)
        s4 = x + hk * k3
        k4 = f(s4)
        stages += [x.copy(), s2, s3, s4]
        x = x + hk / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    stages.append(x)
    return np.array(stages)


def test_layer_input_is_the_closed_form_root_on_a_linear_plant() -> None:
    """On a linear plant with one bound and no input limit, every rollout output is
    affine in the blend theta, so the least safe theta is a closed form: the layer's
    input equals it to 1e-9."""
    plant, cost = _cart()
    cost = cost.with_bounds({"position": (-1.0, 1.0)})
    layer = ConstraintLayer(horizon=1.0, margin=0.0)
    plan = layer.plan(plant.kernel_plant(), cost, 1.0 / RATE)
    lim = plan.records
    kern = for_run(addresses_for(plant.kernel_plant(), cost))
    A, B = plant.kernel_plant().matrices(np.zeros(2))
    u_nom = np.array([20.0])  # pushing for the bound
    for speed in np.linspace(0.1, 5.0, 50):  # the fastest approach the backup can stop
        x = np.array([0.9, speed])
        u_b = -lim.backup[0] @ x
        z = [_linear_rollout(A, B, x, v, lim.backup[0], lim.period, lim.h, lim.horizon)[:, 0]
             for v in (u_nom, u_b)]  # fmt: skip
        if z[0].max() > 1.0 >= z[1].max():  # the nominal crosses, the backup does not
            break
    else:
        pytest.fail("no state where the nominal crosses and the backup does not")
    over = z[0] > 1.0
    theta = np.max((z[0][over] - 1.0) / (z[0][over] - z[1][over]))
    expected = (1 - theta) * u_nom + theta * u_b
    u = u_nom.copy()
    got, level = limit_input(kern, plant.kernel_plant().param_values, lim, x, u,
                             np.zeros((1, 0)), 0, -1)  # fmt: skip
    assert level == lim.levels == 1
    assert got == pytest.approx(theta, abs=1e-9)
    np.testing.assert_allclose(u, expected, rtol=0, atol=1e-9)


def test_safe_input_is_kept() -> None:
    """Far from the bound the SDRE input passes unchanged (theta = 0)."""
    plant, cost = _cart()
    cost = cost.with_bounds({"position": (-1.0, 1.0)})
    ctl = nlqr.SDREController(plant, cost, constraints=ConstraintLayer())
    free = nlqr.SDREController(plant, cost)
    runs = [nlqr.simulate(plant, c, t_final=1.0, control_rate=RATE, x0=[0.1, 0.0])
            for c in (ctl, free)]  # fmt: skip
    assert np.all(runs[0].diagnostics["constraint_blend"] == 0.0)
    np.testing.assert_array_equal(runs[0].x, runs[1].x)


@pytest.mark.parametrize("seed", range(3))
def test_bound_holds_at_every_stage_from_feasible_states(seed: int) -> None:
    """From random states whose backup rollout keeps the bound (the feasible set), the
    position stays inside (-1, 1) at every RK4 stage of the run, with an actuator
    limit, while the unconstrained SDRE crosses it from some of them. The setting of the
    layer's guarantee: the rollout steps as the run does (``step=None``, the sample
    period, with a run of one RK4 step a sample) and no margin."""
    plant, cost = _cart()
    cost = cost.with_bounds({"position": (-1.0, 1.0), "push": (-3.0, 3.0)})
    layer = ConstraintLayer(horizon=2.0, margin=0.0, step=None)
    kp = plant.kernel_plant()
    lim = layer.plan(kp, cost, 1.0 / RATE).records
    kern = for_run(addresses_for(kp, cost))
    rng = np.random.default_rng(seed)
    crossed = 0
    tried = 0
    while tried < 6:
        x0 = np.array([rng.uniform(-0.9, 0.9), rng.uniform(-3.0, 3.0)])
        u_b = np.clip(-lim.backup[0] @ x0, -3.0, 3.0)
        g = limit_input(kern, kp.param_values, lim, x0, u_b.copy(), np.zeros((1, 0)), 0, -1)
        if g[1] < lim.levels:
            continue  # outside the feasible set
        tried += 1
        ctl = nlqr.SDREController(plant, cost, constraints=layer)
        res = nlqr.simulate(plant, ctl, t_final=3.0, control_rate=RATE, substeps=1, x0=x0)
        assert res.infeasible_samples == 0
        assert res.bound_violations["position"] == 0.0
        lo, hi = res.bound_extremes["position"]
        assert -1.0 <= lo and hi <= 1.0
        free = nlqr.simulate(plant, nlqr.SDREController(plant, cost), t_final=3.0,
                             control_rate=RATE, substeps=1, x0=x0)  # fmt: skip
        crossed += bool(np.max(np.abs(free.x[:, 0])) > 1.0)
    assert crossed > 0  # the layer did something


def test_an_unmeetable_bound_is_counted_not_hidden() -> None:
    """With the cart moving at the bound faster than the actuator can stop it, the
    samples are counted infeasible and the violation is reported."""
    plant, cost = _cart()
    cost = cost.with_bounds({"position": (-1.0, 1.0), "push": (-0.1, 0.1)})
    ctl = nlqr.SDREController(plant, cost, constraints=ConstraintLayer())
    res = nlqr.simulate(plant, ctl, t_final=2.0, control_rate=RATE, x0=[0.8, 2.0])
    assert res.infeasible_samples > 0
    assert res.bound_violations["position"] > 0.1
    assert res.bound_violations["position"] == pytest.approx(
        np.max(np.abs(res.x[:, 0])) - 1.0, rel=1e-3
    )
    assert np.max(np.abs(res.u)) <= 0.1


@pytest.mark.parametrize("x0", [[0.7, 1.5], [-0.5, -2.5]])
def test_engines_agree(x0: list[float]) -> None:
    """The compiled loop and the Python engine run the same layer: 1e-9 cold."""
    plant, cost = _cart()
    cost = cost.with_bounds({"position": (-1.0, 1.0), "push": (-3.0, 3.0)})
    runs = [
        nlqr.simulate(
            plant,
            nlqr.SDREController(plant, cost, warm_start=False, constraints=ConstraintLayer()),
            t_final=1.0,
            control_rate=RATE,
            x0=x0,
            engine=engine,
        )  # fmt: skip
        for engine in ("compiled", "python")
    ]
    assert np.any(runs[0].diagnostics["constraint_blend"] > 0)
    np.testing.assert_allclose(runs[0].x, runs[1].x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        runs[0].diagnostics["constraint_blend"], runs[1].diagnostics["constraint_blend"],
        atol=1e-9,
    )  # fmt: skip
    assert runs[0].bound_extremes["position"] == pytest.approx(
        runs[1].bound_extremes["position"], abs=1e-9
    )


def test_realistic_car_keeps_the_travel_bound_with_preview() -> None:
    """The realistic quarter car on the 11 cm bump, SDW with 200 ms of preview and the
    +-55 mm travel bound: the rattlespace stays inside at every RK4 stage, where the
    unconstrained SDW reaches far beyond it."""
    car = nlqr.QuarterCar(f_max=3500.0, actuator_tau=1 / 30, unilateral_tyre=True)
    cost = sdw_cost(car, bounds=car_bounds(car))
    bump = nlqr.Bump(a=0.055)
    runs = {
        name: nlqr.simulate(
            car, nlqr.SDREController(car, cost, preview=0.2, constraints=layer), bump, t_final=1.0
        )  # fmt: skip
        for name, layer in (("free", None), ("layer", ConstraintLayer()))
    }
    assert np.max(np.abs(runs["free"].outputs["rattlespace"])) > 0.08
    res = runs["layer"]
    assert res.bound_violations == {"force": 0.0, "rattlespace": 0.0}
    lo, hi = res.bound_extremes["rattlespace"]
    assert max(-lo, hi) >= np.max(np.abs(res.outputs["rattlespace"]))  # stages include steps


def test_errors_name_the_argument() -> None:
    plant, cost = _cart()
    for kwargs, name in (
        ({"horizon": -1.0}, "horizon"),
        ({"margin": 1.0}, "margin"),
        ({"iterations": 0}, "iterations"),
        ({"step": 5.0}, "step"),
        ({"priority": "position"}, "priority"),
    ):
        with pytest.raises(InputError, match=f"^{name}:"):
            ConstraintLayer(**kwargs)
    kp = plant.kernel_plant()
    with pytest.raises(InputError, match="no bounds"):
        ConstraintLayer().plan(kp, cost, 0.01)
    with pytest.raises(InputError, match=r"^priority:"):
        ConstraintLayer(priority=("speed",)).plan(
            kp, cost.with_bounds({"position": (-1.0, 1.0)}), 0.01
        )
    car = nlqr.QuarterCar(f_max=3500.0)
    acc = sdw_cost(car, bounds={"body_acceleration": (-20.0, 20.0)})
    with pytest.raises(InputError, match=r"^bounds\['body_acceleration'\]: .*affine"):
        ConstraintLayer().plan(car.kernel_plant(), acc, 1e-3)
    with pytest.raises(InputError, match="^constraints:"):
        nlqr.SDREController(plant, cost, constraints="yes")  # type: ignore[arg-type]
